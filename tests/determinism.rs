//! The smoke study at 1 thread and at 2 threads (2 jobs) gives byte-identical artifacts, file by
//! file, for every stage instance (geometry, fibers, electrophysiology, metrics, …); only the log,
//! which records timings, may differ.

mod artifacts;
mod common;

use artifacts::smoke_digests;
use common::mefi;

#[test]
fn artifacts_do_not_depend_on_the_thread_count() {
    let tmp = tempfile::tempdir().expect("tmp");
    let (one, two) = (tmp.path().join("one"), tmp.path().join("two"));
    for (dir, threads) in [(&one, "1"), (&two, "2")] {
        let args = [
            "run",
            "--profile",
            "smoke",
            "-q",
            "--threads",
            threads,
            "--jobs",
            threads,
        ];
        mefi(&args, dir);
    }
    let (a, b) = (
        smoke_digests(&one.join("cache")),
        smoke_digests(&two.join("cache")),
    );
    assert!(a.contains_key("electrophysiology/case1") && a.len() == b.len());
    for (instance, files) in &a {
        assert!(!files.is_empty(), "{instance} has no files");
        assert_eq!(
            Some(files),
            b.get(instance),
            "{instance} differs between 1 and 2 threads"
        );
    }
}
