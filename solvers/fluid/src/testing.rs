//! Helpers shared by the crate's unit tests.

/// Runs `f` on a rayon pool of `n` threads: for the tests that a result does not depend on the
/// thread count.
pub(crate) fn with_threads<R: Send>(n: usize, f: impl FnOnce() -> R + Send) -> R {
    rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build()
        .expect("a rayon thread pool")
        .install(f)
}
