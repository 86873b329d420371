//! The study report: `reports/index.html` (self-contained: inline SVG figures, no scripts, no
//! network), `reports/summary.md`, and the metrics tables as CSV and Parquet under
//! `reports/tables/`. Built from the cache by the runner after `mefi run` and on `mefi report`;
//! it runs no solver. Instances that are missing or stale are listed, and the sections that need
//! them say so.
//!
//! What it shows grows with the study: the study summary, the DAG, a verification table (rows of
//! `mefi validate`, read from `reports/validation.json` when present), the case-comparison tables of
//! every `metrics` instance, figures per stage kind (now: LV section contours, wall thickness and
//! Table 1 quantities against the paper, mesh size and quality per level), and provenance per
//! instance (key, parameters set per case or by `--set`, wall time, what the last run did).

mod collect;
mod figures;
mod html;

use mefi_runner::report::{ReportInput, ReportOutput, ReportWriter};

/// The HTML report writer of the `mefi` binary.
pub struct HtmlReport;

impl ReportWriter for HtmlReport {
    fn write(&self, input: &ReportInput<'_>) -> Result<ReportOutput, String> {
        let data = collect::collect(input)?;
        std::fs::create_dir_all(input.out_dir.join("tables"))
            .map_err(|e| format!("{}: {e}", input.out_dir.display()))?;
        let mut files = Vec::new();
        for t in &data.tables {
            for (ext, src) in [("csv", &t.csv), ("parquet", &t.parquet)] {
                let dest = input
                    .out_dir
                    .join("tables")
                    .join(format!("{}.{ext}", t.name));
                std::fs::copy(src, &dest)
                    .map_err(|e| format!("{} → {}: {e}", src.display(), dest.display()))?;
                files.push(dest);
            }
        }
        let figures = figures::all(&data)?;
        let page = html::page(&data, &figures);
        let index = input.out_dir.join("index.html");
        write(&index, page.as_bytes())?;
        let md = input.out_dir.join("summary.md");
        write(&md, html::summary_markdown(&data).as_bytes())?;
        files.push(md);
        files.push(index.clone());
        Ok(ReportOutput { index, files })
    }
}

/// Writes a file through a temporary sibling and a rename, so a reader never sees half a report.
fn write(path: &std::path::Path, bytes: &[u8]) -> Result<(), String> {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, bytes)
        .and_then(|()| std::fs::rename(&tmp, path))
        .map_err(|e| format!("{}: {e}", path.display()))
}
