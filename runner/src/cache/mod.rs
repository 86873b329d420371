//! The artifact cache: a folder of content-keyed artifacts, written so that nothing partial is
//! ever visible.
//!
//! ```text
//! cache/
//!   objects/KIND/KEY/        a complete artifact: the stage's files, summary.json, log.txt, manifest.json
//!   instances/NAME.json      the last resolution of each instance (key, params, inputs): `mefi plan`'s "why"
//!   staging/KEY.PID.N/       an artifact being written; renamed into objects/ only when complete
//!   failed/NAME/             the staging folder of the last failed attempt, with its log
//!   locks/KEY.lock           one lock per key: two processes never build the same key at once
//!   quarantine/              artifacts that `mefi verify` found corrupt
//!   .lock                    held shared by runs, exclusively by `gc` and `verify`
//! ```
//!
//! An artifact is trusted iff `objects/KIND/KEY/manifest.json` exists: the manifest is written
//! last inside the staging folder, and the folder is renamed into place in one `rename(2)`, so a
//! crash (or SIGKILL) at any point leaves either the whole artifact or none of it.

mod manifest;
mod store;

pub use manifest::{
    FileEntry, InputRef, MANIFEST_FORMAT, Manifest, Record, hash_file, list_files, tree_digest,
};
pub use store::{Cache, CacheLock, read_json, sync_dir, write_atomic};

/// File names at the top of an artifact that belong to the runner.
pub const RESERVED: [&str; 3] = ["manifest.json", "summary.json", "log.txt"];

/// Instance name as a file name: `fibers/case3@L2` → `fibers.case3@L2`.
pub fn instance_file_name(instance: &str) -> String {
    instance.replace('/', ".")
}
