//! Damaged files and full disks. Every damaged checkpoint is
//! detected (checksum, length, version, kind) and the run falls back to the
//! previous good one, ending bit-identical to an uninterrupted run; a write
//! that fails for lack of space stops the run with a clear message and leaves
//! the last checkpoint intact, so the run can be resumed elsewhere.

use granum_io::container;
use granum_io::scenario::{Preset, Scenario};
use granum_run::run::{
    run_cell, NoSampler, RunOptions, RunOutcome, CHECKPOINT_KIND, CHECKPOINT_VERSION,
};
use std::path::Path;

fn scenario() -> Scenario {
    let mut s = Preset::Smoke.scenario();
    s.stages.shear_time = 12.0;
    s.output.checkpoint_every = 2.0;
    s
}

fn finish(dir: &Path, scn: &Scenario) -> String {
    match run_cell(dir, scn, &mut NoSampler, RunOptions::default()).unwrap() {
        RunOutcome::Finished(s) => s.state_digest,
        RunOutcome::Interrupted => panic!("not finished"),
    }
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        if e.file_type().unwrap().is_file() {
            std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
        }
    }
}

#[test]
fn damaged_checkpoints_fall_back_to_the_previous_good_one() {
    let scn = scenario();
    let reference = tempfile::tempdir().unwrap();
    let want = finish(reference.path(), &scn);

    // a run stopped mid-shear, with checkpoint.bin and checkpoint.prev.bin
    let base = tempfile::tempdir().unwrap();
    let opts = RunOptions {
        stop_after_checkpoints: Some(6),
        ..Default::default()
    };
    run_cell(base.path(), &scn, &mut NoSampler, opts).unwrap();
    let good = std::fs::read(base.path().join("checkpoint.bin")).unwrap();
    let payload = container::read(
        &base.path().join("checkpoint.bin"),
        CHECKPOINT_KIND,
        &[CHECKPOINT_VERSION],
    )
    .unwrap();

    type Damage = Box<dyn Fn(&Path)>;
    let mut cases: Vec<(String, Damage)> = Vec::new();
    for k in 0..8usize {
        let at = (k * 7919 + 13) % good.len();
        let g = good.clone();
        cases.push((
            format!("bit flip at byte {at}"),
            Box::new(move |p: &Path| {
                let mut b = g.clone();
                b[at] ^= 1 << (k % 8);
                std::fs::write(p, b).unwrap();
            }),
        ));
    }
    for frac in [0.0, 0.1, 0.5, 0.999] {
        let g = good.clone();
        cases.push((
            format!("truncated to {:.1}%", frac * 100.0),
            Box::new(move |p: &Path| {
                std::fs::write(p, &g[..(g.len() as f64 * frac) as usize]).unwrap();
            }),
        ));
    }
    let pl = payload.clone();
    cases.push((
        "unsupported version".into(),
        Box::new(move |p: &Path| container::write_atomic(p, CHECKPOINT_KIND, 99, &pl).unwrap()),
    ));
    let pl = payload.clone();
    cases.push((
        "wrong kind".into(),
        Box::new(move |p: &Path| {
            container::write_atomic(p, "samples", CHECKPOINT_VERSION, &pl).unwrap()
        }),
    ));
    let mut survived = 0;
    for (what, damage) in &cases {
        let dir = tempfile::tempdir().unwrap();
        copy_dir(base.path(), dir.path());
        damage(&dir.path().join("checkpoint.bin"));
        let got = finish(dir.path(), &scn);
        assert_eq!(got, want, "{what}: resumed run differs");
        survived += 1;
    }
    eprintln!(
        "{survived} of {} damaged checkpoints recovered from the previous one",
        cases.len()
    );
    assert_eq!(survived, cases.len());

    // both damaged: refused, naming the file and the damage
    let dir = tempfile::tempdir().unwrap();
    copy_dir(base.path(), dir.path());
    for f in ["checkpoint.bin", "checkpoint.prev.bin"] {
        let mut b = std::fs::read(dir.path().join(f)).unwrap();
        let n = b.len() / 3;
        b[n] ^= 0xff;
        std::fs::write(dir.path().join(f), b).unwrap();
    }
    let err = run_cell(dir.path(), &scn, &mut NoSampler, RunOptions::default())
        .expect_err("refused")
        .to_string();
    assert!(
        err.contains("checkpoint.prev.bin") || err.contains("checkpoint.bin"),
        "{err}"
    );
    assert!(
        err.to_lowercase().contains("checksum") || err.to_lowercase().contains("corrupt"),
        "{err}"
    );
}

#[test]
fn a_full_disk_stops_the_run_cleanly_and_it_resumes_elsewhere() {
    let scn = scenario();
    let mnt = tempfile::tempdir().unwrap();
    let ok = std::process::Command::new("mount")
        .args(["-t", "tmpfs", "-o", "size=300k", "tmpfs"])
        .arg(mnt.path())
        .status()
        .map(|s| s.success())
        .unwrap_or(false);
    if !ok {
        eprintln!("skipped: cannot mount a small tmpfs here (needs root)");
        return;
    }
    struct Unmount<'a>(&'a Path);
    impl Drop for Unmount<'_> {
        fn drop(&mut self) {
            let _ = std::process::Command::new("umount").arg(self.0).status();
        }
    }
    let _guard = Unmount(mnt.path());
    let dir = mnt.path().join("run");
    let err = run_cell(&dir, &scn, &mut NoSampler, RunOptions::default())
        .expect_err("the disk fills up")
        .to_string();
    eprintln!("disk full: {err}");
    assert!(
        err.contains("No space left") || err.contains("space"),
        "{err}"
    );
    assert!(
        err.contains(&mnt.path().display().to_string()),
        "the message names the file: {err}"
    );
    // no temporary files left behind, and the last checkpoint is complete
    let leftovers: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".tmp-granum-"))
        .collect();
    assert!(leftovers.is_empty(), "temporaries left: {leftovers:?}");
    let moved = tempfile::tempdir().unwrap();
    copy_dir(&dir, moved.path());
    let reference = tempfile::tempdir().unwrap();
    assert_eq!(finish(moved.path(), &scn), finish(reference.path(), &scn));
}

#[test]
fn a_numerical_blow_up_is_caught_with_step_particles_and_a_stable_dt() {
    let mut scn = scenario();
    scn.time.dt_over_tc = 0.9;
    scn.time.allow_unstable_dt = true;
    let dir = tempfile::tempdir().unwrap();
    let err = run_cell(dir.path(), &scn, &mut NoSampler, RunOptions::default())
        .expect_err("an unstable step blows up")
        .to_string();
    eprintln!("blow-up: {err}");
    assert!(err.contains("step"), "{err}");
    assert!(err.contains("particle id"), "{err}");
    assert!(err.contains("largest stable"), "{err}");
    // the run never wrote a checkpoint after the blow-up: whatever exists is valid
    for f in ["checkpoint.bin", "checkpoint.prev.bin"] {
        let p = dir.path().join(f);
        if p.exists() {
            container::read(&p, CHECKPOINT_KIND, &[CHECKPOINT_VERSION]).unwrap();
        }
    }
}
