//! The study lock is an OS file lock, released when its process ends: a lock
//! file left behind by a killed process (on this host or another, in a SLURM
//! job or not) holds nothing and is taken over, and the message names the old
//! owner; a lock held by a live process refuses, naming it.

use std::process::Command;

fn collect(out: &std::path::Path, slurm_job: Option<&str>) -> std::process::Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_granum"));
    c.args(["study", "--preset", "smoke", "--collect", "--out"])
        .arg(out)
        .env_remove("SLURM_JOB_ID");
    if let Some(j) = slurm_job {
        c.env("SLURM_JOB_ID", j);
    }
    c.output().unwrap()
}

#[test]
fn a_lock_file_left_behind_is_taken_over_and_a_held_one_refuses() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("s");
    std::fs::create_dir_all(&out).unwrap();
    let lock = out.join(granum_study::lock::STUDY_LOCK);
    // what a process killed on another node leaves behind
    std::fs::write(&lock, "1\nanother-host.invalid\nslurm=4242\n").unwrap();
    let o = collect(&out, Some("777"));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("stale lock"), "{err}");
    assert!(
        err.contains("process 1 on host another-host.invalid (SLURM job 4242)"),
        "{err}"
    );
    assert!(!lock.exists(), "released at the end");

    // held by a live process (this one): refused, whatever job asks
    let held = granum_study::lock::DirLock::study(&out).unwrap();
    let o = collect(&out, Some("4242"));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{err}");
    assert!(
        err.contains(&format!(
            "in use by another granum study (process {} on host {}",
            std::process::id(),
            granum_study::lock::host_name()
        )),
        "{err}"
    );
    drop(held);
    assert!(!lock.exists());
}
