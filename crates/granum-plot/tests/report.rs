//! `render_all`: every file written; report.html self-contained with the
//! figures embedded, the table, the fit, settings and steady-state decisions;
//! report.md linking files that exist.

mod common;

use std::path::Path;

use common::{base64_decode, png_size, synthetic_report};
use granum_plot::{html_report, render_all, Figure, StudyReport, DEFAULT_SIZE};

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap()
}

#[test]
fn render_all_writes_every_figure_and_both_reports() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("study").join("report"); // created on demand
    let written = render_all(&out, &synthetic_report()).unwrap();
    let names: Vec<String> = written
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    let mut expected: Vec<String> = Figure::ALL
        .iter()
        .flat_map(|f| [format!("{}.png", f.stem()), format!("{}.svg", f.stem())])
        .collect();
    expected.push("report.html".into());
    expected.push("report.md".into());
    assert_eq!(names, expected);
    for p in &written {
        assert!(p.starts_with(&out));
        assert!(std::fs::metadata(p).unwrap().len() > 500, "{p:?} is tiny");
    }
    for n in 3..=7 {
        let png = std::fs::read(out.join(format!("fig{n}.png"))).unwrap();
        assert_eq!(png_size(&png), Some(DEFAULT_SIZE));
        assert!(read(&out.join(format!("fig{n}.svg"))).starts_with("<svg"));
    }
}

#[test]
fn html_is_self_contained_and_complete() {
    let dir = tempfile::tempdir().unwrap();
    let report = synthetic_report();
    render_all(dir.path(), &report).unwrap();
    let html = read(&dir.path().join("report.html"));
    assert!(html.starts_with("<!DOCTYPE html>"));
    assert!(html.trim_end().ends_with("</html>"));

    // Each figure embedded, bytes identical to the PNG file next to it.
    let prefix = "data:image/png;base64,";
    let embedded: Vec<&str> = html
        .match_indices(prefix)
        .map(|(i, _)| {
            let rest = &html[i + prefix.len()..];
            &rest[..rest.find('"').unwrap()]
        })
        .collect();
    assert_eq!(embedded.len(), Figure::ALL.len());
    for (fig, b64) in Figure::ALL.iter().zip(&embedded) {
        let file = std::fs::read(dir.path().join(format!("{}.png", fig.stem()))).unwrap();
        assert!(base64_decode(b64) == file, "{fig:?} embedded bytes differ");
    }
    // Nothing is loaded from elsewhere.
    assert!(!html.contains("src=\"fig") && !html.contains("http://") && !html.contains("https://"));

    // Results table: one row per point, with its numbers.
    let results = &html[html.find("id=\"results\"").unwrap()..html.find("id=\"fit\"").unwrap()];
    assert_eq!(results.matches("<tr>").count(), report.points.len() + 1);
    for p in &report.points {
        assert!(
            html.contains(&format!("<tr><td>{}</td><td>{}</td>", p.name, p.campaign)),
            "{}",
            p.name
        );
        assert!(html.contains(&format!("{:.2} ± {:.2}", p.s_over_d, p.s_err)));
        assert!(html.contains(&format!("{:.4} ± {:.4}", p.max_k2p, p.max_k2p_err)));
    }
    // The fit with its errors, settings and versions, steady-state decisions.
    for s in [
        "α (S/d − S0/d)^β + ζ",
        "0.0300 ± 0.0040",
        "0.450 ± 0.060",
        "2.00 ± 0.30",
        "all runs except campaign A",
        "a + b ln(S/d − S0/d)",
        "0.0135 ± 0.0011",
    ] {
        assert!(html.contains(&s.replace('<', "&lt;")), "fit: {s}");
    }
    for (k, v) in &report.settings {
        assert!(
            html.contains(&format!("<td>{k}</td><td>{v}</td>")),
            "setting {k}"
        );
    }
    assert!(html.contains(&format!(
        "<td>granum-plot</td><td>{}</td>",
        env!("CARGO_PKG_VERSION")
    )));
    for (name, decision) in &report.steady_state {
        assert!(html.contains(&format!("<td>{name}</td><td>{decision}</td>")));
    }
    assert!(html.contains("synthetic data for the test suite"));
}

#[test]
fn markdown_links_files_that_exist() {
    let dir = tempfile::tempdir().unwrap();
    let report = synthetic_report();
    render_all(dir.path(), &report).unwrap();
    let md = read(&dir.path().join("report.md"));
    let targets: Vec<&str> = md
        .match_indices("](")
        .map(|(i, _)| {
            let rest = &md[i + 2..];
            &rest[..rest.find(')').unwrap()]
        })
        .collect();
    for n in 3..=7 {
        assert!(
            targets.contains(&format!("fig{n}.png").as_str()),
            "fig{n}.png not linked"
        );
        assert!(
            targets.contains(&format!("fig{n}.svg").as_str()),
            "fig{n}.svg not linked"
        );
    }
    for t in &targets {
        assert!(!t.starts_with('/'), "{t} is not relative");
        assert!(dir.path().join(t).is_file(), "{t} does not exist");
    }
    assert!(md.contains("![Fig. 3"));
    for p in &report.points {
        assert!(
            md.contains(&format!("| {} | {} |", p.name, p.campaign)),
            "{}",
            p.name
        );
    }
    assert!(md.contains("| α | 0.0300 ± 0.0040 |"));
    assert!(md.contains("| preset | quick |"));
    assert!(md.contains("## Steady state"));
}

#[test]
fn user_text_is_escaped() {
    let mut r = synthetic_report();
    r.settings
        .push(("note".into(), "<script>alert(1)</script> & co".into()));
    r.steady_state[0].1 = "refused | drift > 2 s.e.".into();
    let html = html_report(&r, &[]);
    assert!(!html.contains("<script>"));
    assert!(html.contains("&lt;script&gt;alert(1)&lt;/script&gt; &amp; co"));
    assert!(html.contains("refused | drift &gt; 2 s.e."));
    let md = granum_plot::markdown_report(&r, &[]);
    assert!(md.contains("refused \\| drift > 2 s.e."));
    // Figures not given are listed as missing, not dropped silently.
    assert_eq!(html.matches("was not rendered").count(), Figure::ALL.len());
    assert_eq!(md.matches("was not rendered").count(), Figure::ALL.len());
}

#[test]
fn an_empty_study_still_gives_a_complete_report() {
    let dir = tempfile::tempdir().unwrap();
    let written = render_all(dir.path(), &StudyReport::default()).unwrap();
    assert_eq!(written.len(), 2 * Figure::ALL.len() + 2);
    let html = read(&dir.path().join("report.html"));
    assert_eq!(
        html.matches("data:image/png;base64,").count(),
        Figure::ALL.len()
    );
    assert!(html.contains("No study points"));
    assert!(html.contains("No master-curve fit was given"));
    assert!(html.contains("No steady-state decisions were recorded"));
    let md = read(&dir.path().join("report.md"));
    assert!(md.starts_with("# granum study report"));
}

#[test]
fn fig3_names_the_run_it_shows_when_not_the_reference_point() {
    let mut rep = synthetic_report();
    let map = rep
        .strain_rate_map
        .as_mut()
        .expect("the synthetic report has a map");
    map.name = "B_0".into(); // the reference point under another name
    let html = html_report(&rep, &[]);
    assert!(html.contains("μₛ = 0.5, μᵣ = μₜ = 0"));
    assert!(!html.contains("run B_0"));
    rep.strain_rate_map.as_mut().unwrap().name = "D_1".into();
    assert_eq!(
        Figure::Fig3.title_for(&rep),
        "Fig. 3: normalised strain rate, run D_1"
    );
    let html = html_report(&rep, &[]);
    assert!(html.contains("normalised strain rate, run D_1"));
    assert!(
        html.contains("for run D_1: the reference point"),
        "{}",
        &&html[html.find("<figcaption>").unwrap()..][..700]
    );
    let dir = tempfile::tempdir().unwrap();
    render_all(dir.path(), &rep).unwrap();
    let md = read(&dir.path().join("report.md"));
    assert!(
        md.contains("**Fig. 3: normalised strain rate, run D_1**"),
        "{md}"
    );
    // the other figures keep their titles
    assert_eq!(Figure::Fig4.title_for(&rep), Figure::Fig4.title());
}
