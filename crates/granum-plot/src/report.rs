//! `report.html` (self-contained, figures embedded as base64 PNG) and
//! `report.md` (figures linked by relative path), with the same sections:
//! figures, results table, master-curve fit, steady-state decisions,
//! settings and versions, notes.

use std::fmt::Write as _;

use crate::style::{fmt_num, fmt_param, fmt_pm};
use crate::{base64_encode, Figure, StudyPoint, StudyReport};

/// Where a figure's files are, relative to the Markdown report.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FigureLink {
    /// Which figure.
    pub figure: Figure,
    /// Relative path of the PNG (shown inline).
    pub png: String,
    /// Relative path of the SVG (linked), if any.
    pub svg: Option<String>,
}

/// A table: header cells and rows of cells (plain text, escaped on output).
struct Table {
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

fn results_table(points: &[StudyPoint]) -> Table {
    let header = [
        "name",
        "campaign",
        "value",
        "μₛ",
        "μᵣ",
        "μₜ",
        "S/d",
        "peak √K₂/p (interior)",
        "p [m g/d²]",
        "steady from t [√(d/g)]",
        "wall time [s]",
    ]
    .map(String::from)
    .to_vec();
    let rows = points
        .iter()
        .map(|p| {
            vec![
                p.name.clone(),
                p.campaign.to_string(),
                short(p.value),
                short(p.mu_s),
                short(p.mu_r),
                short(p.mu_t),
                fmt_pm(p.s_over_d, p.s_err, 2),
                fmt_pm(p.max_k2p, p.max_k2p_err, 4),
                fmt_num(p.p, 3),
                fmt_num(p.steady_time, 0),
                fmt_num(p.wall_time, 1),
            ]
        })
        .collect();
    Table { header, rows }
}

/// Up to three decimals, trailing zeros trimmed (`0.5`, `10`, `0.125`).
fn short(v: f64) -> String {
    if !v.is_finite() {
        return "–".into();
    }
    let s = format!("{v:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.to_string()
    }
}

fn fit_tables(report: &StudyReport) -> Vec<(String, Table)> {
    let mut out = Vec::new();
    let header = ["parameter", "value ± standard error"]
        .map(String::from)
        .to_vec();
    if let Some(f) = &report.master_fit {
        let mut rows = vec![
            vec!["α".into(), fmt_param(f.alpha, f.alpha_err)],
            vec!["β".into(), fmt_param(f.beta, f.beta_err)],
            vec!["ζ".into(), fmt_param(f.zeta, f.zeta_err)],
            vec!["S0/d".into(), fmt_param(f.s0, f.s0_err)],
            vec!["rms residual".into(), fmt_param(f.rms, f64::NAN)],
            vec!["points fitted".into(), f.n_points.to_string()],
        ];
        if !f.note.is_empty() {
            rows.push(vec!["fitted to".into(), f.note.clone()]);
        }
        out.push((
            "max √K₂/p = α (S/d − S0/d)^β + ζ".to_string(),
            Table {
                header: header.clone(),
                rows,
            },
        ));
    }
    if let Some(f) = &report.log_fit {
        let rows = vec![
            vec!["a".into(), fmt_param(f.a, f.a_err)],
            vec!["b".into(), fmt_param(f.b, f.b_err)],
            vec!["S0/d".into(), fmt_param(f.s0, f.s0_err)],
            vec!["rms residual".into(), fmt_param(f.rms, f64::NAN)],
        ];
        out.push((
            "reduced logarithmic form: max √K₂/p = a + b ln(S/d − S0/d)".to_string(),
            Table { header, rows },
        ));
    }
    out
}

fn pairs_table(first: &str, second: &str, pairs: &[(String, String)]) -> Table {
    Table {
        header: vec![first.to_string(), second.to_string()],
        rows: pairs
            .iter()
            .map(|(a, b)| vec![a.clone(), b.clone()])
            .collect(),
    }
}

fn settings_with_version(report: &StudyReport) -> Vec<(String, String)> {
    let mut s = report.settings.clone();
    if !s.iter().any(|(k, _)| k == "granum-plot") {
        s.push((
            "granum-plot".to_string(),
            env!("CARGO_PKG_VERSION").to_string(),
        ));
    }
    s
}

// ----------------------------------------------------------------------------
// HTML

fn esc(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&#39;"),
            c => o.push(c),
        }
    }
    o
}

fn html_table(out: &mut String, t: &Table, class: &str) {
    let _ = writeln!(out, "<table class=\"{class}\">\n<thead><tr>");
    for h in &t.header {
        let _ = write!(out, "<th>{}</th>", esc(h));
    }
    out.push_str("</tr></thead>\n<tbody>\n");
    for r in &t.rows {
        out.push_str("<tr>");
        for c in r {
            let _ = write!(out, "<td>{}</td>", esc(c));
        }
        out.push_str("</tr>\n");
    }
    out.push_str("</tbody>\n</table>\n");
}

const CSS: &str = "body{font-family:'DejaVu Sans',Helvetica,Arial,sans-serif;max-width:1100px;\
margin:2em auto;padding:0 1em;color:#222;line-height:1.45}\
h1{font-size:1.7em}h2{border-bottom:1px solid #ccc;padding-bottom:.2em;margin-top:2em}\
figure{margin:1.5em 0}figure img{max-width:100%;border:1px solid #ddd}\
figcaption{font-size:.92em;color:#444}\
table{border-collapse:collapse;margin:.8em 0;font-size:.9em}\
th,td{border:1px solid #ccc;padding:.25em .6em;text-align:left}\
th{background:#f3f3f3}table.results td{text-align:right;white-space:nowrap}\
table.results td:first-child,table.results td:nth-child(2){text-align:left}\
.missing{color:#a00}";

/// The self-contained HTML report. `figures` holds the PNG bytes of each
/// figure, embedded as `data:image/png;base64,` URIs; a figure without bytes
/// is listed as missing.
pub fn html_report(report: &StudyReport, figures: &[(Figure, &[u8])]) -> String {
    let mut o = String::new();
    let title = if report.title.is_empty() {
        "granum study report"
    } else {
        &report.title
    };
    let _ = writeln!(
        o,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <title>{}</title>\n<style>{CSS}</style>\n</head>\n<body>",
        esc(title)
    );
    let _ = writeln!(o, "<h1>{}</h1>", esc(title));
    let _ = writeln!(
        o,
        "<p>{} named points. Units: lengths in particle diameters d, masses in m, \
         times in √(d/g); stresses in m g / d².</p>",
        report.points.len()
    );
    o.push_str(
        "<p><a href=\"#figures\">Figures</a> · <a href=\"#results\">Results</a> · \
         <a href=\"#fit\">Master curve</a> · <a href=\"#steady\">Steady state</a> · \
         <a href=\"#settings\">Settings and versions</a></p>\n",
    );

    for sec in &report.sections {
        let _ = writeln!(o, "<h2 id=\"{}\">{}</h2>", esc(&sec.id), esc(&sec.title));
        for p in &sec.paragraphs {
            let _ = writeln!(o, "<p>{}</p>", esc(p));
        }
        if !sec.header.is_empty() {
            let t = Table {
                header: sec.header.clone(),
                rows: sec.rows.clone(),
            };
            html_table(&mut o, &t, "section");
        }
    }

    o.push_str("<h2 id=\"figures\">Figures</h2>\n");
    for fig in Figure::ALL {
        let _ = writeln!(o, "<figure id=\"{}\">", fig.stem());
        match figures.iter().find(|(f, _)| *f == fig) {
            Some((_, bytes)) if !bytes.is_empty() => {
                let _ = writeln!(
                    o,
                    "<img alt=\"{}\" src=\"data:image/png;base64,{}\">",
                    esc(&fig.title_for(report)),
                    base64_encode(bytes)
                );
            }
            _ => {
                let _ = writeln!(
                    o,
                    "<p class=\"missing\">{} was not rendered.</p>",
                    esc(&fig.title_for(report))
                );
            }
        }
        let _ = writeln!(
            o,
            "<figcaption><b>{}</b> {}</figcaption>\n</figure>",
            esc(&fig.title_for(report)),
            esc(&fig.caption_for(report))
        );
    }

    o.push_str("<h2 id=\"results\">Results</h2>\n");
    if report.points.is_empty() {
        o.push_str("<p class=\"missing\">No study points.</p>\n");
    } else {
        o.push_str(
            "<p>One row per named point; errors are one block-average standard error. \
             “–” marks a value that is not available.</p>\n",
        );
        html_table(&mut o, &results_table(&report.points), "results");
    }

    o.push_str("<h2 id=\"fit\">Master curve</h2>\n");
    let fits = fit_tables(report);
    if fits.is_empty() {
        o.push_str("<p class=\"missing\">No master-curve fit was given.</p>\n");
    }
    for (head, t) in &fits {
        let _ = writeln!(o, "<h3>{}</h3>", esc(head));
        html_table(&mut o, t, "fit");
    }

    o.push_str("<h2 id=\"steady\">Steady state</h2>\n");
    if report.steady_state.is_empty() {
        o.push_str("<p class=\"missing\">No steady-state decisions were recorded.</p>\n");
    } else {
        html_table(
            &mut o,
            &pairs_table("point", "decision", &report.steady_state),
            "steady",
        );
    }

    o.push_str("<h2 id=\"settings\">Settings and versions</h2>\n");
    html_table(
        &mut o,
        &pairs_table("setting", "value", &settings_with_version(report)),
        "settings",
    );

    if !report.notes.is_empty() {
        o.push_str("<h2 id=\"notes\">Notes</h2>\n<ul>\n");
        for n in &report.notes {
            let _ = writeln!(o, "<li>{}</li>", esc(n));
        }
        o.push_str("</ul>\n");
    }
    o.push_str("</body>\n</html>\n");
    o
}

// ----------------------------------------------------------------------------
// Markdown

fn md_cell(s: &str) -> String {
    s.replace('\\', "\\\\")
        .replace('|', "\\|")
        .replace(['\n', '\r'], " ")
}

fn md_table(out: &mut String, t: &Table) {
    let _ = writeln!(
        out,
        "| {} |",
        t.header
            .iter()
            .map(|h| md_cell(h))
            .collect::<Vec<_>>()
            .join(" | ")
    );
    let _ = writeln!(out, "|{}", "---|".repeat(t.header.len()));
    for r in &t.rows {
        let _ = writeln!(
            out,
            "| {} |",
            r.iter().map(|c| md_cell(c)).collect::<Vec<_>>().join(" | ")
        );
    }
    out.push('\n');
}

/// The Markdown report; figures are linked by the relative paths in `figures`.
pub fn markdown_report(report: &StudyReport, figures: &[FigureLink]) -> String {
    let mut o = String::new();
    let title = if report.title.is_empty() {
        "granum study report"
    } else {
        &report.title
    };
    let _ = writeln!(o, "# {title}\n");
    let _ = writeln!(
        o,
        "{} named points. Units: lengths in particle diameters d, masses in m, \
         times in √(d/g); stresses in m g / d².\n",
        report.points.len()
    );

    for sec in &report.sections {
        let _ = writeln!(o, "## {}\n", sec.title);
        for p in &sec.paragraphs {
            let _ = writeln!(o, "{p}\n");
        }
        if !sec.header.is_empty() {
            let t = Table {
                header: sec.header.clone(),
                rows: sec.rows.clone(),
            };
            md_table(&mut o, &t);
        }
    }

    o.push_str("## Figures\n\n");
    for fig in Figure::ALL {
        match figures.iter().find(|l| l.figure == fig) {
            Some(link) => {
                let _ = writeln!(o, "![{}]({})\n", fig.title_for(report), link.png);
                let svg = link
                    .svg
                    .as_ref()
                    .map(|s| format!(" ([SVG]({s}))"))
                    .unwrap_or_default();
                let _ = writeln!(
                    o,
                    "**{}**{svg} {}\n",
                    fig.title_for(report),
                    fig.caption_for(report)
                );
            }
            None => {
                let _ = writeln!(o, "*{} was not rendered.*\n", fig.title_for(report));
            }
        }
    }

    o.push_str("## Results\n\n");
    if report.points.is_empty() {
        o.push_str("*No study points.*\n\n");
    } else {
        o.push_str(
            "One row per named point; errors are one block-average standard error. \
             “–” marks a value that is not available.\n\n",
        );
        md_table(&mut o, &results_table(&report.points));
    }

    o.push_str("## Master curve\n\n");
    let fits = fit_tables(report);
    if fits.is_empty() {
        o.push_str("*No master-curve fit was given.*\n\n");
    }
    for (head, t) in &fits {
        let _ = writeln!(o, "### {head}\n");
        md_table(&mut o, t);
    }

    o.push_str("## Steady state\n\n");
    if report.steady_state.is_empty() {
        o.push_str("*No steady-state decisions were recorded.*\n\n");
    } else {
        md_table(
            &mut o,
            &pairs_table("point", "decision", &report.steady_state),
        );
    }

    o.push_str("## Settings and versions\n\n");
    md_table(
        &mut o,
        &pairs_table("setting", "value", &settings_with_version(report)),
    );

    if !report.notes.is_empty() {
        o.push_str("## Notes\n\n");
        for n in &report.notes {
            let _ = writeln!(o, "- {}", n.replace('\n', " "));
        }
        o.push('\n');
    }
    o
}
