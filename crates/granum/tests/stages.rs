//! Each stage can be run alone and a later stage restarted from the
//! previous one's state, also with other friction coefficients.

use std::process::Command;

fn granum() -> Command {
    Command::new(env!("CARGO_BIN_EXE_granum"))
}

#[test]
fn fill_once_then_shear_from_its_state_with_other_friction() {
    let tmp = tempfile::tempdir().unwrap();
    let mut s = granum_io::scenario::Preset::Smoke.scenario();
    s.stages.shear_time = 40.0;
    s.cg.sample_every = 1.0;
    let scn = tmp.path().join("cell.toml");
    std::fs::write(&scn, s.resolved_toml()).unwrap();
    let prep = tmp.path().join("prep");
    let o = granum()
        .arg("run")
        .arg(&scn)
        .args(["--until", "fill", "--out"])
        .arg(&prep)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(prep.join("stage_fill.bin").exists());
    assert!(
        !prep.join("run.json").exists(),
        "the run went on past the fill"
    );
    let ts = std::fs::read_to_string(prep.join("timeseries.csv")).unwrap();
    // (the row written at the transition shows the shear stage at t = 0)
    let shear_times: Vec<f64> = ts
        .lines()
        .filter_map(|l| l.strip_prefix("shear,"))
        .map(|rest| rest.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert!(shear_times.iter().all(|&t| t == 0.0), "{shear_times:?}");

    // the same prepared packing sheared with two friction sets
    let mut digests = Vec::new();
    for (name, mu) in [("a", "0.5,0,0"), ("b", "0.5,0.5,0")] {
        let out = tmp.path().join(name);
        let o = granum()
            .arg("run")
            .arg(&scn)
            .args(["--mu", mu, "--from"])
            .arg(prep.join("stage_fill.bin"))
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains("starting from"), "{err}");
        let ts = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
        assert!(!ts
            .lines()
            .any(|l| l.starts_with("walls,") || l.starts_with("fill,")));
        let j: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
        digests.push(j["state_digest"].as_str().unwrap().to_string());
        let scn_out = std::fs::read_to_string(out.join("scenario.toml")).unwrap();
        assert!(
            scn_out.contains(if name == "a" {
                "mu_r = 0.0"
            } else {
                "mu_r = 0.5"
            }),
            "{scn_out}"
        );
    }
    assert_ne!(digests[0], digests[1], "rolling resistance changed nothing");
}
