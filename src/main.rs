//! The `mefi` binary: the runner with every stage kind of the study registered, and the report.

fn main() -> std::process::ExitCode {
    let mut registry = mefi_runner::Registry::with_builtins();
    registry.register(mefi_geometry::GeometryStage);
    registry.register(mefi_fibers::FibersStage);
    registry.register(mefi_metrics::MetricsStage);
    mefi_runner::cli::main_with_report(registry, Some(&mefi_report::HtmlReport))
}
