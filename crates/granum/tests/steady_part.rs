//! A fixed averaging window's steady part (`metrics.json`, `from_steady`):
//! its S/d and skew peak are those of the same run averaged over that part
//! alone, in the same blocks.

use serde_json::Value;
use std::path::Path;
use std::process::Command;

fn run(dir: &Path, scn: &granum_io::scenario::Scenario) -> Value {
    std::fs::create_dir_all(dir).unwrap();
    let toml = dir.join("cell.toml");
    std::fs::write(&toml, scn.resolved_toml()).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_granum"))
        .arg("run")
        .arg(&toml)
        .arg("--out")
        .arg(dir.join("run"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_str(&std::fs::read_to_string(dir.join("run/metrics.json")).unwrap()).unwrap()
}

#[test]
fn the_steady_part_of_a_fixed_window_is_that_part_averaged_alone() {
    use granum_io::scenario::{Preset, WindowStart};
    let tmp = tempfile::tempdir().unwrap();
    let mut s = Preset::Smoke.scenario();
    s.stages.shear_time = 400.0;
    // from the start of the shear: the first blocks are the transient
    s.cg.window_start = WindowStart::At(0.0);
    s.cg.n_blocks = 16;
    let whole = run(&tmp.path().join("whole"), &s);
    let part = &whole["from_steady"];
    let start = part["start"]
        .as_f64()
        .expect("a fixed window has its steady part");
    let blocks = part["n_blocks"].as_u64().unwrap();
    // a block boundary of the window, and the blocks from it to the end
    let bl = 400.0 / 16.0;
    let k = start / bl;
    assert!((k - k.round()).abs() < 1e-9, "start {start}");
    assert_eq!(blocks, 16 - k.round() as u64, "{part}");
    assert!(blocks >= 8, "at least half the blocks: {part}");
    // (this seed's transient makes it start after the window: not the
    // trivial part equal to the whole)
    assert!(start > 0.0, "{part}");
    let refused = part["refused"].as_bool().unwrap();
    let steady = &whole["steady"]["outcome"];
    match steady["start_time"].as_f64() {
        Some(t) => assert!(!refused && (t - start).abs() < 1e-9, "{steady} {part}"),
        None => assert!(refused && blocks == 8, "{steady} {part}"),
    }

    // the same run (same seed: the same trajectory) averaged from `start`
    // in the same blocks
    s.cg.window_start = WindowStart::At(start);
    s.cg.n_blocks = blocks as u32;
    let alone = run(&tmp.path().join("alone"), &s);
    let close = |a: &Value, b: &Value, what: &str| {
        let (a, b) = (a.as_f64().unwrap(), b.as_f64().unwrap());
        assert!(
            (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1e-12),
            "{what}: {a} against {b}"
        );
    };
    close(
        &part["s_over_d"]["value"],
        &alone["s_over_d"]["value"],
        "S/d",
    );
    close(
        &part["s_over_d"]["stderr"],
        &alone["s_over_d"]["stderr"],
        "its error",
    );
    close(
        &part["skew_max_inner"]["value"],
        &alone["skew_max_inner"]["value"],
        "interior peak",
    );
    close(
        &part["x_at_skew_max_inner"],
        &alone["x_at_skew_max_inner"],
        "its place",
    );
    assert_eq!(part["window_start"].as_f64(), Some(0.0), "{part}");
    assert_eq!(part["window_blocks"].as_u64(), Some(16), "{part}");
    // a study report lists the bed that starts late, with its numbers
    let study = tmp.path().join("study");
    let point = study.join("ms0.5_mr0_mt0"); // A_0.5 of the smoke plan
    std::fs::create_dir_all(&point).unwrap();
    std::fs::copy(
        tmp.path().join("whole/run/metrics.json"),
        point.join("metrics.json"),
    )
    .unwrap();
    std::fs::write(point.join("done"), "done\n").unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_granum"))
        .args(["study", "--preset", "smoke", "--collect", "--out"])
        .arg(&study)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let md = std::fs::read_to_string(study.join("report.md")).unwrap();
    let row = md
        .lines()
        .find(|l| l.starts_with("| A_0.5 = B_0 = C_0 | "))
        .filter(|l| l.contains("blocks)"))
        .unwrap_or_else(|| panic!("no steady-part row in\n{md}"));
    let cells: Vec<&str> = row.split(" | ").collect();
    assert_eq!(
        cells[1],
        format!("{start:.0} ({blocks} of 16 blocks)"),
        "{row}"
    );
    let s = |v: &Value| format!("{:.2}", v.as_f64().unwrap());
    assert!(
        cells[2].starts_with(&s(&whole["s_over_d"]["value"])),
        "{row}"
    );
    assert!(
        cells[3].starts_with(&s(&part["s_over_d"]["value"])),
        "{row}"
    );
}
