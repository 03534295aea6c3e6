//! On-the-fly and offline coarse graining of the same run give
//! identical block sums (bit for bit), and a resumed run gives the same
//! accumulator as an uninterrupted one.

use granum_io::scenario::{Preset, WindowStart};
use granum_run::cgrun::{coarse_grain_stored, CgSampler, CgSettings};
use granum_run::run::{run_cell, RunOptions, RunOutcome};

fn scenario() -> granum_io::scenario::Scenario {
    let mut s = Preset::Smoke.scenario();
    s.stages.shear_time = 40.0;
    s.cg.window_start = WindowStart::At(10.0);
    s.cg.sample_every = 2.0;
    s.output.checkpoint_every = 10.0;
    s.output.store_samples = true;
    s
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

#[test]
fn online_and_offline_cg_are_identical_and_survive_a_resume() {
    let scn = scenario();
    let settings = CgSettings::from_scenario(&scn);

    let a = tempfile::tempdir().unwrap();
    let mut online = CgSampler::new(settings.clone(), Some(a.path().join("samples.bin"))).unwrap();
    let out = run_cell(a.path(), &scn, &mut online, RunOptions::default()).unwrap();
    assert!(matches!(out, RunOutcome::Finished(_)));
    assert!(
        online.avg.n_samples() >= 15,
        "{} samples",
        online.avg.n_samples()
    );

    let offline = coarse_grain_stored(&a.path().join("samples.bin"), &settings).unwrap();
    assert_eq!(offline.state().counts, online.avg.state().counts);
    assert_eq!(bits(&offline.state().sums), bits(&online.avg.state().sums));
    let (fa, fb) = (online.avg.fields().unwrap(), offline.fields().unwrap());
    assert_eq!(fa, fb);

    // killed after the 5th checkpoint (mid-shear), resumed with a fresh sampler
    let b = tempfile::tempdir().unwrap();
    let mut s1 = CgSampler::new(settings.clone(), Some(b.path().join("samples.bin"))).unwrap();
    let opts = RunOptions {
        stop_after_checkpoints: Some(5),
        ..Default::default()
    };
    assert_eq!(
        run_cell(b.path(), &scn, &mut s1, opts).unwrap(),
        RunOutcome::Interrupted
    );
    drop(s1);
    let mut s2 = CgSampler::new(settings.clone(), Some(b.path().join("samples.bin"))).unwrap();
    run_cell(b.path(), &scn, &mut s2, RunOptions::default()).unwrap();
    assert_eq!(bits(&s2.avg.state().sums), bits(&online.avg.state().sums));
    // the stored samples were cut back to the checkpoint: no duplicates
    let again = coarse_grain_stored(&b.path().join("samples.bin"), &settings).unwrap();
    assert_eq!(again.state().counts, online.avg.state().counts);
    assert_eq!(bits(&again.state().sums), bits(&online.avg.state().sums));
}

#[test]
fn a_damaged_sample_file_is_refused_with_the_record_named() {
    let scn = scenario();
    let settings = CgSettings::from_scenario(&scn);
    let a = tempfile::tempdir().unwrap();
    let path = a.path().join("samples.bin");
    let mut online = CgSampler::new(settings.clone(), Some(path.clone())).unwrap();
    run_cell(a.path(), &scn, &mut online, RunOptions::default()).unwrap();
    let mut bytes = std::fs::read(&path).unwrap();
    let k = bytes.len() / 2;
    bytes[k] ^= 0x10;
    std::fs::write(&path, &bytes).unwrap();
    let err = coarse_grain_stored(&path, &settings)
        .expect_err("damage detected")
        .to_string();
    assert!(
        err.contains("samples.bin") && err.contains("checksum"),
        "{err}"
    );
    bytes.truncate(k);
    std::fs::write(&path, &bytes).unwrap();
    let err = coarse_grain_stored(&path, &settings)
        .expect_err("truncation detected")
        .to_string();
    assert!(err.contains("truncated"), "{err}");
}
