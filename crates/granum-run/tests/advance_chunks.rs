//! `CellRun::advance` hands the engine runs of many steps (up to the next
//! stage test, the end of the shear or the caller's limit) instead of one
//! step at a time. The stages must still end at the same steps, with the
//! same verdicts and the same bits, as when the caller asks for one step per
//! call (which is stepping one by one): a run that overshot the end of the
//! shear, skipped a settling test or a removal of trapped particles, or
//! ended a stage one step late would differ here.

use granum_io::scenario::Preset;
use granum_run::cell::{CellRun, Progress, Stage};
use granum_run::checkpoint::state_digest;
use granum_run::run::cell_spec;

/// Each stage's end (stage, step count, time bits, settled) and the final
/// state digest of a smoke cell run to its end, `chunk` steps per call.
fn whole_cell(chunk: u64, threads: usize) -> (Vec<(String, u64, u64, bool)>, u64) {
    let mut scn = Preset::Smoke.scenario();
    // about 600 steps of shear (dt ≈ 0.005), ending between two of the
    // stage tests (every 101 steps) and inside a chunk of 37 or 1000
    scn.stages.shear_time = 3.0;
    let spec = cell_spec(&scn, threads);
    let mut run = CellRun::start(spec).expect("walls stage starts");
    let mut ends = Vec::new();
    while run.stage != Stage::Done {
        match run.advance(chunk).expect("the cell steps") {
            Progress::Running => {
                assert!(run.last_steps == chunk, "a short run without a stage end")
            }
            Progress::StageDone { finished, settled } => ends.push((
                finished.name().to_string(),
                run.sim.step_count(),
                run.sim.time().to_bits(),
                settled,
            )),
        }
    }
    (ends, state_digest(&run.sim.state()))
}

#[test]
fn stages_end_at_the_same_steps_whatever_the_chunk() {
    let one = whole_cell(1, 1);
    assert_eq!(
        one.0.len(),
        3,
        "walls, fill and shear each end once: {:?}",
        one.0
    );
    let shear = one.0[2].1;
    assert!(
        shear > 101 && !shear.is_multiple_of(101) && !shear.is_multiple_of(37),
        "the shear stage ends between tests and inside a chunk: {shear} steps"
    );
    for (chunk, threads) in [(37, 1), (1000, 1), (1000, 2)] {
        let got = whole_cell(chunk, threads);
        assert_eq!(
            got, one,
            "{chunk} steps per call on {threads} thread(s) against one step per call"
        );
    }
}
