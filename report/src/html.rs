//! The page (well-formed XHTML, so any XML parser reads it) and `summary.md`.

use crate::collect::{Data, LoadedTable};
use crate::figures::Figure;
use polars::prelude::*;
use std::fmt::Write as _;

pub fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn cell(v: AnyValue<'_>) -> String {
    match v {
        AnyValue::Null => String::new(),
        AnyValue::Float64(x) => {
            if x.fract() == 0.0 && x.abs() < 1e12 {
                format!("{x}")
            } else {
                let digits = (4 - 1 - x.abs().log10().floor() as i32).clamp(0, 10) as usize;
                format!("{x:.digits$}")
            }
        }
        AnyValue::String(s) => s.to_string(),
        other => other.to_string(),
    }
}

fn table_html(t: &LoadedTable) -> String {
    let f = &t.frame;
    let mut s = format!(
        "<div class=\"scroll\"><table id=\"table-{}\"><thead><tr>",
        escape(&t.name)
    );
    for name in f.get_column_names() {
        let class = if name.ends_with("_paper") {
            " class=\"paper\""
        } else if name.ends_with("_rel_diff_pct") {
            " class=\"diff\""
        } else {
            ""
        };
        let _ = write!(s, "<th{class}>{}</th>", escape(name));
    }
    s.push_str("</tr></thead><tbody>");
    for r in 0..f.height() {
        s.push_str("<tr>");
        for c in f.columns() {
            let _ = write!(
                s,
                "<td>{}</td>",
                escape(&cell(c.get(r).unwrap_or(AnyValue::Null)))
            );
        }
        s.push_str("</tr>");
    }
    s.push_str("</tbody></table></div>");
    s
}

/// The stage graph, layered by depth, as an SVG.
fn dag_svg(data: &Data) -> String {
    let index = |n: &str| data.stages.iter().position(|s| s.0 == n);
    let mut depth = vec![0usize; data.stages.len()];
    for _ in 0..data.stages.len() {
        for (i, s) in data.stages.iter().enumerate() {
            for up in &s.3 {
                if let Some(j) = index(up) {
                    depth[i] = depth[i].max(depth[j] + 1);
                }
            }
        }
    }
    let (bw, bh, gx, gy) = (170.0, 46.0, 60.0, 18.0);
    let mut row = vec![0usize; data.stages.len() + 1];
    let mut pos = vec![(0.0, 0.0); data.stages.len()];
    for (i, &d) in depth.iter().enumerate() {
        pos[i] = (
            10.0 + d as f64 * (bw + gx),
            10.0 + row[d] as f64 * (bh + gy),
        );
        row[d] += 1;
    }
    let w = 20.0 + (depth.iter().max().copied().unwrap_or(0) + 1) as f64 * (bw + gx);
    let h = 20.0 + row.iter().max().copied().unwrap_or(1) as f64 * (bh + gy);
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\"><defs><marker id=\"arrow\" viewBox=\"0 0 10 10\" refX=\"10\" refY=\"5\" markerWidth=\"7\" markerHeight=\"7\" orient=\"auto\"><path d=\"M0,0 L10,5 L0,10 z\" fill=\"#555\"/></marker></defs>"
    );
    for (i, st) in data.stages.iter().enumerate() {
        for up in &st.3 {
            if let Some(j) = index(up) {
                let (x1, y1) = (pos[j].0 + bw, pos[j].1 + bh / 2.0);
                let (x2, y2) = (pos[i].0, pos[i].1 + bh / 2.0);
                let _ = write!(
                    s,
                    "<line x1=\"{x1}\" y1=\"{y1}\" x2=\"{x2}\" y2=\"{y2}\" stroke=\"#555\" marker-end=\"url(#arrow)\"/>"
                );
            }
        }
    }
    for (i, (name, kind, n, _)) in data.stages.iter().enumerate() {
        let (x, y) = pos[i];
        let _ = write!(
            s,
            "<rect x=\"{x}\" y=\"{y}\" width=\"{bw}\" height=\"{bh}\" rx=\"6\" fill=\"#eef4fb\" stroke=\"#1f77b4\"/><text x=\"{}\" y=\"{}\" font-family=\"sans-serif\" font-size=\"13\" text-anchor=\"middle\">{}</text><text x=\"{}\" y=\"{}\" font-family=\"sans-serif\" font-size=\"11\" fill=\"#555\" text-anchor=\"middle\">{} × {}</text>",
            x + bw / 2.0,
            y + 19.0,
            escape(name),
            x + bw / 2.0,
            y + 36.0,
            n,
            escape(kind)
        );
    }
    s.push_str("</svg>");
    s
}

const STYLE: &str = "body{font-family:system-ui,sans-serif;margin:2em auto;max-width:1200px;color:#222;padding:0 1em}\
table{border-collapse:collapse;font-size:12px}td,th{border:1px solid #ccc;padding:2px 6px;text-align:right;white-space:nowrap}\
th{background:#f3f3f3}th.paper{background:#fde9d9}th.diff{background:#e8f0e0}.scroll{overflow-x:auto;margin-bottom:1em}\
figure{margin:1em 0}figcaption{font-size:13px;color:#444}.stale{color:#b00}.ok{color:#070}code{background:#f4f4f4;padding:0 3px}";

/// The whole page.
pub fn page(data: &Data, figures: &[Figure]) -> String {
    let mut s = String::from(
        "<!DOCTYPE html>\n<html xmlns=\"http://www.w3.org/1999/xhtml\" lang=\"en\"><head><meta charset=\"utf-8\"/>",
    );
    let _ = write!(
        s,
        "<title>{} — mefi report</title><style>{STYLE}</style></head><body>",
        escape(&data.study)
    );
    let _ = write!(s, "<h1>{}</h1>", escape(&data.study));
    if let Some(d) = &data.description {
        let _ = write!(s, "<p>{}</p>", escape(d));
    }
    let stale: Vec<&str> = data
        .instances
        .iter()
        .filter(|r| !r.fresh)
        .map(|r| r.name.as_str())
        .collect();
    let _ = write!(
        s,
        "<h2 id=\"summary\">Study</h2><p>Profile <code>{}</code>; {} cases ({}); mesh levels {:?}; {} stages, {} instances, {} in the cache and fresh.</p>",
        escape(data.profile.as_deref().unwrap_or("default")),
        data.cases.len(),
        escape(&data.cases.join(", ")),
        data.levels,
        data.stages.len(),
        data.instances.len(),
        data.instances.len() - stale.len()
    );
    if !stale.is_empty() {
        let _ = write!(
            s,
            "<p class=\"stale\">Missing or stale (run <code>mefi run</code>): {}</p>",
            escape(&stale.join(", "))
        );
    }
    if let Some(r) = &data.last_run {
        let built = r.instances.values().filter(|x| x.status == "built").count();
        let _ = write!(
            s,
            "<p>Last run: {built} built, {} reused from the cache, {:.1} s.</p>",
            r.instances.len() - built,
            r.wall_time_s
        );
    }
    let _ = write!(
        s,
        "<h2 id=\"dag\">Pipeline</h2><figure id=\"fig-dag\">{}<figcaption>Stages (instances × kind); arrows point from an input to the stage that reads it.</figcaption></figure>",
        dag_svg(data)
    );

    s.push_str("<h2 id=\"verification\">Verification</h2>");
    match &data.validation {
        Some(rows) if !rows.is_empty() => {
            s.push_str("<div class=\"scroll\"><table id=\"table-verification\"><thead><tr><th>check</th><th>quantity</th><th>reference</th><th>value</th><th>rel. error</th><th>tolerance</th><th>passed</th></tr></thead><tbody>");
            for r in rows {
                let f = |k: &str| match &r[k] {
                    serde_json::Value::Null => "—".to_string(),
                    serde_json::Value::Number(x) => x.as_f64().map_or_else(|| x.to_string(), |v| format!("{v:.6}").trim_end_matches('0').trim_end_matches('.').to_string()),
                    serde_json::Value::String(t) => escape(t),
                    other => escape(&other.to_string()),
                };
                let _ = write!(s, "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>", f("name"), f("quantity"), f("reference"), f("value"), f("rel_error"), f("tolerance"), f("passed"));
            }
            s.push_str("</tbody></table></div>");
        }
        _ => s.push_str("<p>No verification rows yet: <code>mefi validate</code> writes them to <code>reports/validation.json</code> once the solvers register their checks.</p>"),
    }

    s.push_str("<h2 id=\"tables\">Tables</h2>");
    if data.tables.is_empty() {
        s.push_str(
            "<p class=\"stale\">No metrics tables: the <code>metrics</code> stage has not run.</p>",
        );
    }
    for t in &data.tables {
        let _ = write!(
            s,
            "<h3>{}</h3><p><a href=\"tables/{0}.csv\">CSV</a> · <a href=\"tables/{0}.parquet\">Parquet</a></p>{}",
            escape(&t.name),
            table_html(t)
        );
    }
    s.push_str("<h2 id=\"figures\">Figures</h2>");
    for f in figures {
        let _ = write!(
            s,
            "<figure id=\"fig-{}\">{}<figcaption>{}</figcaption></figure>",
            escape(&f.id),
            strip_xml_decl(&f.svg),
            escape(&f.caption)
        );
    }
    s.push_str("<h2 id=\"provenance\">Provenance</h2><div class=\"scroll\"><table id=\"table-provenance\"><thead><tr><th>instance</th><th>kind</th><th>status</th><th>key</th><th>last run</th><th>wall time (s)</th><th>parameters set for it</th></tr></thead><tbody>");
    for r in &data.instances {
        let _ = write!(
            s,
            "<tr><td>{}</td><td>{}</td><td class=\"{}\">{}</td><td><code>{}</code></td><td>{}</td><td>{}</td><td style=\"text-align:left\">{}</td></tr>",
            escape(&r.name),
            escape(&r.kind),
            if r.fresh { "ok" } else { "stale" },
            if r.fresh { "fresh" } else { "missing or stale" },
            escape(r.key.as_deref().unwrap_or("")),
            escape(&r.last_run),
            r.wall_time_s.map(|t| format!("{t:.2}")).unwrap_or_default(),
            escape(&r.set_params.join("; "))
        );
    }
    s.push_str("</tbody></table></div></body></html>\n");
    s
}

fn strip_xml_decl(svg: &str) -> &str {
    match svg.find("<svg") {
        Some(i) => &svg[i..],
        None => svg,
    }
}

/// `summary.md`: the study line and every table in Markdown.
pub fn summary_markdown(data: &Data) -> String {
    let mut s = format!("# {}\n\n", data.study);
    let fresh = data.instances.iter().filter(|r| r.fresh).count();
    let _ = writeln!(
        s,
        "Profile `{}`; {} of {} instances fresh.\n",
        data.profile.as_deref().unwrap_or("default"),
        fresh,
        data.instances.len()
    );
    for t in &data.tables {
        let _ = writeln!(s, "## {}\n", t.name);
        let names: Vec<String> = t
            .frame
            .get_column_names()
            .iter()
            .map(|n| n.to_string())
            .collect();
        let _ = writeln!(s, "| {} |", names.join(" | "));
        let _ = writeln!(s, "|{}", names.iter().map(|_| "---|").collect::<String>());
        for r in 0..t.frame.height() {
            let cells: Vec<String> = t
                .frame
                .columns()
                .iter()
                .map(|c| cell(c.get(r).unwrap_or(AnyValue::Null)).replace('|', "\\|"))
                .collect();
            let _ = writeln!(s, "| {} |", cells.join(" | "));
        }
        s.push('\n');
    }
    for r in data
        .instances
        .iter()
        .filter(|r| r.kind == "geometry" && r.fresh)
    {
        if let Some(serde_json::Value::String(missed)) = r.summary.get("targets_missed")
            && missed != "none"
        {
            let _ = writeln!(s, "- {}: targets missed: {missed}", r.name);
        }
    }
    s
}
