//! Cross-code test of the coarse graining on the speed reference cell
//! (bench/lammps/README.md): LAMMPS shears `settled.data` with
//! `bench/lammps/in.cgdump`, granum-ingest reads its dumps, granum-cg
//! coarse-grains them, and the fields are checked against the balances they
//! must satisfy, against LAMMPS's own per-atom forces, and against granum's
//! own run of the same state. docs/cross-code.md records the figures and
//! explains the tolerances.
//!
//! Needs `lmp` on PATH (`scripts/install-lammps.sh`; `GRANUM_LMP` names
//! another binary). Without it the test prints that it skips and passes,
//! except under `CI=true`, where it fails. `GRANUM_CROSS_DIR=<dir>` runs in
//! that directory and keeps the dumps (about 0.4 GB); dumps there from a
//! finished run with the same steps are reused.
//!
//! Release mode: `cargo test --release -p granum-ingest --test
//! lammps_cross_code -- --nocapture` prints the figures.
//!
//! The state is not quasi-static: a data file carries no contact history, so
//! both codes start with every sliding, rolling and torsion spring at zero.
//! At step 0 the contacts hold only 85 % of the weight (the frictional
//! support by the side walls is gone), and the bed oscillates vertically
//! with a period of about 3 time units (3000 steps) that decays slowly. The
//! balances below therefore carry the net-force (inertia) term; the run
//! covers one period so that the time average of that term is small.

mod cross_code;

use std::path::{Path, PathBuf};
use std::time::Instant;

use granum_cg::sums::{raw, NRAW};
use granum_cg::{
    CgParticle, CoarseGrainer, ContactKind, Domain, Fields, Gaussian, Grid, Snapshot, TimeAverager,
    XZ,
};
use granum_ingest::{open, Frame, Mapping, Partner, Source};
use granum_run::cgrun::block_fields;
use granum_run::reference::{reference_simulation, BenchModel, KernelChoice};
use granum_run::samples::SampleBuffers;

use cross_code::lammps::{
    find_lmp, lammps_atom_frames, mapping, mapping_normal_only, twist_stats, LammpsJob, DT,
};
use cross_code::results::{FrameCheck, RunResult};
use cross_code::vec3::{add3, cross3, norm3, sub3};

/// Steps of the sheared runs (one period of the bed's oscillation) and the
/// dump interval (12 frames per period, 13 frames with step 0).
const NSTEPS: u64 = 3000;
const EVERY: u64 = 250;
/// The short runs only check the contact data (roll: the rolling couples;
/// frictionless: the skew part vanishes).
const NSTEPS_SHORT: u64 = 100;
const EVERY_SHORT: u64 = 50;
const G: f64 = 1.0;

/// CG grid: x ∈ [−18.5, 18.5], z ∈ [−3.5, 32.5] with h = 0.5. The flow
/// particles lie in x ∈ [−15, 15], z ∈ [0, 29], so every kernel (Gaussian,
/// w = 1, cut off at 3w) lies inside the domain: nothing is lost at its
/// edges, and the walls need no correction.
const X0: f64 = -18.5;
const X1: f64 = 18.5;
const Z0: f64 = -3.5;
const Z1: f64 = 32.5;
const NX: usize = 74;
const NZ: usize = 72;
const LY: f64 = 20.0;
const WIDTH: f64 = 1.0;
const CUTOFF: f64 = 3.0;
/// The central band of the profiles, |x| ≤ XC: 5 from the side-wall contacts
/// at |x| ≈ 15, more than the cut-off, so no boundary force enters it.
const XC: f64 = 10.0;
/// Heights of the profile checks: above the bottom wall's contacts (z ≈ 0,
/// plus the cut-off) and well below the top surface (z ≈ 28.5), where the
/// weight above is small and relative errors grow.
const ZLO: f64 = 4.0;
const ZHI: f64 = 20.0;
/// The interior region of the skew measures.
const SKEW_X: f64 = 12.0;
const SKEW_ZHI: f64 = 25.0;

// tensor components, row-major [i][j] with i the force and j the branch
const ZX: usize = 6;
const ZZ: usize = 8;

fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// CPU seconds of this process and its waited-for children (Linux
/// /proc/self/stat: utime, stime, cutime, cstime at 100 ticks/s); `None`
/// elsewhere.
fn cpu_seconds() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/stat").ok()?;
    let rest = &s[s.rfind(')')? + 2..];
    let v: Vec<&str> = rest.split_whitespace().collect();
    let t: f64 = (11..15)
        .map(|k| v.get(k).and_then(|x| x.parse::<f64>().ok()).unwrap_or(0.0))
        .sum();
    Some(t / 100.0)
}

fn coarse_grainer() -> CoarseGrainer {
    let k = Gaussian::with_cutoff(WIDTH, CUTOFF).unwrap();
    let domain = Domain {
        lo: [X0, 0.0, Z0],
        hi: [X1, LY, Z1],
    };
    let grid = Grid::new(&XZ, domain, [NX, 1, NZ]).unwrap();
    CoarseGrainer::new(k, grid)
}

/// Per free particle (frame order): the force summed from the frame's
/// contacts plus gravity, the torque summed by granum-ingest, and the scales
/// Σ_c |F_c| and Σ_c |τ_c| of what was summed.
struct ParticleSums {
    force: Vec<[f64; 3]>,
    torque: Vec<[f64; 3]>,
    force_scale: Vec<f64>,
    torque_scale: Vec<f64>,
}

fn particle_sums(frame: &Frame) -> ParticleSums {
    let snap = &frame.snapshot;
    let n = snap.particles.len();
    let mut s = ParticleSums {
        force: snap
            .particles
            .iter()
            .map(|p| [0.0, 0.0, -p.mass * G])
            .collect(),
        torque: snap.particles.iter().map(|p| p.torque).collect(),
        force_scale: vec![0.0; n],
        torque_scale: vec![0.0; n],
    };
    let slot = |id: u64| frame.ids.binary_search(&id).ok();
    for (c, &(pid, partner)) in snap.contacts.iter().zip(frame.contact_ids) {
        let f = c.force_on_p;
        let lever_p = sub3(c.contact_point, c.x_p);
        let tq_p = add3(c.couple_on_p, cross3(lever_p, f));
        if let Some(k) = slot(pid) {
            s.force[k] = add3(s.force[k], f);
            s.force_scale[k] += norm3(f);
            s.torque_scale[k] += norm3(tq_p);
        }
        if let Partner::Particle(i) = partner {
            if let Some(k) = slot(i) {
                let lever_i = add3(lever_p, c.branch);
                let tq_i = sub3(cross3(lever_i, [-f[0], -f[1], -f[2]]), c.couple_on_p);
                s.force[k] = sub3(s.force[k], f);
                s.force_scale[k] += norm3(f);
                s.torque_scale[k] += norm3(tq_i);
            }
        }
    }
    s
}

fn rms(v: impl Iterator<Item = f64>) -> f64 {
    let (mut s, mut n) = (0.0, 0.0);
    for x in v {
        s += x * x;
        n += 1.0;
    }
    (s / n).sqrt()
}

/// The checks of frame `block` (just added to `avg`, alone in its block).
fn frame_check(
    avg: &TimeAverager,
    block: usize,
    snap: &Snapshot,
    step: u64,
    code_force: &[[f64; 3]],
) -> FrameCheck {
    let mass: f64 = snap.particles.iter().map(|p| p.mass).sum();
    let st = avg.state();
    assert_eq!(st.counts[block], 1, "one frame per averaging block");
    let grid = avg.grid();
    let n = grid.n_points();
    let sums = &st.sums[block * n * NRAW..(block + 1) * n * NRAW];
    let mass_cg = sums.iter().skip(raw::RHO).step_by(NRAW).sum::<f64>()
        * grid.cell_measure()
        * grid.divisor();
    let mut f = [0.0, 0.0, -mass * G];
    for c in snap.contacts {
        if c.kind == ContactKind::ContactToP {
            f = add3(f, c.force_on_p);
        }
    }
    let net_ref = code_force.iter().fold([0.0; 3], |a, b| add3(a, *b));
    let mg = mass * G;
    FrameCheck {
        step,
        mass,
        mass_cg,
        net: [f[0] / mg, f[1] / mg, f[2] / mg],
        net_ref: [net_ref[0] / mg, net_ref[1] / mg, net_ref[2] / mg],
        force_dev: f64::NAN,
        torque_dev: f64::NAN,
        contacts: snap.contacts.len(),
    }
}

/// Σ_α F_z,α φ_α on the grid: the coarse-grainer's density sum with each
/// particle's mass replaced by its vertical net force (the sum is linear in
/// the mass), i.e. the vertical mass × acceleration density A_z.
fn force_density(cg: &CoarseGrainer, snap: &Snapshot, net: &[[f64; 3]]) -> Vec<f64> {
    let parts: Vec<CgParticle> = snap
        .particles
        .iter()
        .zip(net)
        .map(|(p, f)| CgParticle {
            pos: p.pos,
            vel: [0.0; 3],
            mass: f[2],
            torque: [0.0; 3],
        })
        .collect();
    let fake = Snapshot {
        time: snap.time,
        particles: &parts,
        contacts: &[],
    };
    cg.sums(&fake).component(raw::RHO)
}

/// One block per frame, frame k (at step k·every) in the middle of block k.
fn averager(cg: &CoarseGrainer, nsteps: u64, every: u64) -> TimeAverager {
    let nb = (nsteps / every + 1) as usize;
    let t0 = -0.5 * every as f64 * DT;
    let t1 = t0 + (nb as u64 * every) as f64 * DT;
    TimeAverager::new(cg, t0, t1, nb).unwrap()
}

fn coarse_grain_lammps(
    cg: &CoarseGrainer,
    dir: &Path,
    job: &LammpsJob,
    mapping: &Mapping,
    name: &str,
) -> RunResult {
    let atoms = job.file(dir, "atoms");
    let contacts = job.file(dir, "contacts");
    let bytes =
        std::fs::metadata(&atoms).unwrap().len() + std::fs::metadata(&contacts).unwrap().len();
    let code = lammps_atom_frames(&atoms);
    let twist = twist_stats(&contacts);
    let source = Source::lammps(&atoms, Some(&contacts));
    let mut reader = open(&source, mapping).unwrap();
    let mut avg = averager(cg, job.nsteps, job.every);
    let (mut frames, mut accel) = (Vec::new(), Vec::new());
    let (mut read_s, mut cg_s, mut read_cg_cpu_s) = (0.0, 0.0, 0.0);
    let mut k = 0;
    loop {
        let (t, c0) = (Instant::now(), cpu_seconds().unwrap_or(f64::NAN));
        let Some(frame) = reader.next_frame().unwrap() else {
            break;
        };
        read_s += t.elapsed().as_secs_f64();
        let t = Instant::now();
        assert!(avg.add_snapshot(cg, &frame.snapshot).unwrap());
        cg_s += t.elapsed().as_secs_f64();
        read_cg_cpu_s += cpu_seconds().unwrap_or(f64::NAN) - c0;

        let step = frame.timestep.unwrap();
        let af = &code[k];
        k += 1;
        assert_eq!(af.step, step, "atom dump and reader disagree on the frames");
        // LAMMPS's values of the free particles, in the frame's order
        let at: Vec<usize> = frame
            .ids
            .iter()
            .map(|id| af.ids.binary_search(id).unwrap())
            .collect();
        let f_code: Vec<[f64; 3]> = at.iter().map(|&j| af.force[j]).collect();
        let t_code: Vec<[f64; 3]> = at.iter().map(|&j| af.torque[j]).collect();
        let mut c = frame_check(&avg, k - 1, &frame.snapshot, step, &f_code);
        let s = particle_sums(&frame);
        let n = f_code.len();
        let fscale = rms(s.force_scale.iter().copied());
        c.force_dev = rms((0..n).map(|i| norm3(sub3(s.force[i], f_code[i])))) / fscale;
        // without tangential forces the torques are round-off: no check
        let tscale = rms(s.torque_scale.iter().copied());
        if tscale > 1e-9 * fscale {
            c.torque_dev = rms((0..n).map(|i| norm3(sub3(s.torque[i], t_code[i])))) / tscale;
        }
        frames.push(c);
        accel.push(force_density(cg, &frame.snapshot, &f_code));
    }
    assert_eq!(frames.len() as u64, job.nsteps / job.every + 1);
    let (sim_s, sim_cpu_s) = job.timing(dir);
    RunResult {
        name: name.to_string(),
        avg,
        accel,
        frames,
        read_s,
        cg_s,
        read_cg_cpu_s,
        sim_s,
        sim_cpu_s,
        bytes,
        twist,
    }
}

fn granum_run(cg: &CoarseGrainer, settled: &Path) -> RunResult {
    let data = granum_io::lammps::LammpsData::read(settled).unwrap();
    let mut sim =
        reference_simulation(&data, BenchModel::Full, 1, true, KernelChoice::Lanes).unwrap();
    sim.prepare().unwrap();
    let mut buf = SampleBuffers::default();
    let mut avg = averager(cg, NSTEPS, EVERY);
    let (mut frames, mut accel) = (Vec::new(), Vec::new());
    let (mut sim_s, mut read_s, mut cg_s, mut read_cg_cpu_s) = (0.0, 0.0, 0.0, 0.0);
    let cpu0 = cpu_seconds().unwrap_or(f64::NAN);
    let mut cpu_other = 0.0;
    for k in 0..=NSTEPS / EVERY {
        if k > 0 {
            let t = Instant::now();
            sim.run(EVERY).unwrap();
            sim_s += t.elapsed().as_secs_f64();
        }
        let c0 = cpu_seconds().unwrap_or(f64::NAN);
        let t = Instant::now();
        buf.fill(&sim);
        read_s += t.elapsed().as_secs_f64();
        let snap = Snapshot {
            time: sim.time(),
            particles: &buf.particles,
            contacts: &buf.contacts,
        };
        let t = Instant::now();
        assert!(avg.add_snapshot(cg, &snap).unwrap());
        cg_s += t.elapsed().as_secs_f64();
        read_cg_cpu_s += cpu_seconds().unwrap_or(f64::NAN) - c0;
        // the engine's force includes gravity; SampleBuffers lists the free
        // particles in id order
        let p = sim.particles();
        let mut net: Vec<(u32, [f64; 3])> = (0..p.len())
            .filter(|&k| p.kind[k] == granum_dem::Kind::Free)
            .map(|k| (p.id[k], p.force[k].to_array()))
            .collect();
        net.sort_by_key(|r| r.0);
        let net: Vec<[f64; 3]> = net.into_iter().map(|r| r.1).collect();
        frames.push(frame_check(&avg, k as usize, &snap, sim.step_count(), &net));
        accel.push(force_density(cg, &snap, &net));
        cpu_other += cpu_seconds().unwrap_or(f64::NAN) - c0;
    }
    let sim_cpu_s = cpu_seconds().unwrap_or(f64::NAN) - cpu0 - cpu_other;
    RunResult {
        name: "granum full".into(),
        avg,
        accel,
        frames,
        read_s,
        cg_s,
        read_cg_cpu_s,
        sim_s,
        sim_cpu_s,
        bytes: 0,
        twist: (0, 0, 0),
    }
}

/// Profiles over z of time-averaged fields.
struct Profiles {
    z: Vec<f64>,
    /// Band (|x| ≤ XC) averages: density, total σ_zz, contact σ^c_zz.
    rho: Vec<f64>,
    szz: Vec<f64>,
    sczz: Vec<f64>,
    /// W(z) = ∫_z^top ρ g dz' in the band: the weight per area above z.
    weight: Vec<f64>,
    /// S(z) = ∫_z^top [σ^c_zx(XC) − σ^c_zx(−XC)]/(2 XC) dz': the vertical
    /// load the band gets from its sides.
    side: Vec<f64>,
    /// I(z) = ∫_z^top A_z dz' in the band: the net force (mass ×
    /// acceleration) of the material above z.
    inertia: Vec<f64>,
    /// Full width: ∫ σ^c_zz dx and ∫_z^top ∫ (ρ g − b_z + A_z) dx dz'.
    szz_full: Vec<f64>,
    load_full: Vec<f64>,
    /// The share of the weight the side walls carry: ∫_z^top ∫ b_z / ∫_z^top ∫ ρ g.
    wall_share: Vec<f64>,
}

/// With A the vertical net-force density, the CG momentum balance
/// ∂_j σ^c_ij = ρ g_i + b_i − A_i (docs/physics.md §4.4 plus the inertia
/// term) integrated from z to the top gives, in the band (b = 0 there),
/// σ^c_zz(z) = W + S + I, and over the full width
/// ∫ σ^c_zz dx = ∫_z^top ∫ (ρ g − b_z + A_z).
fn profiles(f: &Fields, accel: &[f64]) -> Profiles {
    let grid = &f.grid;
    let xs = grid.axis_values(0);
    let hz = grid.spacing()[2];
    let hx = grid.spacing()[0];
    let rho = f.get("density").unwrap();
    let st = f.get("stress").unwrap();
    let sc = f.get("contact_stress").unwrap();
    let b = f.get("boundary_force_density").unwrap();
    let at = |ix: usize, iz: usize| ix * NZ + iz;
    let band: Vec<usize> = (0..NX).filter(|&i| xs[i].abs() <= XC).collect();
    let nb = band.len() as f64;
    // the band covers its columns' cells, [−XC, XC]; σ_zx on its edges is
    // the mean of the columns either side
    let (ia, ib) = (band[0], *band.last().unwrap());
    let bw = nb * hx;
    let zero = vec![0.0; NZ];
    let mut out = Profiles {
        z: grid.axis_values(2),
        rho: zero.clone(),
        szz: zero.clone(),
        sczz: zero.clone(),
        weight: zero.clone(),
        side: zero.clone(),
        inertia: zero.clone(),
        szz_full: zero.clone(),
        load_full: zero.clone(),
        wall_share: zero.clone(),
    };
    let (mut dside, mut a_band, mut load) = (zero.clone(), zero.clone(), zero.clone());
    let (mut w_full, mut b_full) = (zero.clone(), zero);
    for iz in 0..NZ {
        for &ix in &band {
            out.rho[iz] += rho.values[at(ix, iz)] / nb;
            out.szz[iz] += st.at(at(ix, iz))[ZZ] / nb;
            out.sczz[iz] += sc.at(at(ix, iz))[ZZ] / nb;
            a_band[iz] += accel[at(ix, iz)] / nb;
        }
        let edge = |i: usize, j: usize| 0.5 * (sc.at(at(i, iz))[ZX] + sc.at(at(j, iz))[ZX]);
        dside[iz] = (edge(ib, ib + 1) - edge(ia - 1, ia)) / bw;
        for ix in 0..NX {
            out.szz_full[iz] += sc.at(at(ix, iz))[ZZ] * hx;
            let (w, bz) = (G * rho.values[at(ix, iz)], b.at(at(ix, iz))[2]);
            load[iz] += (w - bz + accel[at(ix, iz)]) * hx;
            w_full[iz] += w * hx;
            b_full[iz] += bz * hx;
        }
    }
    // ∫_z^top over the grid rows (midpoint rule; the row at z counts half)
    let upper =
        |v: &[f64], iz: usize| -> f64 { v[iz + 1..].iter().sum::<f64>() * hz + 0.5 * hz * v[iz] };
    for iz in 0..NZ {
        out.weight[iz] = G * upper(&out.rho, iz);
        out.side[iz] = upper(&dside, iz);
        out.inertia[iz] = upper(&a_band, iz);
        out.load_full[iz] = upper(&load, iz);
        out.wall_share[iz] = upper(&b_full, iz) / upper(&w_full, iz);
    }
    out
}

fn check_rows(z: &[f64]) -> Vec<usize> {
    (0..z.len())
        .filter(|&k| z[k] >= ZLO && z[k] <= ZHI)
        .collect()
}

/// max over the check rows of |a − b| / |b|.
fn max_rel(a: &[f64], b: &[f64], z: &[f64]) -> f64 {
    check_rows(z)
        .into_iter()
        .map(|k| ((a[k] - b[k]) / b[k]).abs())
        .fold(0.0, f64::max)
}

/// The balance figures of one set of time-averaged fields (max over the
/// check rows).
#[derive(Clone, Copy, Debug)]
struct Balance {
    /// |σ_zz/W − 1| in the band: the plain weight balance.
    weight: f64,
    /// |σ^c_zz/(W + S + I) − 1|: the band's full balance.
    band: f64,
    /// |∫σ^c_zz dx / ∫∫(ρg − b_z + A_z) − 1|: the full width's.
    full: f64,
    /// |S/W| and |I/W|: the side and inertia terms.
    side: f64,
    inertia: f64,
    /// The largest share of the weight above z carried by the side walls.
    wall: f64,
}

fn balance(pr: &Profiles) -> Balance {
    let exact: Vec<f64> = (0..pr.z.len())
        .map(|k| pr.weight[k] + pr.side[k] + pr.inertia[k])
        .collect();
    let rel = |v: &[f64]| {
        check_rows(&pr.z)
            .into_iter()
            .map(|k| (v[k] / pr.weight[k]).abs())
            .fold(0.0, f64::max)
    };
    Balance {
        weight: max_rel(&pr.szz, &pr.weight, &pr.z),
        band: max_rel(&pr.sczz, &exact, &pr.z),
        full: max_rel(&pr.szz_full, &pr.load_full, &pr.z),
        side: rel(&pr.side),
        inertia: rel(&pr.inertia),
        wall: check_rows(&pr.z)
            .into_iter()
            .map(|k| pr.wall_share[k].abs())
            .fold(0.0, f64::max),
    }
}

/// Skew measures in the interior (|x| ≤ 12, ZLO ≤ z ≤ 25): mean √K2 / mean
/// p, mean √K2, and the largest |σ_[ij]| over the grid relative to the
/// largest |σ^c_ij|.
#[derive(Clone, Copy, Debug)]
struct Skew {
    ratio: f64,
    mean: f64,
    max_rel: f64,
}

fn skew(f: &Fields) -> Skew {
    let xs = f.grid.axis_values(0);
    let zs = f.grid.axis_values(2);
    let k2 = f.get("sqrt_k2").unwrap();
    let p = f.get("pressure").unwrap();
    let (mut sk, mut sp, mut n) = (0.0, 0.0, 0.0);
    for (ix, x) in xs.iter().enumerate() {
        for (iz, z) in zs.iter().enumerate() {
            if x.abs() <= SKEW_X && (ZLO..=SKEW_ZHI).contains(z) {
                sk += k2.values[ix * NZ + iz];
                sp += p.values[ix * NZ + iz];
                n += 1.0;
            }
        }
    }
    let amax = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    Skew {
        ratio: sk / sp,
        mean: sk / n,
        max_rel: amax(&f.get("skew_stress").unwrap().values)
            / amax(&f.get("contact_stress").unwrap().values),
    }
}

/// Prints the figures of one run; returns its profiles, balance and skew.
fn report(r: &RunResult) -> (Profiles, Balance, Skew) {
    eprintln!("== {}", r.name);
    for c in &r.frames {
        eprintln!(
            "   step {:5}: ∫ρdV/M − 1 = {:+.2e}, net force/(Mg) = ({:+.2e} {:+.2e} {:+.2e}), code's own {:+.2e}, \
             per-particle force dev {:.2e}, torque dev {:.2e}, {} contacts",
            c.step,
            c.mass_cg / c.mass - 1.0,
            c.net[0],
            c.net[1],
            c.net[2],
            c.net_ref[2],
            c.force_dev,
            c.torque_dev,
            c.contacts
        );
    }
    if r.twist.0 > 0 {
        eprintln!(
            "   p9 in the last frame: {} of {} rows nonzero, {} of those at μ_t |F_n|",
            r.twist.1, r.twist.0, r.twist.2
        );
    }
    let f = r.fields();
    let pr = profiles(&f, &r.accel_mean());
    for k in check_rows(&pr.z).into_iter().step_by(4) {
        eprintln!(
            "   z = {:5.2}: ρ = {:.4}, σ_zz = {:7.3}, W = {:7.3}, S = {:+6.3}, I = {:+6.3}, \
             full: ∫σ^c_zz dx = {:7.2}, ∫∫(ρg − b_z + A_z) = {:7.2}, walls carry {:.3}",
            pr.z[k],
            pr.rho[k],
            pr.szz[k],
            pr.weight[k],
            pr.side[k],
            pr.inertia[k],
            pr.szz_full[k],
            pr.load_full[k],
            pr.wall_share[k]
        );
    }
    let b = balance(&pr);
    let s = skew(&f);
    let mn = r.mean_net();
    eprintln!(
        "   averaged over the frames: |σ_zz/W − 1| ≤ {:.2e} (|S/W| ≤ {:.2e}, |I/W| ≤ {:.2e}, walls carry ≤ {:.3}); \
         full balance: band {:.2e}, full width {:.2e}; net force/(Mg) ({:+.1e} {:+.1e} {:+.1e})",
        b.weight, b.side, b.inertia, b.wall, b.band, b.full, mn[0], mn[1], mn[2]
    );
    eprintln!(
        "   skew: mean √K2 / mean p = {:.3e} (mean √K2 = {:.3e}), max|σ_[ij]| / max|σ^c_ij| = {:.2e}",
        s.ratio, s.mean, s.max_rel
    );
    eprintln!(
        "   contact data vs the code's own forces: per-particle force ≤ {:.2e}, torque ≤ {:.2e}, net force ≤ {:.2e} M g; \
         |∫ρdV/M − 1| ≤ {:.2e}",
        r.max_force_dev(),
        r.max_torque_dev(),
        r.max_net_dev(),
        r.max_mass_dev()
    );
    eprintln!(
        "   {} frames, {:.1} MB; read {:.2} s + CG {:.2} s = {:.2} frames/s ({:.1} CPU s); simulation {:.1} s ({:.1} CPU s)",
        r.frames.len(),
        r.bytes as f64 / 1e6,
        r.read_s,
        r.cg_s,
        r.fps(),
        r.read_cg_cpu_s,
        r.sim_s,
        r.sim_cpu_s
    );
    (pr, b, s)
}

#[test]
fn lammps_and_granum_fields_of_the_reference_cell() {
    let Some(lmp) = find_lmp() else {
        if std::env::var("CI").is_ok_and(|v| v == "true") {
            panic!(
                "LAMMPS (lmp) is not installed, and under CI=true this test must run: \
                 scripts/install-lammps.sh installs it"
            );
        }
        eprintln!(
            "lammps_cross_code: skipped: LAMMPS is not installed (no lmp on PATH; \
             scripts/install-lammps.sh installs it)"
        );
        return;
    };
    if cfg!(debug_assertions) {
        eprintln!(
            "lammps_cross_code: a debug build runs granum's 3000 steps and the coarse graining \
             unoptimised, many times slower; the test is meant for --release"
        );
    }
    let (t_all, cpu_all) = (Instant::now(), cpu_seconds());
    let keep = std::env::var_os("GRANUM_CROSS_DIR").map(PathBuf::from);
    let tmp;
    let dir: &Path = match &keep {
        Some(d) => {
            std::fs::create_dir_all(d).unwrap();
            d
        }
        None => {
            tmp = tempfile::tempdir().unwrap();
            tmp.path()
        }
    };
    let root = repo_root();
    let settled = root.join("bench/lammps/settled.data");
    for f in ["settled.data", "in.cgdump"] {
        std::fs::copy(root.join("bench/lammps").join(f), dir.join(f)).unwrap();
    }

    // the LAMMPS runs in the background, granum's run meanwhile
    let mut jobs = [
        LammpsJob::start(&lmp, dir, "full", NSTEPS, EVERY),
        LammpsJob::start(&lmp, dir, "slide", NSTEPS, EVERY),
        LammpsJob::start(&lmp, dir, "roll", NSTEPS_SHORT, EVERY_SHORT),
        LammpsJob::start(&lmp, dir, "frictionless", NSTEPS_SHORT, EVERY_SHORT),
    ];
    let cg = coarse_grainer();
    let granum = granum_run(&cg, &settled);
    for j in &mut jobs {
        j.wait(dir);
    }
    let [jf, js, jr, jn] = &jobs;
    let full = coarse_grain_lammps(&cg, dir, jf, &mapping("full"), "LAMMPS full");
    let slide = coarse_grain_lammps(&cg, dir, js, &mapping("slide"), "LAMMPS slide");
    let roll = coarse_grain_lammps(&cg, dir, jr, &mapping("roll"), "LAMMPS roll (short)");
    let fric = coarse_grain_lammps(
        &cg,
        dir,
        jn,
        &mapping("frictionless"),
        "LAMMPS frictionless (short)",
    );
    let ctrl = coarse_grain_lammps(
        &cg,
        dir,
        jf,
        &mapping_normal_only(),
        "LAMMPS full read with the normal force only (negative control)",
    );
    let (pf, bf, sf) = report(&full);
    let (_, bs, ss) = report(&slide);
    let (_, br, _) = report(&roll);
    let (_, bn, sn) = report(&fric);
    let (_, bc, sc) = report(&ctrl);
    let (pg, bg, sg) = report(&granum);

    // granum against LAMMPS, frame by frame and averaged
    let (mut d_rho, mut d_szz) = (0.0f64, 0.0f64);
    for b in 0..full.frames.len() {
        let fl = block_fields(&full.avg, b).unwrap();
        let fg = block_fields(&granum.avg, b).unwrap();
        let pl = profiles(&fl, &full.accel[b]);
        let pgb = profiles(&fg, &granum.accel[b]);
        let (dr, ds) = (
            max_rel(&pgb.rho, &pl.rho, &pl.z),
            max_rel(&pgb.szz, &pl.szz, &pl.z),
        );
        d_rho = d_rho.max(dr);
        d_szz = d_szz.max(ds);
        eprintln!(
            "   step {:5}: granum vs LAMMPS full: max|Δρ/ρ| = {dr:.2e}, max|Δσ_zz/σ_zz| = {ds:.2e}, \
             √K2 ratio {:.3}, net force/(Mg) {:+.3e} vs {:+.3e}",
            full.frames[b].step,
            skew(&fg).mean / skew(&fl).mean,
            granum.frames[b].net[2],
            full.frames[b].net[2],
        );
    }
    let d_rho_avg = max_rel(&pg.rho, &pf.rho, &pf.z);
    let d_szz_avg = max_rel(&pg.szz, &pf.szz, &pf.z);
    let skew_ratio = sg.mean / sf.mean;
    eprintln!(
        "   averaged: granum vs LAMMPS full: max|Δρ/ρ| = {d_rho_avg:.2e}, max|Δσ_zz/σ_zz| = {d_szz_avg:.2e}, \
         mean √K2 ratio {skew_ratio:.3}, mean √K2/p {:.3e} vs {:.3e}",
        sg.ratio, sf.ratio
    );
    let cpu = match (cpu_all, cpu_seconds()) {
        (Some(a), Some(b)) => b - a,
        _ => f64::NAN,
    };
    eprintln!(
        "cross-code test: {:.1} s, {cpu:.1} CPU s (LAMMPS included)",
        t_all.elapsed().as_secs_f64()
    );

    // ---- the contact data against LAMMPS's own per-atom forces
    // The pair/local values come from pair granular's single(), called at
    // the dump, after the closing half kick: its damping terms see velocities
    // half a step later than the force evaluation. Measured rms|Δf| / rms
    // Σ_c|F_c|: 0 (4.8e-15) at step 0, before any kick; afterwards ≤ 1.4e-4
    // (full), 3.3e-4 (slide), 4.4e-4 (roll), 5.0e-4 (frictionless, falling).
    // Tolerance 5e-3: 10 × that, and 25 × below what the negative control
    // without the tangential part gives (0.12).
    for r in [&full, &slide, &roll, &fric] {
        assert!(
            r.max_force_dev() <= 5e-3,
            "{}: per-particle force from the contact data deviates from LAMMPS's by {:.2e}",
            r.name,
            r.max_force_dev()
        );
        // Σ over particles of the same: free–free contacts cancel, so this
        // checks the wall contacts. Measured ≤ 6.2e-5 M g; tolerance 5e-4.
        assert!(
            r.max_net_dev() <= 5e-4,
            "{}: net force from the contact data deviates from LAMMPS's by {:.2e} M g",
            r.name,
            r.max_net_dev()
        );
    }
    assert!(
        ctrl.max_force_dev() > 5e-2,
        "negative control: the normal force alone should miss LAMMPS's per-atom force (dev {:.2e})",
        ctrl.max_force_dev()
    );
    // granum's samples against its engine's forces: the same evaluation, so
    // exact to round-off (measured 4e-15).
    assert!(
        granum.max_net_dev() <= 1e-12,
        "granum: samples and engine disagree on the net force by {:.2e} M g",
        granum.max_net_dev()
    );
    // Torques: the sliding levers (slide) and the rolling couples
    // R_eff n × f_r (roll) reproduce LAMMPS's tq (measured ≤ 1.1e-3 and
    // 1.25e-3 of rms Σ_c|τ_c|, the same damping offsets); tolerance 1e-2.
    // With twisting on, LAMMPS 29Sep2021's single() reports p9 only for
    // contacts that slip in torsion (|p9| = μ_t |F_n|) and 0 for all others,
    // so the torque summed from the dump misses the sticking twist couples
    // (measured deviation 0.24; they do not enter the stress). Either the
    // installed LAMMPS behaves so, or its torques match.
    for r in [&slide, &roll] {
        assert!(
            r.max_torque_dev() <= 1e-2,
            "{}: per-particle torque from the contact data deviates from LAMMPS's by {:.2e}",
            r.name,
            r.max_torque_dev()
        );
    }
    let p9_only_at_limit = full.twist.1 == full.twist.2;
    assert!(
        full.max_torque_dev() <= 1e-2 || p9_only_at_limit,
        "full: torque deviates by {:.2e} and p9 is not only the Coulomb limit ({} of {} rows)",
        full.max_torque_dev(),
        full.twist.2,
        full.twist.1
    );

    // ---- mass: every kernel lies inside the grid, so ∫ρ dV = M up to the
    // midpoint rule on a kernel cut off at 3w (a jump of e^{-4.5}, 1 % of its
    // peak, at the cut-off). Measured |∫ρdV/M − 1| ≤ 1.04e-5; tolerance 1e-4.
    for r in [&full, &slide, &roll, &fric, &granum] {
        assert!(
            r.max_mass_dev() <= 1e-4,
            "{}: ∫ρ dV differs from the flow mass by {:.2e}",
            r.name,
            r.max_mass_dev()
        );
    }

    // ---- stress balance, time-averaged over the frames
    // Full balance, with the net-force term from the code's own forces (not
    // from the contact data, so that a wrong force reading shows). Measured
    // ≤ 4.3e-4 (band) and ≤ 1.8e-4 (full width): the quadrature of ∫_z^top
    // on the 0.5 grid and the damping offsets above. Tolerance 3e-3; the
    // negative control misses by 6.8e-2 (band) and 0.11 (full width).
    for (r, b) in [
        (&full, &bf),
        (&slide, &bs),
        (&roll, &br),
        (&fric, &bn),
        (&granum, &bg),
    ] {
        assert!(
            b.band <= 3e-3 && b.full <= 3e-3,
            "{}: σ_zz does not balance weight, side load and inertia: band {:.2e}, full width {:.2e}",
            r.name,
            b.band,
            b.full
        );
    }
    assert!(
        bc.band > 3e-2 && bc.full > 3e-2,
        "negative control: the normal force alone should not balance ({:.2e}, {:.2e})",
        bc.band,
        bc.full
    );
    // The plain weight balance σ_zz = W holds in the band up to S + I: the
    // band hands up to 8 % of its weight to the side regions, whose load the
    // side walls carry (15 % of the weight above z), and for the full law the
    // inertia averaged over one period is ≤ 0.5 %. Measured 8.1 % (LAMMPS),
    // 8.5 % (granum); tolerance 10 %. (Sliding only, the averaged inertia is
    // 10 %: that bed rings harder; not asserted.)
    for (r, b) in [(&full, &bf), (&granum, &bg)] {
        assert!(
            b.weight <= 0.10,
            "{}: band σ_zz differs from the weight above by {:.3}",
            r.name,
            b.weight
        );
        assert!(
            b.inertia <= 1e-2,
            "{}: averaged inertia {:.2e} of the weight",
            r.name,
            b.inertia
        );
    }

    // ---- net force: single frames reach 0.15 M g (the bed oscillates);
    // averaged over one period it is ΔP/(T M g) up to the sampling.
    // Measured |mean| ≤ 5.9e-3 (LAMMPS), 7.8e-3 (granum); tolerance 2e-2.
    for r in [&full, &granum] {
        let mn = r.mean_net();
        assert!(norm3(mn) <= 2e-2, "{}: mean net force {:?} M g", r.name, mn);
    }

    // ---- antisymmetric part
    // Central forces only (frictionless, or the normal force alone): every
    // contact's F ∥ β, so σ^c is symmetric to round-off (measured 2.4e-17 of
    // the largest component). Tolerance 1e-12.
    for (name, s) in [("frictionless", &sn), ("normal-only", &sc)] {
        assert!(
            s.max_rel <= 1e-12,
            "{name}: skew part {:.2e} of the stress without tangential forces",
            s.max_rel
        );
    }
    // Sliding only: tangential forces make F × β ≠ 0 per contact, and the
    // skew part is what the particle torques and the smoothing leave
    // (measured mean √K2/p = 5.5e-4). With rolling and torsion couples it
    // is 5.6 times that (3.1e-3). Asserted: slide ≥ 1e-4, full ≥ 3 × slide.
    assert!(ss.ratio >= 1e-4, "slide: skew {:.2e}", ss.ratio);
    assert!(
        sf.ratio >= 3.0 * ss.ratio,
        "full {:.2e} vs slide {:.2e}",
        sf.ratio,
        ss.ratio
    );

    // ---- granum against LAMMPS: the same state, the same normal and
    // sliding law, so density and weight balance must agree; the rolling and
    // torsion laws differ (bench/lammps/README.md).
    // Density: measured ≤ 5.3e-4 per frame, 2.8e-4 averaged; tolerance 2e-3.
    assert!(d_rho <= 2e-3, "density differs by {d_rho:.2e}");
    assert!(
        d_rho_avg <= 2e-3,
        "averaged density differs by {d_rho_avg:.2e}"
    );
    // σ_zz in the band: measured ≤ 1.6e-2 per frame, 5.4e-3 averaged;
    // tolerances 5e-2 and 2e-2.
    assert!(d_szz <= 5e-2, "σ_zz differs by {d_szz:.2e} in a frame");
    assert!(
        d_szz_avg <= 2e-2,
        "averaged σ_zz differs by {d_szz_avg:.2e}"
    );
    // Skew part: measured ratio 1.09 (granum larger). The laws' rolling
    // stiffness differs by 4× and its largest couple by 2× (torsion the other
    // way), so only a factor-2 bound is asserted.
    assert!(
        (0.5..=2.0).contains(&skew_ratio),
        "skew part ratio granum/LAMMPS {skew_ratio:.3}"
    );
}
