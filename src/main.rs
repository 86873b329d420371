//! The `mefi` binary: the runner with every stage kind of the study registered.

fn main() -> std::process::ExitCode {
    // Stage crates register here as they land (geometry, fibers, ...).
    let registry = mefi::Registry::with_builtins();
    mefi::cli::main(registry)
}
