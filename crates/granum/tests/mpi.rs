//! One cell over MPI processes (`mpirun -n N granum ...`, the `mpi` build):
//!
//! - the smoke preset through every stage on 1-4 ranks x 1-2 threads ends
//!   with the state digest, metrics and time series of one process;
//! - the reference cell's shear state (bench/lammps/settled.data) stepped
//!   on 1-4 ranks gives one digest;
//! - one rank killed (SIGKILL) mid-run: mpirun ends, naming the rank,
//!   instead of hanging, the last checkpoint is intact, and the run
//!   resumes on 3 ranks to the one-process digest.
//!
//! Skipped with a message where `mpirun` is missing; under CI (`CI=true`)
//! it fails instead (scripts/mpi-test.sh installs Open MPI and runs it).

#![cfg(all(unix, feature = "mpi"))]

use granum_io::scenario::{Preset, Scenario};
use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn granum() -> Command {
    Command::new(env!("CARGO_BIN_EXE_granum"))
}

/// `mpirun -n N granum ARGS` (as root where need be, more ranks than cores allowed).
fn mpirun(n: usize, args: &[&str]) -> Command {
    let mut c = Command::new("mpirun");
    c.args(["--oversubscribe", "-n", &n.to_string()])
        .arg(env!("CARGO_BIN_EXE_granum"))
        .args(args)
        .env("OMPI_ALLOW_RUN_AS_ROOT", "1")
        .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1");
    c
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

fn ok(mut c: Command) -> String {
    let o = c.output().expect("command starts");
    assert!(o.status.success(), "{c:?} failed:\n{}", text(&o));
    text(&o)
}

/// Whether mpirun is here; under CI its absence fails the test.
fn have_mpirun() -> bool {
    let here = Command::new("mpirun")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    if !here {
        assert!(
            std::env::var("CI").as_deref() != Ok("true"),
            "mpirun not found under CI: scripts/mpi-test.sh installs Open MPI"
        );
        eprintln!("skipped: no mpirun (scripts/install-mpi.sh installs Open MPI)");
    }
    here
}

fn smoke_file(dir: &Path, shear_time: f64) -> String {
    let mut s: Scenario = Preset::Smoke.scenario();
    s.stages.shear_time = shear_time;
    s.output.checkpoint_every = 5.0;
    let f = dir.join("smoke.toml");
    std::fs::write(&f, s.resolved_toml()).unwrap();
    f.display().to_string()
}

fn digest(run_dir: &Path) -> String {
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run_dir.join("run.json")).unwrap()).unwrap();
    j["state_digest"].as_str().unwrap().to_string()
}

/// metrics.json without the measured wall time.
fn metrics(run_dir: &Path) -> String {
    let m = std::fs::read_to_string(run_dir.join("metrics.json")).unwrap();
    m.lines()
        .filter(|l| !l.contains("wall_time_s"))
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn the_smoke_preset_on_one_to_four_ranks_is_one_process_to_the_bit() {
    if !have_mpirun() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let scn = smoke_file(tmp.path(), 40.0);
    let one = tmp.path().join("one");
    ok({
        let mut c = granum();
        c.args(["run", &scn, "--out"]).arg(&one);
        c
    });
    let want = digest(&one);
    for (n, threads) in [(1, 1), (2, 1), (2, 2), (3, 1), (4, 1)] {
        let d = tmp.path().join(format!("r{n}t{threads}"));
        let out = ok({
            let mut c = mpirun(
                n,
                &["run", &scn, "--threads", &threads.to_string(), "--out"],
            );
            c.arg(&d);
            c
        });
        assert_eq!(digest(&d), want, "{n} ranks x {threads} threads:\n{out}");
        assert_eq!(metrics(&d), metrics(&one), "{n} ranks x {threads} threads");
        assert_eq!(
            std::fs::read(d.join("timeseries.csv")).unwrap(),
            std::fs::read(one.join("timeseries.csv")).unwrap()
        );
        if n > 1 {
            // one rank reports
            assert_eq!(out.matches("done:").count(), 1, "{out}");
        }
    }
}

#[test]
fn the_reference_shear_state_on_one_to_four_ranks_gives_one_digest() {
    if !have_mpirun() {
        return;
    }
    let data = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../bench/lammps/settled.data"
    );
    let digest_of = |out: &str| {
        out.split("digest ")
            .nth(1)
            .and_then(|s| s.split(';').next())
            .unwrap_or_else(|| panic!("no digest in:\n{out}"))
            .to_string()
    };
    let args = ["bench", "ranks", "--lammps-data", data, "--steps", "404"];
    let want = digest_of(&ok({
        let mut c = granum();
        c.args(args);
        c
    }));
    for (n, threads) in [(2, 1), (2, 2), (3, 1), (4, 1)] {
        let mut a = args.to_vec();
        let t = threads.to_string();
        a.extend(["--threads", &t]);
        let out = ok(mpirun(n, &a));
        assert_eq!(
            digest_of(&out),
            want,
            "{n} ranks x {threads} threads:\n{out}"
        );
        assert!(out.contains("migrations"), "{out}");
    }
}

#[test]
fn a_killed_rank_ends_the_job_and_the_run_resumes_on_other_ranks() {
    if !have_mpirun() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let scn = smoke_file(tmp.path(), 120.0);
    let one = tmp.path().join("one");
    ok({
        let mut c = granum();
        c.args(["run", &scn, "--out"]).arg(&one);
        c
    });
    let d = tmp.path().join("killed");
    let mut job = mpirun(2, &["run", &scn, "--out", d.to_str().unwrap()])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // wait for the shear stage's first checkpoints, then kill rank 1
    let t0 = Instant::now();
    let ts = d.join("timeseries.csv");
    while std::fs::read_to_string(&ts).map_or(0, |s| s.lines().count()) < 40 {
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "the run did not get going"
        );
        assert!(
            job.try_wait().unwrap().is_none(),
            "the run ended before the kill"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    let pids = Command::new("pgrep")
        .args(["-f", &format!("granum run {scn} --out {}", d.display())])
        .output()
        .unwrap();
    let pids: Vec<u32> = String::from_utf8_lossy(&pids.stdout)
        .split_whitespace()
        .filter_map(|p| p.parse().ok())
        .filter(|&p| p != job.id())
        .collect();
    assert_eq!(pids.len(), 2, "two ranks running: {pids:?}");
    let rank1 = *pids.iter().max().unwrap();
    Command::new("kill")
        .args(["-9", &rank1.to_string()])
        .status()
        .unwrap();
    // the job ends rather than hang, and says which process died
    let t1 = Instant::now();
    let status = loop {
        if let Some(s) = job.try_wait().unwrap() {
            break s;
        }
        assert!(
            t1.elapsed() < Duration::from_secs(60),
            "mpirun hangs after a rank was killed"
        );
        std::thread::sleep(Duration::from_millis(100));
    };
    let out = text(&job.wait_with_output().unwrap());
    assert!(!status.success(), "{out}");
    assert!(
        out.contains("signal 9") || out.contains("Killed") || out.contains("killed"),
        "mpirun names the killed process:\n{out}"
    );
    // resumed on 3 ranks from the last good checkpoint: the one-process end
    let out = ok(mpirun(3, &["run", "--resume", d.to_str().unwrap()]));
    assert_eq!(digest(&d), digest(&one), "{out}");
}

/// Whether a one-node SLURM is up (scripts/slurm-local.sh up); under CI its
/// absence fails the test (.ci/run brings it up before the MPI tests).
fn have_slurm() -> bool {
    let up = Command::new("sinfo")
        .args(["-h", "-o", "%T"])
        .output()
        .is_ok_and(|o| {
            let s = String::from_utf8_lossy(&o.stdout);
            o.status.success() && ["idle", "mixed", "allocated"].contains(&s.trim())
        });
    if !up {
        assert!(
            std::env::var("CI").as_deref() != Ok("true"),
            "no running SLURM under CI: scripts/slurm-local.sh up"
        );
        eprintln!("skipped: no running SLURM (scripts/slurm-local.sh up)");
    }
    up
}

#[test]
fn a_study_point_submitted_on_two_ranks_equals_the_local_one() {
    if !have_mpirun() || !have_slurm() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let (local, cluster) = (tmp.path().join("local"), tmp.path().join("cluster"));
    let study = |out: &Path, extra: &[&str]| {
        let mut c = granum();
        c.args(["study", "--preset", "smoke", "--points", "A_0", "--out"])
            .arg(out)
            .args(extra);
        c
    };
    ok(study(&local, &["--jobs", "1"]));
    let out = ok(study(
        &cluster,
        &[
            "--scheduler",
            "slurm",
            "--ranks",
            "2",
            "--slurm-time",
            "00:10:00",
        ],
    ));
    assert!(out.contains("2 MPI ranks"), "{out}");
    let script = std::fs::read_to_string(
        cluster
            .join(granum_study::scheduler::SLURM_DIR)
            .join("array.sh"),
    )
    .unwrap();
    assert!(script.contains("#SBATCH --ntasks=2"), "{script}");
    let point = cluster.join("ms0_mr0_mt0");
    let t0 = Instant::now();
    while !point.join("metrics.json").is_file() || !point.join("done").is_file() {
        if t0.elapsed() > Duration::from_secs(400) {
            let log = std::fs::read_to_string(point.join("point.log")).unwrap_or_default();
            let q = Command::new("squeue").arg("-a").output().map(|o| text(&o));
            panic!("the 2-rank point did not finish: {q:?}\n{log}");
        }
        std::thread::sleep(Duration::from_millis(500));
    }
    let status = ok({
        let mut c = granum();
        c.args(["study", "--status"]).arg(&cluster);
        c
    });
    assert!(status.contains("(2 ranks)"), "{status}");
    let lp = local.join("ms0_mr0_mt0");
    assert_eq!(digest(&point), digest(&lp));
    assert_eq!(metrics(&point), metrics(&lp));
    let log = std::fs::read_to_string(point.join("point.log")).unwrap();
    assert!(log.contains("2 ranks"), "{log}");
}
