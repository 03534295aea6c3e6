//! The `granum bench` subcommands from the command line, each on a small
//! case: what they print must be consistent with itself and with what the
//! engine guarantees (results independent of thread count and pair
//! kernel, foreign readers equal to granum's own fields). Speeds are not
//! checked here (benchmarks are read by people, not asserted).

use std::path::{Path, PathBuf};
use std::process::Command;

fn reference_data() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../bench/lammps/settled.data")
}

/// Runs `granum bench ARGS`, fails with its output unless it succeeds,
/// returns its standard output.
fn bench(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_granum"))
        .arg("bench")
        .args(args)
        .output()
        .expect("granum runs");
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "granum bench {args:?} failed:\n{text}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    text
}

/// The number that follows `label` in `line` (units, `%`, `,`, `)` and
/// `s` after it are dropped).
fn after(line: &str, label: &str) -> f64 {
    let rest = line
        .split_once(label)
        .unwrap_or_else(|| panic!("no {label:?} in {line:?}"))
        .1
        .trim_start();
    let word: String = rest
        .chars()
        .take_while(|c| c.is_ascii_digit() || matches!(c, '.' | 'e' | '-' | '+'))
        .collect();
    word.parse()
        .unwrap_or_else(|_| panic!("{label:?} in {line:?} is not followed by a number"))
}

/// The number just before `label` in `line`.
fn before(line: &str, label: &str) -> f64 {
    let head = line
        .split_once(label)
        .unwrap_or_else(|| panic!("no {label:?} in {line:?}"))
        .0;
    let word = head
        .rsplit(|c: char| c.is_whitespace() || c == '(')
        .next()
        .unwrap_or("");
    word.parse()
        .unwrap_or_else(|_| panic!("{label:?} in {line:?} does not follow a number"))
}

/// The duration that follows `label` in `line`, in seconds (printed as
/// `12.3 s`, `4.5 min` or `1.2 h`).
fn secs_after(line: &str, label: &str) -> f64 {
    let v = after(line, label);
    let rest = line.split_once(label).unwrap().1.trim_start();
    let unit = rest.split_whitespace().nth(1).unwrap_or("");
    match unit.trim_end_matches([',', ';', ')']) {
        "s" => v,
        "min" => 60.0 * v,
        "h" => 3600.0 * v,
        u => panic!("{label:?} in {line:?}: unit {u:?}"),
    }
}

/// The word that follows `label` in `line`.
fn word_after<'a>(line: &'a str, label: &str) -> &'a str {
    line.split_once(label)
        .unwrap_or_else(|| panic!("no {label:?} in {line:?}"))
        .1
        .split_whitespace()
        .next()
        .unwrap_or_else(|| panic!("nothing after {label:?} in {line:?}"))
        .trim_end_matches([',', ';'])
}

#[test]
fn the_engine_benchmark_settles_the_same_packing_on_any_thread_count() {
    let text = bench(&[
        "engine",
        "--particles",
        "400",
        "--steps",
        "200",
        "--settle",
        "3000",
        "--threads",
        "1,2",
    ]);
    let rows: Vec<&str> = text.lines().filter(|l| l.starts_with("threads")).collect();
    assert_eq!(rows.len(), 2, "{text}");
    let contacts: Vec<f64> = rows.iter().map(|l| after(l, " s, ")).collect();
    let particles: Vec<f64> = rows.iter().map(|l| after(l, "(")).collect();
    // 400 free particles on a bottom layer of fixed ones
    assert_eq!(particles[0], particles[1], "{text}");
    assert!(particles[0] > 400.0, "{text}");
    // settled: a packing touches more than one neighbour per particle
    // (the free fall of the first steps would give ~0), and the count is
    // the same bit for bit on two threads
    assert!(contacts[0] > 1.0, "{text}");
    assert_eq!(contacts[0], contacts[1], "{text}");
    assert!(rows[1].contains("vs first"), "{text}");
}

#[test]
fn the_cell_benchmark_finds_the_same_contacts_with_every_kernel_and_thread_count() {
    let data = reference_data();
    let text = bench(&[
        "cell",
        "--lammps-data",
        data.to_str().expect("a UTF-8 path"),
        "--steps",
        "40",
        "--threads",
        "1,2",
        "--kernels",
        "lanes,avx512,scalar",
    ]);
    let rows: Vec<&str> = text.lines().filter(|l| l.starts_with("granum")).collect();
    assert_eq!(rows.len(), 6, "{text}");
    // the lane kernels are what they say where the CPU has them (each
    // falls back to a narrower one where it has not)
    let mut kernels: Vec<&str> = rows
        .iter()
        .map(|r| word_after(r, "kernel").trim_end_matches(":"))
        .collect();
    kernels.sort_unstable();
    kernels.dedup();
    assert!(kernels.contains(&"scalar"), "{text}");
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        assert!(kernels.len() >= 2, "no lane kernel measured: {text}");
    }
    let counts = |r: &str| {
        (
            word_after(r, "contacts per flow particle").to_string(),
            after(r, "("),
            before(r, " contacts,"),
            before(r, " candidate pairs"),
        )
    };
    let first = counts(rows[0]);
    for r in &rows {
        // particles, contacts and candidate pairs after 40 steps of the
        // same state
        assert_eq!(counts(r), first, "{text}");
        let (pf, nb, int, other) = (
            after(r, "pair forces"),
            after(r, "neighbour search"),
            after(r, "integration"),
            after(r, "other"),
        );
        let sum = pf + nb + int + other;
        assert!((sum - 100.0).abs() <= 2.0, "shares add to {sum}: {r}");
        assert!(pf > 0.0 && pf <= 100.0, "{r}");
        assert!(after(r, "peak memory") > 0.0, "{r}");
    }
    // the reference state has 18 000 flow particles among its 19 920, and
    // a dense bed touches several neighbours each
    assert_eq!(first.1, 19920.0, "{text}");
    let per_particle: f64 = first.0.parse().expect("a number");
    assert!(per_particle > 2.0 && per_particle < 8.0, "{text}");
}

#[test]
fn the_cg_benchmark_states_its_overhead_as_the_ratio_it_measured() {
    let data = reference_data();
    let text = bench(&[
        "cg",
        "--lammps-data",
        data.to_str().expect("a UTF-8 path"),
        "--every",
        "20",
        "--samples",
        "2",
    ]);
    let line = text
        .lines()
        .find(|l| l.starts_with("coarse graining"))
        .unwrap_or_else(|| panic!("{text}"));
    let per_sample_ms = after(line, "on the fly:");
    let sim_s = after(line, "simulation");
    let overhead_pct = after(line, "overhead");
    // the three are printed rounded (0.1 ms, 0.01 s, 0.01 %): the overhead
    // must lie in the range the rounded times allow
    let lo = 100.0 * (per_sample_ms - 0.05) / 1e3 / (sim_s + 0.005) - 0.005;
    let hi = if sim_s > 0.005 {
        100.0 * (per_sample_ms + 0.05) / 1e3 / (sim_s - 0.005) + 0.005
    } else {
        f64::INFINITY
    };
    assert!(
        (lo..=hi).contains(&overhead_pct),
        "overhead {overhead_pct} % outside {lo}..{hi} % from the printed times: {line}"
    );
    assert_eq!(after(line, "("), 18000.0, "the flow particles: {line}");
    assert!(after(line, "particles,") > 18000.0, "contacts: {line}");
}

#[test]
fn every_foreign_format_coarse_grains_to_granum_s_own_fields() {
    let data = reference_data();
    let dir = tempfile::tempdir().expect("a scratch directory");
    let text = bench(&[
        "ingest",
        "--lammps-data",
        data.to_str().expect("a UTF-8 path"),
        "--frames",
        "2",
        "--every",
        "10",
        "--warmup",
        "10",
        "--dir",
        dir.path().to_str().expect("a UTF-8 path"),
    ]);
    let sources: Vec<&str> = text
        .lines()
        .filter_map(|l| l.split_whitespace().next())
        .collect();
    assert_eq!(sources, ["granum", "lammps", "mercury", "plain"], "{text}");
    for l in text.lines() {
        assert_eq!(after(l, " "), 2.0, "two frames: {l}");
        let diff = after(l, "own fields");
        // the files carry 17 significant digits; what is left is the order
        // of the sums
        assert!(diff <= 1e-10, "{l}");
        if !l.starts_with("granum") {
            assert!(after(l, "frames/s,") > 0.0, "bytes read: {l}");
        }
    }
    // the frames are kept where --dir says
    assert!(
        std::fs::read_dir(dir.path())
            .expect("the frames' directory")
            .next()
            .is_some(),
        "nothing written to {}",
        dir.path().display()
    );
}

#[test]
fn the_point_benchmark_projects_a_point_from_its_stages() {
    let text = bench(&["point", "--preset", "smoke", "--steps", "30"]);
    let stages: Vec<&str> = text
        .lines()
        .filter(|l| l.starts_with("    full stage:"))
        .collect();
    assert_eq!(stages.len(), 3, "walls, fill and shear: {text}");
    let sum: f64 = stages.iter().map(|l| secs_after(l, "):")).sum();
    let point_line = text
        .lines()
        .find(|l| l.trim_start().starts_with("projected full point"))
        .unwrap_or_else(|| panic!("{text}"));
    let point = secs_after(point_line, "point:");
    // each printed to 3 digits
    assert!(
        (point - sum).abs() <= 0.01 * point + 0.2,
        "point {point} s, stages {sum} s: {text}"
    );
    let study = text
        .lines()
        .find(|l| l.starts_with("projected:"))
        .unwrap_or_else(|| panic!("{text}"));
    // the smoke study: A_0, A_0.5 (= B_0 = C_0 = F_0), B_1, C_1, F_1
    assert_eq!(after(study, "side by side;"), 5.0, "{study}");
    let per_point = secs_after(study, "projected:");
    let whole = secs_after(study, "the study in");
    assert!(
        (whole - 5.0 * per_point).abs() <= 0.01 * whole + 0.3,
        "{study}"
    );
}

#[test]
fn the_ranks_benchmark_gives_one_digest_on_one_and_two_threads() {
    let data = reference_data();
    let run = |threads: &str| {
        let text = bench(&[
            "ranks",
            "--lammps-data",
            data.to_str().expect("a UTF-8 path"),
            "--steps",
            "60",
            "--chunk",
            "20",
            "--sync-every",
            "40",
            "--threads",
            threads,
        ]);
        let line = text
            .lines()
            .find(|l| l.contains("digest"))
            .unwrap_or_else(|| panic!("{text}"))
            .to_string();
        assert!(text.contains("rank 0: forces"), "{text}");
        line
    };
    let (one, two) = (run("1"), run("2"));
    assert_eq!(word_after(&one, "digest"), word_after(&two, "digest"));
    assert_eq!(after(&one, "thread(s):"), 19920.0, "{one}");
    assert_eq!(after(&one, "particles,"), 60.0, "{one}");
}
