//! Golden state: the exact bits of a short, fixed smoke cell.
//!
//! Every other determinism test compares one run with another, so a change
//! that moves every code path alike (a reordered sum, a new rounding, a
//! fused multiply-add in a kernel) passes them all. This test pins the state
//! digest and a few diagnostics of one short cell (walls, fill and shear, the
//! full contact law with rolling and torsion resistance) on one and on two
//! threads. When it fails, the physics' bits have changed: if that was meant,
//! say why in the commit and update the pinned values below (the test prints
//! the new ones).

use granum_io::scenario::Preset;
use granum_study::cell::{CellRun, Progress};
use granum_study::checkpoint::state_digest;
use granum_study::run::cell_spec;

/// Pinned on x86_64 with the AVX2 lane kernel and on the scalar path alike
/// (they are bit-identical by construction).
const DIGEST: u64 = 0xadbf_6651_f805_1c6f;
const CONTACTS: usize = 823;
const E_KIN_BITS: u64 = 0x3fd5_a864_5044_2632;

fn advance(run: &mut CellRun, steps: u64) {
    let mut done = 0;
    while done < steps {
        match run.advance(steps - done) {
            Ok(Progress::Running) => {}
            Ok(Progress::StageDone { finished, .. }) => {
                panic!("stage {} ended after {done} steps", finished.name())
            }
            Err(e) => panic!("stopped after {done} steps: {e}"),
        }
        done += run.last_steps;
    }
}

fn golden_run(threads: usize) -> (u64, usize, u64) {
    let mut scn = Preset::Smoke.scenario();
    scn.contact.mu_r = 0.3;
    scn.contact.mu_t = 0.3;
    let spec = cell_spec(&scn, threads);
    let mut run = CellRun::start(spec).expect("walls stage starts");
    advance(&mut run, 1500);
    run.end_stage_now().expect("fill starts");
    advance(&mut run, 1000);
    run.end_stage_now().expect("shear starts");
    advance(&mut run, 1500);
    let d = run.sim.diagnostics();
    (
        state_digest(&run.sim.state()),
        d.contacts,
        d.e_kin_trans.to_bits(),
    )
}

#[test]
fn short_smoke_cell_has_the_pinned_bits() {
    for threads in [1, 2] {
        let (digest, contacts, e_kin) = golden_run(threads);
        eprintln!(
            "threads {threads}: digest {digest:#018x}, contacts {contacts}, e_kin_trans bits {e_kin:#018x} ({})",
            f64::from_bits(e_kin)
        );
        assert_eq!(
            (digest, contacts, e_kin),
            (DIGEST, CONTACTS, E_KIN_BITS),
            "threads {threads}: the physics' bits changed (see the module doc)"
        );
    }
}
