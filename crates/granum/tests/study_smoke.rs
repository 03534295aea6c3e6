//! The smoke study end to end through the CLI — every point in the
//! table, valid figures, a report that links them, one physics check that can
//! fail (frictionless skew stress is zero to round-off, frictional is not),
//! resume without re-running finished points, and the dry-run plan.

use std::path::Path;
use std::process::Command;

fn granum() -> Command {
    Command::new(env!("CARGO_BIN_EXE_granum"))
}

fn png_size(path: &Path) -> (u32, u32) {
    let b = std::fs::read(path).unwrap();
    assert_eq!(
        &b[..8],
        b"\x89PNG\r\n\x1a\n",
        "{} is not a PNG",
        path.display()
    );
    assert_eq!(&b[12..16], b"IHDR");
    let w = u32::from_be_bytes(b[16..20].try_into().unwrap());
    let h = u32::from_be_bytes(b[20..24].try_into().unwrap());
    (w, h)
}

fn col(header: &str, name: &str) -> usize {
    header
        .split(',')
        .position(|c| c == name)
        .unwrap_or_else(|| panic!("no column {name}"))
}

#[test]
fn smoke_study_end_to_end_and_resume() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("study");
    let st = granum()
        .args(["study", "--preset", "smoke", "--jobs", "2", "--out"])
        .arg(&out)
        .status()
        .unwrap();
    assert!(st.success());

    // the table: one row per named point, all with results
    let csv = std::fs::read_to_string(out.join("study.csv")).unwrap();
    let mut lines = csv.lines();
    let header = lines.next().unwrap();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let names: Vec<&str> = rows.iter().map(|r| r[0]).collect();
    assert_eq!(names, ["A_0", "A_0.5", "A_1", "B_0", "B_1", "C_0", "C_1"]);
    let (cs, ck) = (col(header, "s_over_d"), col(header, "peak_sqrtK2_over_p"));
    for r in &rows {
        let s: f64 = r[cs]
            .parse()
            .unwrap_or_else(|_| panic!("{} has no S/d", r[0]));
        assert!(s > 1.0 && s < 10.0, "{}: S/d = {s}", r[0]);
    }
    // physics: frictionless contacts give a symmetric stress; resistances do not
    let skew = |name: &str| -> f64 {
        rows.iter().find(|r| r[0] == name).unwrap()[ck]
            .parse()
            .unwrap()
    };
    assert!(skew("A_0").abs() < 1e-12, "A_0 skew {}", skew("A_0"));
    for name in ["A_1", "B_1", "C_1"] {
        assert!(skew(name) > 1e-4, "{name} skew {}", skew(name));
    }

    // figures: valid PNG of the expected size and SVG, and a report linking them
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    for k in 3..=7 {
        let png = out.join(format!("fig{k}.png"));
        assert_eq!(png_size(&png), (1000, 750));
        assert!(std::fs::metadata(&png).unwrap().len() > 10_000);
        let svg = std::fs::read_to_string(out.join(format!("fig{k}.svg"))).unwrap();
        assert!(svg.contains("<svg"));
        assert!(
            md.contains(&format!("fig{k}.png")),
            "report.md does not link fig{k}"
        );
    }
    assert_eq!(html.matches("data:image/png;base64,").count(), 7);
    assert!(out.join("fig_erf.png").is_file());
    assert!(out.join("fig_band_time.png").is_file());
    for n in ["A_0", "A_0.5", "A_1", "B_0", "B_1", "C_0", "C_1"] {
        assert!(html.contains(n));
    }
    // the findings are tested on the data: finding (a) has what it needs in
    // the smoke study (A and B points) and gets a verdict, not "no data"
    assert!(html.contains("id=\"findings\""), "no findings section");
    let a_row = md
        .lines()
        .find(|l| l.starts_with("| (a) |"))
        .expect("finding (a) in report.md");
    assert!(!a_row.contains("no data"), "{a_row}");
    // the partial-plan coverage line and the band table are there
    assert!(md.contains("All 7 named points have results."), "coverage");
    assert!(md.contains("Band width, band wander and skew peak by measure"));

    // resume: forget one point, run again; only that point runs
    let dirs: Vec<_> = ["ms0_mr0_mt0", "ms1_mr0_mt0", "ms0.5_mr1_mt0"]
        .iter()
        .map(|d| out.join(d))
        .collect();
    let stamp = |d: &Path| {
        std::fs::metadata(d.join("metrics.json"))
            .unwrap()
            .modified()
            .unwrap()
    };
    let before: Vec<_> = dirs.iter().map(|d| stamp(d)).collect();
    let redo = out.join("ms0.5_mr0_mt1");
    std::fs::remove_file(redo.join("done")).unwrap();
    let o = granum()
        .args(["study", "--preset", "smoke", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("1 to run"), "{err}");
    // a subset: only the points asked for are run, the report says what is missing
    let sub = tmp.path().join("subset");
    let o = granum()
        .args([
            "study", "--preset", "smoke", "--points", "B_1,C_1", "--jobs", "2", "--out",
        ])
        .arg(&sub)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(sub.join("ms0.5_mr1_mt0/done").exists());
    assert!(sub.join("ms0.5_mr0_mt1/done").exists());
    assert!(
        !sub.join("ms0_mr0_mt0/done").exists(),
        "A_0 was not asked for"
    );
    let md_sub = std::fs::read_to_string(sub.join("report.md")).unwrap();
    assert!(
        md_sub.contains("2 of 7 named points"),
        "coverage of a partial study"
    );
    assert!(
        md_sub.contains("missing: A_0, A_0.5, A_1, B_0, C_0"),
        "missing points named"
    );
    let bad = granum()
        .args(["study", "--preset", "smoke", "--points", "D_0.5", "--out"])
        .arg(&sub)
        .output()
        .unwrap();
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("D_0.5 is not in the smoke plan"));
    let after: Vec<_> = dirs.iter().map(|d| stamp(d)).collect();
    assert_eq!(before, after, "finished points were run again");
    assert!(redo.join("done").exists());
    let csv2 = std::fs::read_to_string(out.join("study.csv")).unwrap();
    assert_eq!(csv2.lines().count(), 8);
}

#[test]
fn paper_plan_dry_run_lists_66_named_63_distinct() {
    let o = granum()
        .args(["study", "--preset", "paper", "--dry-run"])
        .output()
        .unwrap();
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("66 named points, 63 distinct"), "{text}");
    for name in ["A_0.5", "B_0", "C_0", "F_0", "D_0.3", "E_1"] {
        assert!(text.contains(name), "{name} missing from the plan");
    }
}

#[test]
fn a_second_study_on_the_same_directory_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("s");
    std::fs::create_dir_all(&out).unwrap();
    // a live process holds the lock: this test process itself
    let lock = granum_study::lock::DirLock::study(&out).unwrap();
    let o = granum()
        .args(["study", "--preset", "smoke", "--collect", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("in use by another granum study"), "{err}");
    assert!(
        err.contains(&format!("process {}", std::process::id())),
        "{err}"
    );
    // released, the directory is free again
    drop(lock);
    let o = granum()
        .args(["study", "--preset", "smoke", "--collect", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn a_point_held_by_a_live_process_is_not_run_twice() {
    use granum_campaign::{Plan, Preset};
    let tmp = tempfile::tempdir().unwrap();
    let plan = Plan::new(Preset::Smoke);
    let dirs = plan.write_point_dirs(tmp.path()).unwrap();
    let dir = &dirs[0];
    let _lock = granum_study::lock::DirLock::point(dir).unwrap();
    // --status sees it running while the lock is held
    let mut rec = granum_study::study_record::StudyRecord::new("smoke");
    rec.select(&[dir.file_name().unwrap().to_string_lossy().into_owned()]);
    rec.write(tmp.path()).unwrap();
    let o = granum()
        .args(["study", "--json", "--status"])
        .arg(tmp.path())
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["points"][0]["state"], "running", "{v}");
    assert_eq!(o.status.code(), Some(3));
    let o = granum()
        .args(["run-point"])
        .arg(dir)
        .args(["--preset", "smoke"])
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("in use by another granum run-point"), "{err}");
    assert!(
        !dir.join("checkpoint.bin").exists(),
        "the point was started anyway"
    );
}
