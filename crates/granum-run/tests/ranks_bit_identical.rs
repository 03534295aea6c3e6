//! The smoke cell through every stage (walls, fill, shear) on 2 and 3
//! ranks (threads of this process standing in for MPI processes) ends with
//! the one-process state digest; a run stopped under 2 ranks resumes under
//! 3 and under 1 to the same digest; only rank 0 writes files.

use granum_dist::LocalComm;
use granum_io::scenario::{Preset, Scenario};
use granum_run::engine::Ranks;
use granum_run::run::{run_cell, NoSampler, RunOptions, RunOutcome};
use std::path::Path;
use std::rc::Rc;

fn smoke() -> Scenario {
    let mut s = Preset::Smoke.scenario();
    s.stages.shear_time = 30.0;
    s.output.checkpoint_every = 10.0;
    s
}

/// The state digest of a run in `dir` on `ranks` ranks (each rank's own
/// answer), or None where a rank stopped early.
fn digests(dir: &Path, ranks: usize, stop_after: Option<u64>) -> Vec<Option<String>> {
    let scn = smoke();
    LocalComm::run(ranks, |c| {
        let opts = RunOptions {
            ranks: Ranks::Many(Rc::new(c)),
            stop_after_checkpoints: stop_after,
            ..RunOptions::default()
        };
        match run_cell(dir, &scn, &mut NoSampler, opts).unwrap() {
            RunOutcome::Finished(s) => Some(s.state_digest),
            RunOutcome::Interrupted => None,
        }
    })
}

/// The run on one process: its directory and summary.
fn one_process() -> (tempfile::TempDir, granum_run::run::RunSummary) {
    let dir = tempfile::tempdir().unwrap();
    let RunOutcome::Finished(one) =
        run_cell(dir.path(), &smoke(), &mut NoSampler, RunOptions::default()).unwrap()
    else {
        panic!("one process did not finish")
    };
    (dir, one)
}

#[test]
fn every_stage_on_several_ranks_gives_the_one_process_digest() {
    let (one_dir, one) = one_process();
    for ranks in [2, 3] {
        let dir = tempfile::tempdir().unwrap();
        let got = digests(dir.path(), ranks, None);
        for (r, d) in got.iter().enumerate() {
            assert_eq!(
                d.as_deref(),
                Some(one.state_digest.as_str()),
                "{ranks} ranks, rank {r}"
            );
        }
        // rank 0 wrote the run's files, with the same rows
        let read = |d: &Path, f: &str| std::fs::read_to_string(d.join(f)).unwrap();
        assert_eq!(
            read(dir.path(), "timeseries.csv"),
            read(one_dir.path(), "timeseries.csv")
        );
        assert!(read(dir.path(), "run.json").contains(&one.state_digest));
    }
}

#[test]
fn a_run_stopped_on_two_ranks_resumes_on_three_and_on_one() {
    let (_one_dir, one) = one_process();
    // stopped inside the fill, then inside the shear
    let dir = tempfile::tempdir().unwrap();
    assert_eq!(digests(dir.path(), 2, Some(3)), vec![None, None]);
    let again = digests(dir.path(), 3, None);
    assert!(again
        .iter()
        .all(|d| d.as_deref() == Some(one.state_digest.as_str())));
    let dir = tempfile::tempdir().unwrap();
    assert_eq!(digests(dir.path(), 2, Some(5)), vec![None, None]);
    let RunOutcome::Finished(s) =
        run_cell(dir.path(), &smoke(), &mut NoSampler, RunOptions::default()).unwrap()
    else {
        panic!("resume on one process did not finish")
    };
    assert_eq!(s.state_digest, one.state_digest);
}
