//! Golden state: the exact bits of a short, fixed smoke cell.
//!
//! Every other determinism test compares one run with another, so a change
//! that moves every code path alike (a reordered sum, a new rounding, a
//! fused multiply-add in a kernel) passes them all. This test pins the state
//! digest and a few diagnostics of one short cell (walls, fill and shear) on
//! one and on two threads, with the full contact law (rolling and torsion
//! resistance), with sliding and rolling only, and with sliding only (the
//! engine then keeps no torsion springs, or no rolling and torsion springs
//! and no couples). When it fails, the physics' bits have changed: if that was meant,
//! say why in the commit and update the pinned values below (the test prints
//! the new ones).

use granum_io::scenario::Preset;
use granum_run::cell::{CellRun, Progress};
use granum_run::checkpoint::state_digest;
use granum_run::run::cell_spec;

/// Pinned on x86_64 with the AVX2 lane kernel and on the scalar path alike
/// (they are bit-identical by construction).
const DIGEST: u64 = 0xadbf_6651_f805_1c6f;
const CONTACTS: usize = 823;
const E_KIN_BITS: u64 = 0x3fd5_a864_5044_2632;

/// (digest, contacts, kinetic-energy bits) of one run.
type Pinned = (u64, usize, u64);

/// (mu_r, mu_t) and the pinned digest, contacts and kinetic-energy bits of
/// the sliding-and-rolling and the sliding-only cells (pinned before the
/// springs were stored per kind).
const PARTIAL: [((f64, f64), Pinned); 2] = [
    (
        (0.3, 0.0),
        (0xa507_c3d9_7dc3_76cc, 816, 0x3fd3_504a_c9de_3286),
    ),
    (
        (0.0, 0.0),
        (0x42f7_cac1_1dc4_d39c, 951, 0x3fde_ec95_59b7_3b36),
    ),
];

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

fn golden_run(threads: usize, mu_r: f64, mu_t: f64) -> (u64, usize, u64) {
    let mut scn = Preset::Smoke.scenario();
    scn.contact.mu_r = mu_r;
    scn.contact.mu_t = mu_t;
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
        let (digest, contacts, e_kin) = golden_run(threads, 0.3, 0.3);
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

#[test]
fn partial_laws_have_the_pinned_bits() {
    let mut changed = Vec::new();
    for ((mu_r, mu_t), pinned) in PARTIAL {
        for threads in [1, 2] {
            let got = golden_run(threads, mu_r, mu_t);
            eprintln!(
                "mu_r {mu_r}, mu_t {mu_t}, threads {threads}: digest {:#018x}, contacts {}, e_kin_trans bits {:#018x}",
                got.0, got.1, got.2
            );
            if got != pinned {
                changed.push(format!("mu_r {mu_r}, mu_t {mu_t}, threads {threads}"));
            }
        }
    }
    assert!(
        changed.is_empty(),
        "the physics' bits changed (see the module doc): {changed:?}"
    );
}
