//! Scenario parsing, presets, and the bad-scenario directory.

use std::path::{Path, PathBuf};

use granum_io::scenario::{
    preset_toml, Count, Preset, Scenario, ScenarioError, WindowStart, MAX_PARTICLES,
};

fn bad_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad-scenarios")
}

#[test]
fn presets_round_trip_through_their_commented_toml() {
    for p in Preset::ALL {
        let text = preset_toml(p);
        let s = Scenario::from_toml_str(&text, &format!("{p}.toml"))
            .unwrap_or_else(|e| panic!("preset {p} does not parse:\n{e}"));
        assert_eq!(s, p.scenario(), "preset {p}");
        // Every key line carries a comment directly above it.
        let lines: Vec<&str> = text.lines().collect();
        for (i, l) in lines.iter().enumerate() {
            if l.contains(" = ") && !l.starts_with('#') {
                assert!(lines[i - 1].starts_with("# "), "key without comment: {l}");
            }
        }
    }
}

#[test]
fn resolved_toml_writes_every_field_and_round_trips() {
    for p in Preset::ALL {
        let mut s = p.scenario();
        s.particles.n_flow = Count::Fixed(1234);
        s.cg.window_start = WindowStart::At(12.5);
        s.time.allow_unstable_dt = true;
        s.output.store_samples = true;
        let text = s.resolved_toml();
        let back = Scenario::from_toml_str(&text, "resolved.toml").unwrap();
        assert_eq!(back, s);
        // The key set written equals the key set serde knows about.
        let written: toml::Table = toml::from_str(&text).unwrap();
        let serialized = toml::Table::try_from(&s).unwrap();
        assert_eq!(keys(&written), keys(&serialized));
        let mut listed: Vec<String> = granum_io::scenario::scenario_keys()
            .into_iter()
            .map(str::to_string)
            .collect();
        listed.sort();
        assert_eq!(keys(&written), listed);
    }
}

fn keys(t: &toml::Table) -> Vec<String> {
    fn walk(prefix: &str, t: &toml::Table, out: &mut Vec<String>) {
        for (k, v) in t {
            let p = if prefix.is_empty() {
                k.clone()
            } else {
                format!("{prefix}.{k}")
            };
            match v {
                toml::Value::Table(inner) => walk(&p, inner, out),
                _ => out.push(p),
            }
        }
    }
    let mut out = Vec::new();
    walk("", t, &mut out);
    out.sort();
    out
}

#[test]
fn preset_sizes() {
    let smoke = Preset::Smoke.scenario();
    let quick = Preset::Quick.scenario();
    let paper = Preset::Paper.scenario();
    assert_eq!((smoke.n_flow(), smoke.n_wall_stage()), (400, 720));
    assert_eq!((quick.n_flow(), quick.n_wall_stage()), (3600, 6480));
    assert_eq!(quick.cg.window_start, WindowStart::At(1000.0));
    assert_eq!((paper.n_flow(), paper.n_wall_stage()), (18000, 32400));
    assert_eq!(paper.cg.window_start, WindowStart::At(1000.0));
    assert!((paper.time_step() - 4.9712e-3).abs() < 1e-6);
    for p in Preset::ALL {
        p.scenario().validate().unwrap();
        assert_eq!(Preset::from_name(p.name()).unwrap(), p);
    }
    let e = Preset::from_name("huge").unwrap_err().to_string();
    assert_eq!(
        e,
        "unknown preset `huge`, expected one of: smoke, quick, paper"
    );
}

/// The one-line description and the header `granum preset` prints quote the preset's
/// own numbers: box, particle count, wall speed, shear time and averaging window.
#[test]
fn preset_descriptions_quote_the_preset_values() {
    for p in Preset::ALL {
        let s = p.scenario();
        let text = p.description();
        let g = &s.geometry;
        let window = match s.cg.window_start {
            WindowStart::At(t0) => format!("average over t >= {t0}"),
            WindowStart::Auto => "averaging window from the steady-state detection".to_string(),
        };
        for want in [
            format!("W = {}, L = {}, H = {} (", g.width, g.length, g.height),
            format!("({} flow particles,", s.n_flow()),
            format!("v = {}", s.walls.velocity),
            format!("t = {}, {window}", s.stages.shear_time),
        ] {
            assert!(text.contains(&want), "{p}: `{want}` not in `{text}`");
        }
        // No other shear time, e.g. that of an older version of the preset.
        assert_eq!(text.matches("t = ").count(), 1, "{p}: {text}");
        let first = preset_toml(p).lines().next().unwrap().to_string();
        assert_eq!(first, format!("# granum scenario, preset `{p}`: {text}."));
    }
}

#[test]
fn minimal_file_takes_the_paper_defaults() {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/good-minimal.toml"),
    )
    .unwrap();
    let s = Scenario::from_toml_str(&text, "good-minimal.toml").unwrap();
    let paper = Preset::Paper.scenario();
    assert_eq!(s.contact, paper.contact);
    assert_eq!(s.particles, paper.particles);
    assert_eq!(s.time, paper.time);
    assert_eq!(s.stages.wall_check_every, 101);
    assert_eq!(s.cg.nx, 50);
    assert_eq!(s.cg.window_start, WindowStart::Auto);
}

/// Every `NAME.toml` in tests/bad-scenarios must be refused, without a panic, with an
/// error containing every non-empty line of `NAME.expect`.
#[test]
fn bad_scenarios_give_their_expected_errors() {
    let mut names: Vec<PathBuf> = std::fs::read_dir(bad_dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    names.sort();
    assert!(names.len() >= 15, "only {} bad scenarios", names.len());
    let mut failures = Vec::new();
    for path in &names {
        let expect_path = path.with_extension("expect");
        let expect = std::fs::read_to_string(&expect_path)
            .unwrap_or_else(|_| panic!("{} has no .expect sidecar", path.display()));
        let result = std::panic::catch_unwind(|| Scenario::from_file(path));
        let err = match result {
            Err(_) => {
                failures.push(format!("{}: PANICKED", path.display()));
                continue;
            }
            Ok(Ok(_)) => {
                failures.push(format!("{}: accepted", path.display()));
                continue;
            }
            Ok(Err(e)) => e.to_string(),
        };
        // Errors name the file by the path given; compare on the file name.
        let err = err.replace(&format!("{}/", bad_dir().display()), "");
        for want in expect.lines().map(str::trim).filter(|l| !l.is_empty()) {
            if !err.contains(want) {
                failures.push(format!(
                    "{}: expected `{want}` in:\n{err}\n",
                    path.display()
                ));
            }
        }
        if std::env::var_os("GRANUM_PRINT_ERRORS").is_some() {
            println!(
                "=== {}\n{err}\n",
                path.file_name().unwrap().to_string_lossy()
            );
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    println!("{} bad scenario files checked", names.len());
}

#[test]
fn errors_name_file_line_and_column() {
    let text = preset_toml(Preset::Quick).replace("k_n = 2000.0", "k_n = -1.0");
    let line = text.lines().position(|l| l == "k_n = -1.0").unwrap() + 1;
    let e = Scenario::from_toml_str(&text, "cell.toml").unwrap_err();
    let d = &e.diagnostics()[0];
    assert_eq!((d.line, d.column, d.key.as_str()), (line, 7, "contact.k_n"));
    assert!(e.to_string().starts_with(&format!(
        "cell.toml:{line}:7: contact.k_n: got -1.0, expected a number > 0"
    )));
}

#[test]
fn validate_reports_scenarios_built_in_code() {
    let mut s = Preset::Smoke.scenario();
    s.contact.mu_t = 0.5;
    s.contact.k_t_over_k_n = 0.0;
    s.particles.n_wall_stage = Count::Fixed(MAX_PARTICLES + 1);
    let e = s.validate().unwrap_err();
    let keys: Vec<&str> = e.diagnostics().iter().map(|d| d.key.as_str()).collect();
    assert_eq!(keys, ["particles.n_wall_stage", "contact.mu_t"]);
    assert!(e.to_string().contains("torsion friction without a spring"));
}

#[test]
fn unstable_dt_is_accepted_when_asked_for() {
    let text = preset_toml(Preset::Smoke).replace("dt_over_tc = 0.1", "dt_over_tc = 0.5");
    assert!(Scenario::from_toml_str(&text, "a.toml").is_err());
    let text = text.replace("allow_unstable_dt = false", "allow_unstable_dt = true");
    let s = Scenario::from_toml_str(&text, "a.toml").unwrap();
    assert_eq!(s.time.dt_over_tc, 0.5);
}

#[test]
fn missing_file_and_oversized_input() {
    let e = Scenario::from_file(Path::new("/nonexistent/cell.toml")).unwrap_err();
    assert!(matches!(e, ScenarioError::Io { .. }));
    assert!(e
        .to_string()
        .starts_with("/nonexistent/cell.toml: cannot read the scenario file"));
    let big = "#".repeat(granum_io::scenario::MAX_SCENARIO_BYTES + 1);
    let e = Scenario::from_toml_str(&big, "big.toml")
        .unwrap_err()
        .to_string();
    assert!(e.contains("expected a scenario of at most"), "{e}");
}

#[test]
fn deep_nesting_does_not_overflow_the_stack() {
    for depth in [100, 10_000, 100_000] {
        let text = format!("name = {}{}", "[".repeat(depth), "]".repeat(depth));
        assert!(Scenario::from_toml_str(&text, "deep.toml").is_err());
        let text = format!("name = {}1{}", "{a=".repeat(depth), "}".repeat(depth));
        assert!(Scenario::from_toml_str(&text, "deep.toml").is_err());
    }
}
