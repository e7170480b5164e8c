//! The report page: sections with stable ids (`definition`, `status`, `heatmaps`, `worst`,
//! `problems`), figures as inline SVG, CSS in the head, no script.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use super::data::{self, read_run, run_file, Sweep};
use super::plot::{self, Grid};
use super::{fmt_num, run_figure_svg, unit_of, with_unit, Content, ReportError, MAX_PROBLEM_ROWS};

const CSS: &str = "
body { font-family: sans-serif; margin: 1.5em auto; max-width: 1400px; color: #222; padding: 0 1em; }
h1 { font-size: 1.5em; } h2 { font-size: 1.2em; border-bottom: 1px solid #ccc; padding-bottom: .2em; margin-top: 1.6em; }
table { border-collapse: collapse; font-size: .85em; margin: .5em 0; }
th, td { border: 1px solid #ddd; padding: .2em .5em; text-align: left; vertical-align: top; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
pre { background: #f6f6f6; padding: .5em; overflow-x: auto; font-size: .85em; }
.figures { display: flex; flex-wrap: wrap; gap: .5em; align-items: flex-start; }
figure { margin: 0 0 1em 0; } figcaption { font-size: .85em; color: #444; max-width: 1320px; }
.note { color: #666; font-size: .9em; }
";

/// HTML-escapes text for element content and attribute values.
fn esc(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for ch in s.chars() {
        match ch {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// A POSIX-shell rendering of one argument (quoted when it holds anything but safe characters).
fn shell_word(s: &str) -> String {
    let safe = |c: char| c.is_ascii_alphanumeric() || "-_./:=,+@%".contains(c);
    if !s.is_empty() && s.chars().all(safe) {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

fn plot_err(e: String) -> ReportError {
    ReportError::Io(e)
}

fn definition(out: &mut String, sweep: &Sweep) -> Result<(), ReportError> {
    let m = &sweep.manifest;
    let cmd: Vec<String> = m.command_line.iter().map(|a| shell_word(a)).collect();
    let _ = write!(
        out,
        "<section id=\"definition\"><h2>Sweep</h2><table>\
         <tr><th>directory</th><td>{}</td></tr>\
         <tr><th>command line</th><td><code>{}</code></td></tr>\
         <tr><th>evdyn version</th><td>{}</td></tr>\
         <tr><th>sweep id</th><td>{}</td></tr>\
         <tr><th>rows</th><td>{}</td></tr>\
         <tr><th>complete</th><td>{}</td></tr>\
         <tr><th>summary</th><td>{}</td></tr>\
         <tr><th>run files</th><td>record {}, format {}, encoding {}</td></tr>\
         </table>",
        esc(&sweep.dir.display().to_string()),
        esc(&cmd.join(" ")),
        esc(&m.evdyn_version),
        esc(&m.sweep_id),
        m.rows,
        m.complete,
        esc(&sweep.summary_path.display().to_string()),
        esc(&m.sweep.record),
        esc(&m.sweep.format),
        esc(&m.sweep.encoding),
    );
    let _ = write!(
        out,
        "<h3>Axes</h3><pre>{}</pre><details><summary>Base scenario (resolved)</summary><pre>{}</pre></details></section>",
        esc(&to_yaml(&Axes { axes: &m.sweep.axes, sampling: &m.sweep.sampling, shard: m.sweep.shard })?),
        esc(&to_yaml(&m.sweep.base)?),
    );
    Ok(())
}

/// The varying part of a definition, as the page shows it.
#[derive(serde::Serialize)]
struct Axes<'a> {
    axes: &'a crate::sweep::AxisTexts,
    sampling: &'a crate::sweep::Sampling,
    #[serde(skip_serializing_if = "Option::is_none")]
    shard: Option<(usize, usize)>,
}

/// YAML text of a serialisable value (for the definition section).
fn to_yaml<T: serde::Serialize>(v: &T) -> Result<String, ReportError> {
    serde_yaml_ng::to_string(v).map_err(|e| ReportError::Io(e.to_string()))
}

fn status_counts(out: &mut String, sweep: &Sweep) {
    let status = sweep.text("status");
    let faults = sweep.text(data::fault_column());
    let mut kinds: Vec<&str> = Vec::new();
    let mut counts: BTreeMap<(&str, &str), usize> = BTreeMap::new();
    let mut statuses: Vec<&str> = Vec::new();
    for (s, f) in status.iter().zip(faults) {
        if !kinds.contains(&f.as_str()) {
            kinds.push(f);
        }
        if !statuses.contains(&s.as_str()) {
            statuses.push(s);
        }
        *counts.entry((s, f)).or_default() += 1;
    }
    let _ = write!(
        out,
        "<section id=\"status\"><h2>Rows by status</h2><table><tr><th>status</th>"
    );
    for k in &kinds {
        let _ = write!(out, "<th>fault {}</th>", esc(k));
    }
    let _ = write!(out, "<th>all</th></tr>");
    for s in &statuses {
        let _ = write!(out, "<tr><th class=\"status-{0}\">{0}</th>", esc(s));
        let mut total = 0;
        for k in &kinds {
            let n = counts.get(&(*s, *k)).copied().unwrap_or(0);
            total += n;
            let _ = write!(out, "<td class=\"num\">{n}</td>");
        }
        let _ = write!(out, "<td class=\"num\">{total}</td></tr>");
    }
    let _ = write!(
        out,
        "<tr><th>all</th>{}<td class=\"num\">{}</td></tr></table></section>",
        kinds
            .iter()
            .map(|k| format!(
                "<td class=\"num\">{}</td>",
                faults.iter().filter(|f| f.as_str() == *k).count()
            ))
            .collect::<String>(),
        sweep.len()
    );
}

fn heatmaps(out: &mut String, c: &Content) -> Result<(), ReportError> {
    let metric_desc = with_unit(&c.metric, unit_of(&c.metric));
    let _ = write!(
        out,
        "<section id=\"heatmaps\"><h2>{} over the swept axes</h2>",
        esc(&metric_desc)
    );
    let Some(xk) = c.x else {
        let _ = write!(
            out,
            "<p class=\"note\">No axis of this sweep takes more than one value: nothing to map.</p></section>"
        );
        return Ok(());
    };
    let ticks = |k: Option<usize>| -> Vec<String> {
        k.map_or_else(
            || vec![String::new()],
            |k| c.axes[k].values.iter().map(|v| fmt_num(*v)).collect(),
        )
    };
    let (x_ticks, y_ticks) = (ticks(Some(xk)), ticks(c.y));
    let x_desc = c.axes[xk].desc.clone();
    let y_desc = c.y.map_or_else(String::new, |k| c.axes[k].desc.clone());
    let collapsed: Vec<&str> = c
        .axes
        .iter()
        .enumerate()
        .filter(|(k, a)| Some(*k) != c.x && Some(*k) != c.y && a.values.len() > 1)
        .map(|(_, a)| a.name.as_str())
        .collect();
    let grid = Grid {
        x_ticks: &x_ticks,
        y_ticks: &y_ticks,
        x_desc: &x_desc,
        y_desc: &y_desc,
    };
    let w = (120 + 46 * x_ticks.len() as u32).clamp(300, 620);
    let h = (110 + 34 * y_ticks.len() as u32).clamp(200, 520);
    let _ = write!(out, "<div class=\"figures\">");
    for (k, hm) in c.heatmaps.iter().enumerate() {
        let title = format!("{} {}", hm.fault, hm.wheels);
        let svg = plot::heatmap_svg(&title, &grid, &hm.cells, c.range, (w, h)).map_err(plot_err)?;
        let _ = write!(
            out,
            "<figure class=\"heatmap\" id=\"heatmap-{k}\" data-fault=\"{}\" data-wheels=\"{}\">{svg}<figcaption>fault {} on {}</figcaption></figure>",
            esc(&hm.fault),
            esc(&hm.wheels),
            esc(&hm.fault),
            esc(&hm.wheels)
        );
    }
    let bar = plot::colour_bar_svg(&metric_desc, c.range, (120, h)).map_err(plot_err)?;
    let _ = write!(out, "<figure class=\"colour-bar\">{bar}</figure></div>");
    let _ = write!(
        out,
        "<p class=\"note\">Each cell: of the ok faulty runs at that point, the value of {} with the largest magnitude{}; grey: no ok run there. One colour scale for all maps, {} to {}.</p></section>",
        esc(&c.metric),
        if collapsed.is_empty() {
            String::new()
        } else {
            format!(" (over {})", esc(&collapsed.join(", ")))
        },
        esc(&fmt_num(c.range.0)),
        esc(&fmt_num(c.range.1)),
    );
    Ok(())
}

fn param_cells(sweep: &Sweep, r: usize) -> String {
    sweep
        .parameter_columns()
        .iter()
        .map(|(col, _)| {
            format!(
                "<td class=\"num\">{}</td>",
                sweep.number(*col, r).map_or_else(String::new, fmt_num)
            )
        })
        .collect()
}

fn param_headers(sweep: &Sweep) -> String {
    sweep
        .parameter_columns()
        .iter()
        .map(|(_, n)| format!("<th>{}</th>", esc(n)))
        .collect()
}

fn worst(out: &mut String, sweep: &Sweep, c: &Content) -> Result<(), ReportError> {
    let ids = sweep.text("run_id");
    let faults = sweep.text(data::fault_column());
    let wheels = sweep.text(data::wheels_column());
    let _ = write!(
        out,
        "<section id=\"worst\"><h2>The {} runs of largest |{}|</h2>",
        c.worst.len(),
        esc(&c.metric)
    );
    if c.worst.is_empty() {
        let _ = write!(out, "<p class=\"note\">No ok faulty run.</p></section>");
        return Ok(());
    }
    let _ = write!(
        out,
        "<table><tr><th>#</th><th>run</th><th>fault</th><th>wheels</th>{}<th>{}</th></tr>",
        param_headers(sweep),
        esc(&with_unit(&c.metric, unit_of(&c.metric)))
    );
    for (n, &r) in c.worst.iter().enumerate() {
        let _ = write!(
            out,
            "<tr><td>{}</td><td><a href=\"#run-{id}\">{id}</a></td><td>{}</td><td>{}</td>{}<td class=\"num\">{}</td></tr>",
            n + 1,
            esc(&faults[r]),
            esc(&wheels[r]),
            param_cells(sweep, r),
            sweep.number(c.metric_col, r).map_or_else(String::new, fmt_num),
            id = esc(&ids[r]),
        );
    }
    let _ = write!(out, "</table>");
    for &r in &c.worst {
        let id = &ids[r];
        let twin = c.twins[r].map(|t| &ids[t]);
        let files = (run_file(&sweep.dir, id), twin.and_then(|t| run_file(&sweep.dir, t)));
        let _ = write!(out, "<figure class=\"timeseries\" id=\"run-{}\">", esc(id));
        match files {
            (Some(fr), Some(ft)) => {
                let (run, tw) = (read_run(&fr)?, read_run(&ft)?);
                let label = format!("{} {}", faults[r], wheels[r]);
                out.push_str(&run_figure_svg(&run, &tw, &label).map_err(plot_err)?);
                let _ = write!(
                    out,
                    "<figcaption>{} (red) and its twin {} (grey): yaw rate, a_y, beta and the lateral deviation from the twin's path, from {} and {}.</figcaption>",
                    esc(id),
                    esc(twin.map_or("", String::as_str)),
                    esc(&fr.display().to_string()),
                    esc(&ft.display().to_string()),
                );
            }
            _ => {
                let _ = write!(
                    out,
                    "<figcaption class=\"not-recorded\">{}: no time series (the sweep recorded {}; rerun with --record all to see it and its twin).</figcaption>",
                    esc(id),
                    esc(&sweep.manifest.sweep.record)
                );
            }
        }
        let _ = write!(out, "</figure>");
    }
    let _ = write!(out, "</section>");
    Ok(())
}

fn problems(out: &mut String, sweep: &Sweep) {
    let status = sweep.text("status");
    let errors = sweep.text("error");
    let ids = sweep.text("run_id");
    let faults = sweep.text(data::fault_column());
    let wheels = sweep.text(data::wheels_column());
    let rows: Vec<usize> = (0..sweep.len()).filter(|&r| status[r] != "ok").collect();
    let _ = write!(
        out,
        "<section id=\"problems\"><h2>Infeasible and failed rows ({})</h2>",
        rows.len()
    );
    if rows.is_empty() {
        let _ = write!(out, "<p class=\"note\">Every row is ok.</p></section>");
        return;
    }
    let _ = write!(
        out,
        "<table><tr><th>run</th><th>status</th><th>fault</th><th>wheels</th>{}<th>reason</th></tr>",
        param_headers(sweep)
    );
    for &r in rows.iter().take(MAX_PROBLEM_ROWS) {
        let _ = write!(
            out,
            "<tr class=\"status-{s}\"><td>{}</td><td>{s}</td><td>{}</td><td>{}</td>{}<td>{}</td></tr>",
            esc(&ids[r]),
            esc(&faults[r]),
            esc(&wheels[r]),
            param_cells(sweep, r),
            esc(&errors[r]),
            s = esc(&status[r]),
        );
    }
    let _ = write!(out, "</table>");
    if rows.len() > MAX_PROBLEM_ROWS {
        let _ = write!(
            out,
            "<p class=\"note\">... and {} more (see {}).</p>",
            rows.len() - MAX_PROBLEM_ROWS,
            esc(&sweep.summary_path.display().to_string())
        );
    }
    let _ = write!(out, "</section>");
}

/// The whole page.
pub(super) fn page(sweep: &Sweep, c: &Content) -> Result<String, ReportError> {
    let mut out = String::with_capacity(1 << 16);
    let title = format!("evdyn sweep report: {}", sweep.dir.display());
    let _ = write!(
        out,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{t}</title><style>{CSS}</style></head><body><h1>{t}</h1>",
        t = esc(&title)
    );
    definition(&mut out, sweep)?;
    status_counts(&mut out, sweep);
    heatmaps(&mut out, c)?;
    worst(&mut out, sweep, c)?;
    problems(&mut out, sweep);
    out.push_str("</body></html>\n");
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_is_escaped_and_words_are_quoted_for_a_shell() {
        assert_eq!(esc("a<b & \"c\""), "a&lt;b &amp; &quot;c&quot;");
        assert_eq!(shell_word("--mu"), "--mu");
        assert_eq!(shell_word("0.3..1.0"), "0.3..1.0");
        assert_eq!(shell_word("a b"), "'a b'");
        assert_eq!(shell_word("it's"), "'it'\\''s'");
    }
}
