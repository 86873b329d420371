//! Builds small fake workspaces in a temporary directory and checks what changes the digest.

use std::fs;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use mefi_impl_digest::implementation_digest;

/// A unique temporary directory, removed on drop.
struct TempDir(PathBuf);

impl TempDir {
    fn new() -> Self {
        static COUNTER: AtomicUsize = AtomicUsize::new(0);
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap()
            .as_nanos();
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let dir = std::env::temp_dir().join(format!(
            "mefi-impl-digest-test-{}-{nanos}-{n}",
            std::process::id()
        ));
        fs::create_dir_all(&dir).unwrap();
        TempDir(dir)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = fs::remove_dir_all(&self.0);
    }
}

fn write(path: &Path, text: &str) {
    fs::create_dir_all(path.parent().unwrap()).unwrap();
    fs::write(path, text).unwrap();
}

const LOCK: &str = r#"
version = 4

[[package]]
name = "a"
version = "0.1.0"
dependencies = ["b", "c", "serde"]

[[package]]
name = "b"
version = "0.1.0"
dependencies = ["c", "itoa 1.0.0"]

[[package]]
name = "c"
version = "0.1.0"
dependencies = ["libc 0.2.1 (registry+https://github.com/rust-lang/crates.io-index)"]

[[package]]
name = "d"
version = "0.1.0"
dependencies = ["unreached"]

[[package]]
name = "serde"
version = "1.0.0"
source = "registry+https://github.com/rust-lang/crates.io-index"
checksum = "aaaa"

[[package]]
name = "itoa"
version = "1.0.0"
source = "registry+https://github.com/rust-lang/crates.io-index"
checksum = "bbbb"

[[package]]
name = "itoa"
version = "0.4.0"
source = "registry+https://github.com/rust-lang/crates.io-index"
checksum = "cccc"

[[package]]
name = "libc"
version = "0.2.1"
source = "registry+https://github.com/rust-lang/crates.io-index"
checksum = "dddd"

[[package]]
name = "unreached"
version = "1.0.0"
source = "registry+https://github.com/rust-lang/crates.io-index"
checksum = "eeee"
"#;

/// Workspace: `a` depends on `b` (`workspace = true`) and on `c` renamed as `cee` (path);
/// `b` depends on `c` through a target-specific path dependency; `d` is unrelated.
fn workspace(root: &Path) {
    write(
        &root.join("Cargo.toml"),
        "[workspace]\nmembers = [\"crates/*\"]\n\n[workspace.dependencies]\nb = { path = \"crates/b\" }\n",
    );
    write(
        &root.join("crates/a/Cargo.toml"),
        "[package]\nname = \"a\"\nversion = \"0.1.0\"\n\n[dependencies]\nb.workspace = true\n\
         cee = { package = \"c\", path = \"../c\" }\nserde = \"1\"\n",
    );
    write(&root.join("crates/a/src/main.rs"), "fn main() {}\n");
    write(
        &root.join("crates/a/build.rs"),
        "fn main() { mefi_impl_digest::emit(); }\n",
    );
    write(&root.join("crates/a/README.md"), "A\n");
    write(
        &root.join("crates/b/Cargo.toml"),
        "[package]\nname = \"b\"\nversion = \"0.1.0\"\n\n\
         [target.'cfg(unix)'.dependencies]\nc = { path = \"../c\" }\n",
    );
    write(&root.join("crates/b/src/lib.rs"), "pub mod inner;\n");
    write(&root.join("crates/b/src/inner/mod.rs"), "pub fn b() {}\n");
    write(&root.join("crates/b/README.md"), "B\n");
    write(
        &root.join("crates/c/Cargo.toml"),
        "[package]\nname = \"c\"\nversion = \"0.1.0\"\n",
    );
    write(&root.join("crates/c/src/lib.rs"), "pub fn c() {}\n");
    write(
        &root.join("crates/d/Cargo.toml"),
        "[package]\nname = \"d\"\nversion = \"0.1.0\"\n",
    );
    write(&root.join("crates/d/src/lib.rs"), "pub fn d() {}\n");
    write(&root.join("Cargo.lock"), LOCK);
}

fn setup() -> (TempDir, PathBuf) {
    let tmp = TempDir::new();
    let root = tmp.0.join("ws");
    workspace(&root);
    (tmp, root)
}

fn digest(root: &Path) -> String {
    implementation_digest(&root.join("crates/a")).unwrap().hex
}

/// Asserts that `change` changes (or keeps) the digest of `a`.
fn check(change: impl FnOnce(&Path), changes: bool) {
    let (_tmp, root) = setup();
    let before = digest(&root);
    change(&root);
    assert_eq!(digest(&root) != before, changes);
}

#[test]
fn stable_and_hex() {
    let (_tmp, root) = setup();
    let first = digest(&root);
    assert_eq!(first, digest(&root));
    assert_eq!(first.len(), 64);
    assert!(
        first
            .bytes()
            .all(|b| b.is_ascii_hexdigit() && !b.is_ascii_uppercase())
    );
}

#[test]
fn dependency_source_change_counts() {
    check(
        |r| write(&r.join("crates/b/src/inner/mod.rs"), "pub fn b() { }\n"),
        true,
    );
    check(
        |r| write(&r.join("crates/c/src/lib.rs"), "pub fn c2() {}\n"),
        true,
    );
    check(
        |r| write(&r.join("crates/a/build.rs"), "fn main() {}\n"),
        true,
    );
    check(
        |r| write(&r.join("crates/b/Cargo.toml"), "[package]\nname = \"b\"\n"),
        true,
    );
}

#[test]
fn added_renamed_and_moved_files_count() {
    check(|r| write(&r.join("crates/b/src/extra.rs"), ""), true);
    check(|r| write(&r.join("crates/c/src/data/table.bin"), "x"), true);
    check(
        |r| {
            fs::rename(
                r.join("crates/b/src/lib.rs"),
                r.join("crates/b/src/main.rs"),
            )
            .unwrap()
        },
        true,
    );
    check(
        |r| {
            fs::rename(
                r.join("crates/b/src/inner/mod.rs"),
                r.join("crates/b/src/inner.rs"),
            )
            .unwrap()
        },
        true,
    );
}

#[test]
fn files_outside_src_and_unrelated_crates_do_not_count() {
    check(
        |r| write(&r.join("crates/b/README.md"), "B changed\n"),
        false,
    );
    check(
        |r| write(&r.join("crates/a/tests/t.rs"), "#[test] fn t() {}\n"),
        false,
    );
    check(
        |r| write(&r.join("crates/d/src/lib.rs"), "pub fn d2() {}\n"),
        false,
    );
}

#[test]
fn moving_the_workspace_keeps_the_digest() {
    let (tmp, root) = setup();
    let before = digest(&root);
    let moved = tmp.0.join("elsewhere/deeper/ws2");
    fs::create_dir_all(moved.parent().unwrap()).unwrap();
    fs::rename(&root, &moved).unwrap();
    assert_eq!(digest(&moved), before);
}

#[test]
fn lock_versions_reachable_from_a_count() {
    let lock = |from: &'static str, to: &'static str| {
        move |r: &Path| write(&r.join("Cargo.lock"), &LOCK.replace(from, to))
    };
    // Direct registry dependency of `a`.
    check(
        lock(
            "\"serde\"\nversion = \"1.0.0\"",
            "\"serde\"\nversion = \"1.0.1\"",
        ),
        true,
    );
    // `itoa 1.0.0` is reached via `b`; `itoa 0.4.0` is not.
    check(lock("checksum = \"bbbb\"", "checksum = \"bbbc\""), true);
    check(lock("version = \"0.4.0\"", "version = \"0.4.1\""), false);
    // `libc` reached from `c` via a "name version (source)" entry.
    check(lock("checksum = \"dddd\"", "checksum = \"dddf\""), true);
    // Only `d` reaches `unreached`.
    check(
        lock(
            "version = \"1.0.0\"\nsource = \"registry+https://github.com/rust-lang/crates.io-index\"\nchecksum = \"eeee\"",
            "version = \"1.0.1\"\nsource = \"registry+https://github.com/rust-lang/crates.io-index\"\nchecksum = \"eeee\"",
        ),
        false,
    );
}

#[test]
fn missing_lock_is_skipped_and_watched_paths_listed() {
    let (_tmp, root) = setup();
    let with_lock = implementation_digest(&root.join("crates/a")).unwrap();
    let root = fs::canonicalize(&root).unwrap();
    for p in [
        "crates/a/Cargo.toml",
        "crates/a/build.rs",
        "crates/a/src",
        "crates/b/Cargo.toml",
        "crates/b/src",
        "crates/c/src",
        "Cargo.lock",
        "Cargo.toml",
    ] {
        assert!(with_lock.watched.contains(&root.join(p)), "{p} not watched");
    }
    assert!(!with_lock.watched.contains(&root.join("crates/d/src")));

    fs::remove_file(root.join("Cargo.lock")).unwrap();
    let without = implementation_digest(&root.join("crates/a")).unwrap();
    assert_ne!(without.hex, with_lock.hex);
    assert!(!without.watched.contains(&root.join("Cargo.lock")));
}

#[test]
fn errors_are_reported() {
    let (_tmp, root) = setup();
    write(
        &root.join("crates/c/Cargo.toml"),
        "[package]\nname = \"c\"\n[dependencies]\nx = { path = \"../missing\" }\n",
    );
    let err = implementation_digest(&root.join("crates/a")).unwrap_err();
    assert!(err.to_string().contains("missing"), "{err}");

    write(&root.join("crates/c/Cargo.toml"), "[package\n");
    let err = implementation_digest(&root.join("crates/a")).unwrap_err();
    assert!(err.to_string().contains("cannot parse"), "{err}");

    write(
        &root.join("crates/c/Cargo.toml"),
        "[package]\nname = \"c\"\n[dependencies]\nzz.workspace = true\n",
    );
    let err = implementation_digest(&root.join("crates/a")).unwrap_err();
    assert!(err.to_string().contains("workspace.dependencies"), "{err}");
}
