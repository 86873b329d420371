//! The `mefi` binary: the runner with every stage kind of the study registered.

fn main() -> std::process::ExitCode {
    let mut registry = mefi::Registry::with_builtins();
    registry.register(mefi_geometry::GeometryStage);
    mefi::cli::main(registry)
}
