//! Interruption anywhere. A smoke cell is killed with SIGKILL at 20
//! pseudo-random moments spread over the three stages (and once on purpose
//! half-way through a checkpoint write), resumed each time, and must end
//! bit-identical — final state digest, CG block sums, metrics — to a run never
//! interrupted. A smoke study killed mid-campaign resumes without losing or
//! re-running a point and gives the same table.

use granum_rng::SplitMix64;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn granum() -> Command {
    Command::new(env!("CARGO_BIN_EXE_granum"))
}

fn scenario_file(dir: &Path) -> PathBuf {
    let mut s = granum_io::scenario::Preset::Smoke.scenario();
    s.name = "killtest".into();
    s.stages.shear_time = 80.0;
    s.output.checkpoint_every = 4.0;
    s.output.store_samples = true;
    let p = dir.join("cell.toml");
    std::fs::write(&p, s.resolved_toml()).unwrap();
    p
}

fn digest(dir: &Path) -> String {
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("run.json")).unwrap()).unwrap();
    s["state_digest"].as_str().unwrap().to_string()
}

fn metric_bits(dir: &Path) -> Vec<u64> {
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("metrics.json")).unwrap()).unwrap();
    let mut v = vec![m["s_over_d"]["value"].as_f64().unwrap().to_bits()];
    v.push(m["skew_max"]["value"].as_f64().unwrap().to_bits());
    v.push(m["p_mean"]["value"].as_f64().unwrap().to_bits());
    for x in m["profile"].as_array().unwrap() {
        v.push(x.as_f64().unwrap_or(f64::NAN).to_bits());
    }
    v
}

#[test]
fn cell_killed_20_times_ends_bit_identical() {
    let tmp = tempfile::tempdir().unwrap();
    let scn = scenario_file(tmp.path());
    let reference = tmp.path().join("ref");
    let t0 = Instant::now();
    let st = granum()
        .arg("run")
        .arg(&scn)
        .arg("--out")
        .arg(&reference)
        .stderr(Stdio::null())
        .status()
        .unwrap();
    assert!(st.success());
    let t_ref = t0.elapsed().as_secs_f64();

    let dir = tmp.path().join("killed");
    // deterministic pseudo-random delays
    let mut rng = SplitMix64::new(2026);
    let mut kills = 0;
    let mut stages_hit = std::collections::BTreeSet::new();
    // one abort half-way through the 3rd checkpoint write of the first process
    let st = granum()
        .arg("run")
        .arg(&scn)
        .arg("--out")
        .arg(&dir)
        .env("GRANUM_FAULT_ABORT_IN_CHECKPOINT", "3")
        .stderr(Stdio::null())
        .status()
        .unwrap();
    assert!(!st.success(), "the injected abort did not happen");
    assert!(
        dir.read_dir().unwrap().any(|e| e
            .unwrap()
            .file_name()
            .to_string_lossy()
            .contains(".tmp-granum-")),
        "no half-written temporary file was left behind"
    );
    while kills < 20 {
        let mut child = granum()
            .arg("run")
            .arg(&scn)
            .arg("--out")
            .arg(&dir)
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        // spread over the whole run: each kill lands within 1/12 of the
        // uninterrupted run time after the restart
        let delay = 0.03 + rng.next_f64() * t_ref / 12.0;
        std::thread::sleep(Duration::from_secs_f64(delay));
        if child.try_wait().unwrap().is_some() {
            break; // finished before we could kill it
        }
        child.kill().unwrap(); // SIGKILL
        child.wait().unwrap();
        kills += 1;
        if let Ok(text) = std::fs::read_to_string(dir.join("timeseries.csv")) {
            if let Some(last) = text.lines().last() {
                stages_hit.insert(last.split(',').next().unwrap_or("").to_string());
            }
        }
    }
    let st = granum()
        .arg("run")
        .arg(&scn)
        .arg("--out")
        .arg(&dir)
        .stderr(Stdio::null())
        .status()
        .unwrap();
    assert!(st.success());
    eprintln!("{kills} kills, stages reached at kill time: {stages_hit:?}");
    assert!(kills >= 10, "only {kills} kills landed");
    assert_eq!(
        digest(&dir),
        digest(&reference),
        "final state differs after {kills} kills"
    );
    assert!(
        std::fs::read(dir.join("cg_blocks.bin")).unwrap()
            == std::fs::read(reference.join("cg_blocks.bin")).unwrap(),
        "CG block sums differ after {kills} kills"
    );
    assert_eq!(metric_bits(&dir), metric_bits(&reference));
    assert!(
        std::fs::read(dir.join("timeseries.csv")).unwrap()
            == std::fs::read(reference.join("timeseries.csv")).unwrap(),
        "time series differ"
    );
}

#[test]
fn study_killed_mid_campaign_loses_nothing_and_reruns_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let reference = tmp.path().join("ref");
    let st = granum()
        .args(["study", "--preset", "smoke", "--jobs", "2", "--out"])
        .arg(&reference)
        .stderr(Stdio::null())
        .status()
        .unwrap();
    assert!(st.success());
    let out = tmp.path().join("killed");
    // run the study in its own process group and kill the whole group
    let mut child = granum()
        .args(["study", "--preset", "smoke", "--jobs", "1", "--out"])
        .arg(&out)
        .stderr(Stdio::null())
        .process_group(0)
        .spawn()
        .unwrap();
    // wait until the first point is done, then kill mid-way through the next
    let first_done = Instant::now();
    loop {
        let done = std::fs::read_dir(&out)
            .map(|d| {
                d.flatten()
                    .filter(|e| e.path().join("done").exists())
                    .count()
            })
            .unwrap_or(0);
        if done >= 1 || first_done.elapsed() > Duration::from_secs(120) {
            break;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    std::thread::sleep(Duration::from_millis(700));
    let pgid = child.id() as i32;
    let _ = Command::new("kill")
        .args(["-9", "--", &format!("-{pgid}")])
        .status();
    let _ = child.wait();
    let done_before: Vec<(PathBuf, std::time::SystemTime)> = std::fs::read_dir(&out)
        .unwrap()
        .flatten()
        .filter(|e| e.path().join("done").exists())
        .map(|e| {
            (
                e.path(),
                std::fs::metadata(e.path().join("metrics.json"))
                    .unwrap()
                    .modified()
                    .unwrap(),
            )
        })
        .collect();
    assert!(
        !done_before.is_empty() && done_before.len() < 4,
        "{} points done at the kill",
        done_before.len()
    );
    // stale lock of the killed process: the new study takes over
    let o = granum()
        .args(["study", "--preset", "smoke", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for (p, t) in &done_before {
        let now = std::fs::metadata(p.join("metrics.json"))
            .unwrap()
            .modified()
            .unwrap();
        assert_eq!(*t, now, "{} was run twice", p.display());
    }
    // the same table, minus wall times
    let strip = |p: &Path| -> Vec<String> {
        let text = std::fs::read_to_string(p.join("study.csv")).unwrap();
        let wall = text
            .lines()
            .next()
            .unwrap()
            .split(',')
            .position(|c| c == "wall_time_s")
            .expect("study.csv has a wall_time_s column");
        text.lines()
            .map(|l| {
                let mut c: Vec<&str> = l.split(',').collect();
                c.remove(wall);
                c.join(",")
            })
            .collect()
    };
    assert_eq!(strip(&out), strip(&reference));
}
