//! The comparison as text (a terminal table), Markdown (a pull-request comment), JSON (the
//! [`Comparison`] itself) and JUnit XML (one test case per metric, plus `status` and `rows`;
//! written with `quick-junit`, which escapes the XML).

use std::fmt::Write as _;

use quick_junit::{NonSuccessKind, Report, TestCase, TestCaseStatus, TestSuite};

use super::{Comparison, Extreme, MetricReport};

/// Output formats of a comparison.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// A table for the terminal.
    Text,
    /// A Markdown table fit for a pull-request comment.
    Markdown,
    /// The comparison as one JSON object.
    Json,
    /// JUnit XML: one test case per metric.
    Junit,
}

impl Format {
    /// Parses `text`, `markdown`, `json` or `junit`.
    pub fn parse(s: &str) -> Option<Format> {
        match s {
            "text" => Some(Format::Text),
            "markdown" => Some(Format::Markdown),
            "json" => Some(Format::Json),
            "junit" => Some(Format::Junit),
            _ => None,
        }
    }
}

/// At most this many rows are listed per section of the text and Markdown forms (JSON has all).
pub const LIST_LIMIT: usize = 20;

fn num(v: Option<f64>) -> String {
    match v {
        None => "empty".into(),
        Some(0.0) => "0".into(),
        Some(v) if !(1e-3..1e6).contains(&v.abs()) => format!("{v:.6e}"),
        Some(v) => format!("{v:.6}")
            .trim_end_matches('0')
            .trim_end_matches('.')
            .to_string(),
    }
}

/// Four significant digits: plain between 1e-3 and 1e5, scientific otherwise.
fn sig(x: f64) -> String {
    let a = x.abs();
    if !x.is_finite() || a == 0.0 {
        format!("{x}")
    } else if (1e-3..1e5).contains(&a) {
        let decimals = (3 - a.log10().floor() as i32).max(0) as usize;
        format!("{x:.decimals$}")
    } else {
        format!("{x:.3e}")
    }
}

fn change(e: Option<&Extreme>, rel: bool) -> (String, String) {
    match e {
        None => ("-".into(), "-".into()),
        Some(e) if e.change == 0.0 => ("0".into(), "-".into()),
        Some(e) if rel && e.change.is_finite() => (format!("{} %", sig(e.change * 100.0)), e.run_id.clone()),
        Some(e) => (sig(e.change), e.run_id.clone()),
    }
}

fn tol(m: &MetricReport) -> String {
    format!("{:.0e} + {:.0e} %", m.tolerance.abs, m.tolerance.rel * 100.0)
}

fn verdict(c: &Comparison) -> String {
    format!(
        "{}: {} of {} metrics over tolerance, {} status changes, {} rows only in base, {} only in new ({} rows matched)",
        if c.passed { "PASS" } else { "FAIL" },
        c.failed_metrics(),
        c.metrics.len(),
        c.status_changes.len(),
        c.only_base.len(),
        c.only_new.len(),
        c.matched
    )
}

fn list<T>(out: &mut String, title: &str, items: &[T], line: impl Fn(&T) -> String) {
    if items.is_empty() {
        return;
    }
    let _ = writeln!(out, "\n{title} ({}):", items.len());
    for it in items.iter().take(LIST_LIMIT) {
        let _ = writeln!(out, "  {}", line(it));
    }
    if items.len() > LIST_LIMIT {
        let _ = writeln!(out, "  ... and {} more", items.len() - LIST_LIMIT);
    }
}

/// The rows over tolerance, each with its metrics over tolerance (in metric order).
fn exceeded_rows(c: &Comparison) -> Vec<(&str, Vec<&str>)> {
    let mut rows: Vec<(&str, Vec<&str>)> = Vec::new();
    let mut at: std::collections::HashMap<&str, usize> = std::collections::HashMap::new();
    for m in &c.metrics {
        for e in &m.exceeded {
            let k = *at.entry(e.run_id.as_str()).or_insert_with(|| {
                rows.push((e.run_id.as_str(), Vec::new()));
                rows.len() - 1
            });
            rows[k].1.push(m.name.as_str());
        }
    }
    rows
}

fn metric_list(names: &[&str], code: bool) -> String {
    const SHOWN: usize = 6;
    let q = |n: &&str| if code { format!("`{n}`") } else { (*n).to_string() };
    let mut s = names.iter().take(SHOWN).map(q).collect::<Vec<_>>().join(", ");
    if names.len() > SHOWN {
        let _ = write!(s, " and {} more", names.len() - SHOWN);
    }
    format!("{} metric(s): {s}", names.len())
}

/// The terminal form.
pub fn text(c: &Comparison) -> String {
    let mut out = format!(
        "base: {} ({} rows)\nnew:  {} ({} rows)\n\n",
        c.base.display(),
        c.base_rows,
        c.new.display(),
        c.new_rows
    );
    let rows: Vec<[String; 7]> = c
        .metrics
        .iter()
        .map(|m| {
            let (a, ar) = change(m.max_abs.as_ref(), false);
            let (r, rr) = change(m.max_rel.as_ref(), true);
            let over = if m.passed() {
                "ok".into()
            } else {
                format!("FAIL {}", m.exceeded.len())
            };
            [m.name.clone(), tol(m), a, ar, r, rr, over]
        })
        .collect();
    let head = [
        "metric",
        "tolerance (abs + rel)",
        "max abs change",
        "run",
        "max rel change",
        "run",
        "over",
    ];
    let mut w: Vec<usize> = head.iter().map(|h| h.len()).collect();
    for r in &rows {
        for (k, cell) in r.iter().enumerate() {
            w[k] = w[k].max(cell.len());
        }
    }
    let line = |cells: &[&str]| -> String {
        let parts: Vec<String> = cells.iter().zip(&w).map(|(c, w)| format!("{c:<w$}")).collect();
        parts.join("  ").trim_end().to_string() + "\n"
    };
    out += &line(&head);
    for r in &rows {
        out += &line(&r.iter().map(String::as_str).collect::<Vec<_>>());
    }
    list(&mut out, "rows over tolerance", &exceeded_rows(c), |(id, names)| {
        format!("{id}: {}", metric_list(names, false))
    });
    list(&mut out, "status changed", &c.status_changes, |s| {
        format!("{}: {} -> {} {}", s.run_id, s.base, s.new, s.new_error)
            .trim_end()
            .to_string()
    });
    list(&mut out, "only in base", &c.only_base, String::clone);
    list(&mut out, "only in new", &c.only_new, String::clone);
    out + "\n" + &verdict(c) + "\n"
}

fn md_cell(s: &str) -> String {
    s.replace('|', "\\|")
}

fn md_list<T>(out: &mut String, title: &str, items: &[T], line: impl Fn(&T) -> String) {
    if items.is_empty() {
        return;
    }
    let _ = writeln!(out, "\n<details><summary>{title} ({})</summary>\n", items.len());
    for it in items.iter().take(LIST_LIMIT) {
        let _ = writeln!(out, "- {}", line(it));
    }
    if items.len() > LIST_LIMIT {
        let _ = writeln!(out, "- ... and {} more", items.len() - LIST_LIMIT);
    }
    out.push_str("\n</details>\n");
}

/// The Markdown form: a heading with the verdict, the metric table, then the rows over
/// tolerance, status changes and one-sided rows in collapsed sections.
pub fn markdown(c: &Comparison) -> String {
    let mut out = format!(
        "### evdyn compare: {}\n\nbase `{}` ({} rows), new `{}` ({} rows)\n\n",
        verdict(c),
        md_cell(&c.base.display().to_string()),
        c.base_rows,
        md_cell(&c.new.display().to_string()),
        c.new_rows
    );
    out += "| metric | tolerance (abs + rel) | max abs change | run | max rel change | run | result |\n";
    out += "|---|---|---:|---|---:|---|---|\n";
    for m in &c.metrics {
        let (a, ar) = change(m.max_abs.as_ref(), false);
        let (r, rr) = change(m.max_rel.as_ref(), true);
        let res = if m.passed() {
            "ok".to_string()
        } else {
            format!("**FAIL** ({} rows)", m.exceeded.len())
        };
        let _ = writeln!(
            out,
            "| `{}` | {} | {a} | {} | {r} | {} | {res} |",
            m.name,
            tol(m),
            md_cell(&ar),
            md_cell(&rr)
        );
    }
    md_list(&mut out, "rows over tolerance", &exceeded_rows(c), |(id, names)| {
        format!("`{id}`: {}", metric_list(names, true))
    });
    md_list(&mut out, "status changed", &c.status_changes, |s| {
        format!("`{}`: {} -> {} {}", s.run_id, s.base, s.new, md_cell(&s.new_error))
            .trim_end()
            .to_string()
    });
    md_list(&mut out, "only in base", &c.only_base, |s| format!("`{s}`"));
    md_list(&mut out, "only in new", &c.only_new, |s| format!("`{s}`"));
    out
}

/// The JSON form (the [`Comparison`]; infinite changes become `null`).
///
/// # Errors
/// Never in practice (serde_json on plain data).
pub fn json(c: &Comparison) -> serde_json::Result<String> {
    serde_json::to_string_pretty(c).map(|s| s + "\n")
}

fn case(name: &str, failure: Option<(String, String)>) -> TestCase {
    let status = match failure {
        None => TestCaseStatus::success(),
        Some((message, description)) => {
            let mut s = TestCaseStatus::non_success(NonSuccessKind::Failure);
            s.set_message(message)
                .set_type("tolerance")
                .set_description(description);
            s
        }
    };
    let mut t = TestCase::new(name, status);
    t.set_classname("evdyn.compare");
    t
}

/// The JUnit form: one suite `evdyn compare`, one test case per metric (a failure lists the
/// rows over tolerance), a case `status` (rows whose status changed) and a case `rows` (rows
/// on one side only).
///
/// # Errors
/// XML serialisation (never in practice).
pub fn junit(c: &Comparison) -> Result<String, quick_junit::SerializeError> {
    let mut suite = TestSuite::new("evdyn compare");
    suite.add_property(("base", c.base.display().to_string().as_str()));
    suite.add_property(("new", c.new.display().to_string().as_str()));
    for m in &c.metrics {
        let failure = (!m.passed()).then(|| {
            let worst = m.max_abs.as_ref().map_or(String::new(), |e| {
                format!(
                    "; largest {} in {} ({} -> {})",
                    sig(e.change),
                    e.run_id,
                    num(e.base),
                    num(e.new)
                )
            });
            let rows: Vec<String> = m
                .exceeded
                .iter()
                .map(|e| format!("{}: {} -> {}", e.run_id, num(e.base), num(e.new)))
                .collect();
            (
                format!(
                    "{} of {} rows over tolerance {}{worst}",
                    m.exceeded.len(),
                    m.compared,
                    tol(m)
                ),
                rows.join("\n"),
            )
        });
        suite.add_test_case(case(&m.name, failure));
    }
    let status = (!c.status_changes.is_empty()).then(|| {
        let rows: Vec<String> = c
            .status_changes
            .iter()
            .map(|s| format!("{}: {} -> {} {}", s.run_id, s.base, s.new, s.new_error))
            .collect();
        (format!("{} rows changed status", rows.len()), rows.join("\n"))
    });
    suite.add_test_case(case("status", status));
    let rows = (!c.only_base.is_empty() || !c.only_new.is_empty()).then(|| {
        let mut d: Vec<String> = c.only_base.iter().map(|s| format!("only in base: {s}")).collect();
        d.extend(c.only_new.iter().map(|s| format!("only in new: {s}")));
        (
            format!(
                "{} rows only in base, {} only in new",
                c.only_base.len(),
                c.only_new.len()
            ),
            d.join("\n"),
        )
    });
    suite.add_test_case(case("rows", rows));
    let mut report = Report::new("evdyn compare");
    report.add_test_suite(suite);
    report.to_string()
}

/// Renders `c` in `format`.
///
/// # Errors
/// Serialisation (never in practice).
pub fn render(c: &Comparison, format: Format) -> Result<String, String> {
    match format {
        Format::Text => Ok(text(c)),
        Format::Markdown => Ok(markdown(c)),
        Format::Json => json(c).map_err(|e| e.to_string()),
        Format::Junit => junit(c).map_err(|e| e.to_string()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_keep_four_significant_digits() {
        assert_eq!(sig(0.6665), "0.6665");
        assert_eq!(sig(146.4), "146.4");
        assert_eq!(sig(2.0), "2.000");
        assert_eq!(sig(3.2e-9), "3.200e-9");
        assert_eq!(sig(f64::INFINITY), "inf");
        assert_eq!(num(Some(20.2505)), "20.2505");
        assert_eq!(num(Some(1e-12)), "1.000000e-12");
        assert_eq!(num(None), "empty");
    }

    #[test]
    fn markdown_cells_escape_pipes() {
        assert_eq!(md_cell("a|b"), "a\\|b");
    }
}
