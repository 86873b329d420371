//! `mefi validate`: runs named verification cases and prints one row per checked quantity;
//! the rows also go to `reports/validation.json`, which the report's verification table reads.

use super::{Env, Failure, Format, exit};
use mefi_validation::{Row, Size, merge_rows, render_table};
use std::time::Instant;

pub(crate) fn validate(
    env: &Env,
    names: &[String],
    size: Size,
    format: Format,
    list: bool,
    threads: Option<usize>,
) -> Result<u8, Failure> {
    if list {
        for c in &env.cases {
            println!("{:<24} {}", c.name(), c.description());
        }
        return Ok(0);
    }
    let known: Vec<&str> = env.cases.iter().map(|c| c.name()).collect();
    if let Some(bad) = names.iter().find(|n| !known.contains(&n.as_str())) {
        return Err(Failure::invalid(format!(
            "no verification case `{bad}`; the cases are: {}",
            known.join(", ")
        )));
    }
    if env.cases.is_empty() {
        return Err(Failure::invalid(
            "this binary registers no verification cases",
        ));
    }
    let selected: Vec<_> = env
        .cases
        .iter()
        .filter(|c| names.is_empty() || names.iter().any(|n| n == c.name()))
        .collect();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(|e| Failure::env(format!("cannot start the thread pool: {e}")))?;
    let mut rows: Vec<Row> = Vec::new();
    let mut errors = Vec::new();
    for case in selected {
        if env.verbosity != crate::progress::Verbosity::Quiet {
            eprintln!("validate: {} ({} size) …", case.name(), size.name());
        }
        let started = Instant::now();
        match pool.install(|| case.run(size)) {
            Ok(r) => {
                if env.verbosity != crate::progress::Verbosity::Quiet {
                    let failed = r.iter().filter(|r| !r.passed).count();
                    eprintln!(
                        "validate: {} done in {:.1} s: {} rows, {failed} failed",
                        case.name(),
                        started.elapsed().as_secs_f64(),
                        r.len()
                    );
                }
                rows.extend(r);
            }
            Err(e) => {
                eprintln!("validate: {e}");
                errors.push(e.to_string());
            }
        }
    }
    match format {
        Format::Text => print!("{}", render_table(&rows)),
        Format::Json => println!(
            "{}",
            serde_json::to_string_pretty(&rows)
                .map_err(|e| Failure::env(format!("cannot encode the rows: {e}")))?
        ),
    }
    let path = env.reports_dir.join("validation.json");
    let previous: Vec<Row> = crate::cache::read_json(&path).unwrap_or_default();
    let merged = merge_rows(previous, &rows);
    std::fs::create_dir_all(&env.reports_dir)
        .and_then(|_| {
            crate::cache::write_atomic(
                &path,
                serde_json::to_string_pretty(&merged)
                    .unwrap_or_default()
                    .as_bytes(),
            )
        })
        .map_err(|e| Failure::env(format!("cannot write {}: {e}", path.display())))?;
    let failed: Vec<String> = rows
        .iter()
        .filter(|r| !r.passed)
        .map(|r| format!("{} {}", r.name, r.quantity))
        .collect();
    if env.verbosity != crate::progress::Verbosity::Quiet {
        eprintln!(
            "validate: {} rows, {} failed, {} cases could not run; written to {}",
            rows.len(),
            failed.len(),
            errors.len(),
            path.display()
        );
    }
    if failed.is_empty() && errors.is_empty() {
        Ok(0)
    } else {
        for f in &failed {
            eprintln!("validate: FAILED {f}");
        }
        Ok(exit::VALIDATION_FAILED)
    }
}
