//! The Cartesian split-bottom shear cell (docs/physics.md §3) as a stage machine.
//!
//! 1. **Walls** (CSCWalls): pour `n_wall_stage` particles by random sequential
//!    insertion into a box of flat walls one wall thickness larger than the
//!    flow region on each side (x = ±(W/2 + t), z = −t; periodic in y), settle
//!    until E_kin < ratio·E_el (checked every `check_every` steps), then fix
//!    every particle whose centre has (|x| > W/2 or z < 0) and z < H; delete
//!    the rest and all contacts.
//! 2. **Fill** (CSCInit): insert `n_flow` particles without overlap above the
//!    fixed layer and settle the same way.
//! 3. **Shear** (CSCRun): fixed particles with x > 0 move with +v, the others
//!    with −v; time is reset to 0 and the run lasts `shear_time`.
//!
//! Radii are uniform in [r_min, s·r_min] with the mean-volume condition
//! `E[r³]` = (d/2)³, i.e. r_min = (d/2)·[4 / ((s² + 1)(s + 1))]^(1/3); the first
//! particle gets r_max and a new radius is drawn after each success only.

use crate::engine::{Engine, Ranks};
use crate::rng::Xoshiro256pp;
use glam::DVec3;
use granum_dem::{
    ContactParams, DemError, Domain, FlatWall, Kind, Particles, SimConfig, SimState, SpeciesTable,
};
use std::collections::HashMap;

/// Every number that defines one cell run.
#[derive(Debug, Clone, PartialEq)]
pub struct CellSpec {
    /// Flow region width W: x ∈ [−W/2, W/2].
    pub width: f64,
    /// Periodic length L: y ∈ [0, L).
    pub length: f64,
    /// Nominal height H used for insertion and for the wall strips.
    pub height: f64,
    /// Wall thickness t (1 d).
    pub wall_thickness: f64,
    /// Particles poured in the wall-making stage.
    pub n_wall_stage: usize,
    /// Flow particles.
    pub n_flow: usize,
    /// Mean-volume diameter d.
    pub diameter: f64,
    /// r_max / r_min.
    pub radius_ratio: f64,
    /// Material density (6/π gives mass 8 r³).
    pub density: f64,
    /// Contact-law parameters (stiffnesses, damping, friction coefficients).
    pub contact: ContactParams,
    /// Time step, in √(d/g).
    pub dt: f64,
    /// Run even when `dt` exceeds the stability limit of the contact law.
    pub allow_unstable_dt: bool,
    /// |g| along −z.
    pub gravity: f64,
    /// Wall speed: x > 0 moves +v, x ≤ 0 moves −v.
    pub wall_velocity: f64,
    /// Settle until E_kin < settle_ratio · E_el.
    pub settle_ratio: f64,
    /// Check the settling criterion every this many steps (101).
    pub check_every: u64,
    /// Do not test the settling criterion before this time (lets the pour
    /// start moving; particles inserted at rest satisfy E_kin < E_el trivially).
    pub min_settle_time: f64,
    /// Give up settling (and move on, recording it) after this time.
    pub max_settle_time: f64,
    /// Length of the shear stage.
    pub shear_time: f64,
    /// Verlet skin of the pour stages (walls, fill), in units of d: the fast
    /// fall moves spheres far between steps, and a wider skin rebuilds the
    /// list less often.
    pub skin: f64,
    /// Verlet skin of the shear stage: the bed moves little per step, and a
    /// narrow skin keeps fewer candidate pairs (less memory traffic per step).
    /// Results do not depend on either skin, bit for bit.
    pub shear_skin: f64,
    /// Worker threads of the engine (results do not depend on it).
    pub threads: usize,
    /// Seed of the random stream (wall particles, pour positions).
    pub seed: u64,
    /// Keep flow particles that enter the rough wall layer (the reference
    /// code's drivers delete none); by default they are taken out (see
    /// `remove_trapped`).
    pub keep_trapped: bool,
}

impl CellSpec {
    /// The paper's cell (docs/physics.md §3) with the given friction coefficients.
    pub fn paper(mu_s: f64, mu_r: f64, mu_t: f64) -> Self {
        let (w, l, h) = (30.0, 20.0, 30.0);
        Self {
            width: w,
            length: l,
            height: h,
            wall_thickness: 1.0,
            n_wall_stage: (w * l * 1.8 * h) as usize,
            n_flow: (w * l * h) as usize,
            diameter: 1.0,
            radius_ratio: 2f64.powf(1.0 / 3.0),
            density: 6.0 / std::f64::consts::PI,
            contact: ContactParams::study(2000.0, 2.5, mu_s, mu_r, mu_t),
            dt: 0.1 * granum_dem::diagnostics::collision_time(2000.0, 2.5, 0.5),
            allow_unstable_dt: false,
            gravity: 1.0,
            wall_velocity: 0.0125,
            settle_ratio: 1.0,
            check_every: 101,
            min_settle_time: MIN_SETTLE_TIME,
            max_settle_time: 2000.0,
            shear_time: 4000.0,
            skin: 0.2,
            shear_skin: 0.1,
            threads: 1,
            seed: 1,
            keep_trapped: false,
        }
    }

    /// (r_min, r_max) from the mean-volume condition.
    pub fn radius_range(&self) -> (f64, f64) {
        let s = self.radius_ratio;
        let r_min = 0.5 * self.diameter * (4.0 / ((s * s + 1.0) * (s + 1.0))).cbrt();
        (r_min, s * r_min)
    }

    fn domain(&self) -> Domain {
        let t = self.wall_thickness;
        let hx = 0.5 * self.width + t;
        Domain::new(
            DVec3::new(-hx, 0.0, -t),
            DVec3::new(hx, self.length, 10.0 * self.height),
            [false, true, false],
        )
    }

    fn flat_walls(&self) -> Vec<FlatWall> {
        let t = self.wall_thickness;
        let hx = 0.5 * self.width + t;
        vec![
            FlatWall::new(DVec3::new(hx, 0.0, 0.0), DVec3::X, 0),
            FlatWall::new(DVec3::new(-hx, 0.0, 0.0), -DVec3::X, 0),
            FlatWall::new(DVec3::new(0.0, 0.0, -t), -DVec3::Z, 0),
        ]
    }

    fn sim_config(&self, stage: Stage) -> SimConfig {
        let mut c = SimConfig::new(self.dt, self.domain());
        if matches!(stage, Stage::Walls | Stage::Fill) {
            // A pour is a set of genuine impacts: a sphere that has fallen
            // through the column hits the bed at up to sqrt(2 g h), and the
            // overlap of such an impact follows from that speed, not from an
            // instability. The pour stages catch instabilities by the growth of
            // the mechanical energy instead (`check_energy`); the overlap limit
            // there only stops spheres from passing through each other.
            c.max_overlap_fraction = POUR_OVERLAP_FRACTION;
        }
        c.gravity = DVec3::new(0.0, 0.0, -self.gravity);
        c.skin = match stage {
            Stage::Shear | Stage::Done => self.shear_skin,
            Stage::Walls | Stage::Fill => self.skin,
        };
        c.threads = self.threads;
        c.allow_unstable_dt = self.allow_unstable_dt;
        // A flow particle caught in a hole of the rough bottom layer can be
        // squeezed by the prescribed wall motion against the flat wall behind
        // it; the reference code carries on, and so do we: overlaps with
        // fixed particles and walls are not treated as a blow-up (NaNs still
        // are). Free-free overlaps keep the engine's limit.
        c.max_overlap_fraction_fixed = f64::INFINITY;
        c
    }

    /// The species table of the run (one material for particles, fixed particles and walls).
    pub fn species(&self) -> SpeciesTable {
        SpeciesTable::uniform(1, self.contact)
    }
}

/// Where a cell run stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Stage {
    /// Fixed wall particles are placed and a pour settles on the bottom.
    Walls,
    /// The flow particles are poured and settle.
    Fill,
    /// The walls move; the fields are sampled.
    Shear,
    /// Every stage is complete.
    Done,
}

impl Stage {
    /// The stage's name as written in files (`walls`, `fill`, `shear`, `done`).
    pub fn name(self) -> &'static str {
        match self {
            Stage::Walls => "walls",
            Stage::Fill => "fill",
            Stage::Shear => "shear",
            Stage::Done => "done",
        }
    }
    /// The stage of a name written by [`Stage::name`].
    pub fn from_name(s: &str) -> Option<Self> {
        Some(match s {
            "walls" => Stage::Walls,
            "fill" => Stage::Fill,
            "shear" => Stage::Shear,
            "done" => Stage::Done,
            _ => return None,
        })
    }
    /// Stage index 0..3.
    pub fn index(self) -> u8 {
        self as u8
    }
}

/// What `advance` did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Progress {
    /// Steps were taken, the stage goes on.
    Running,
    /// A stage just finished; the new stage is given. `settled` is false when
    /// the settling criterion was not met within `max_settle_time`.
    StageDone {
        /// The stage that finished.
        finished: Stage,
        /// Whether its settling criterion was met.
        settled: bool,
    },
}

/// A cell run: the stage, its simulation and the random stream.
pub struct CellRun {
    /// The cell's recipe.
    pub spec: CellSpec,
    /// The stage now running.
    pub stage: Stage,
    /// The engine.
    pub sim: Engine,
    /// Where the engine's steps run (one process or several ranks).
    pub ranks: Ranks,
    /// The run's random stream.
    pub rng: Xoshiro256pp,
    /// Flow particles removed at the end of the fill because they had settled
    /// inside the rough wall layer.
    pub removed_from_walls: usize,
    /// Steps taken by the last `advance` call.
    pub last_steps: u64,
    /// (time, steps) at which the last finished stage ended.
    pub last_stage_end: (f64, u64),
    /// Lowest mechanical energy seen in the current pour stage (not part of
    /// the state: it only decides whether to stop, never what happens).
    energy_floor: Option<f64>,
    /// Neighbour-list builds and their seconds in the stages' simulations
    /// that were replaced (not part of the state: bookkeeping for benches).
    past_list_work: (u64, f64),
}

/// Earliest time at which a pour stage may count as settled: particles
/// inserted at rest trivially have E_kin < E_el, so the pour must first start
/// moving; the paper cell's pours settle at this first check.
pub const MIN_SETTLE_TIME: f64 = 20.0;

/// Overlap limit (fraction of the smaller radius) between free particles in
/// the pour stages, where impacts are fast; the shear stage keeps the
/// engine's limit.
pub const POUR_OVERLAP_FRACTION: f64 = 1.0;

/// In the pour stages nothing drives the system, so its mechanical energy
/// (kinetic + elastic + gravitational) can only fall; a rise above its lowest
/// value by more than this fraction of the potential-energy scale M g H is an
/// instability.
pub const POUR_ENERGY_GROWTH: f64 = 1e-2;

/// Everything a checkpoint needs besides the spec.
#[derive(Debug, Clone, PartialEq)]
pub struct CellState {
    /// The stage now running.
    pub stage: Stage,
    /// Flow particles removed from the rough wall layer at the end of the fill.
    pub removed_from_walls: usize,
    /// The random stream's state.
    pub rng: [u64; 4],
    /// The engine's state.
    pub sim: SimState,
}

impl CellRun {
    /// Starts the wall stage: inserts the particles of the wall-making pour.
    pub fn start(spec: CellSpec) -> Result<Self, DemError> {
        Self::start_on(spec, Ranks::One)
    }

    /// [`Self::start`] on `ranks` (every rank calls it alike).
    pub fn start_on(spec: CellSpec, ranks: Ranks) -> Result<Self, DemError> {
        let mut rng = Xoshiro256pp::seed_from_u64(spec.seed);
        let mut p = Particles::new();
        let (r_min, r_max) = spec.radius_range();
        let hw = 0.5 * spec.width;
        let region = InsertRegion {
            x: (-hw, hw),
            length: spec.length,
            height: spec.height,
            a_step: 1e-5,
            wall_stage: true,
        };
        insert(
            &mut p,
            &mut rng,
            &spec,
            spec.n_wall_stage,
            &region,
            r_min,
            r_max,
        );
        let sim = Engine::new(
            &ranks,
            spec.sim_config(Stage::Walls),
            p,
            spec.species(),
            spec.flat_walls(),
        )?;
        Ok(Self {
            spec,
            stage: Stage::Walls,
            sim,
            ranks,
            rng,
            removed_from_walls: 0,
            last_steps: 0,
            last_stage_end: (0.0, 0),
            energy_floor: None,
            past_list_work: (0, 0.0),
        })
    }

    /// Restores a run from its state.
    pub fn restore(spec: CellSpec, state: CellState) -> Result<Self, DemError> {
        Self::restore_on(spec, state, Ranks::One)
    }

    /// [`Self::restore`] on `ranks` (every rank calls it alike, with the
    /// same state: a checkpoint holds the whole cell, whatever the number
    /// of ranks that wrote it).
    pub fn restore_on(spec: CellSpec, state: CellState, ranks: Ranks) -> Result<Self, DemError> {
        let sim = Engine::from_state(
            &ranks,
            spec.sim_config(state.stage),
            state.sim,
            spec.species(),
            spec.flat_walls(),
        )?;
        Ok(Self {
            spec,
            stage: state.stage,
            sim,
            ranks,
            rng: Xoshiro256pp { s: state.rng },
            removed_from_walls: state.removed_from_walls,
            last_steps: 0,
            last_stage_end: (0.0, 0),
            energy_floor: None,
            past_list_work: (0, 0.0),
        })
    }

    /// The checkpointable state.
    pub fn state(&self) -> CellState {
        CellState {
            stage: self.stage,
            removed_from_walls: self.removed_from_walls,
            rng: self.rng.s,
            sim: self.sim.state(),
        }
    }

    /// Time within the current stage (the shear stage starts at t = 0).
    pub fn stage_time(&self) -> f64 {
        self.sim.time()
    }

    /// Neighbour-list builds since this run was started or restored, and
    /// the seconds they took (over every stage's simulation).
    pub fn list_work(&self) -> (u64, f64) {
        let (builds, secs) = self.past_list_work;
        (
            builds + self.sim.neighbor_builds(),
            secs + self.sim.timings().neighbor,
        )
    }

    /// Takes up to `max_steps` steps; stops early at the end of a stage.
    ///
    /// The steps go to the engine in runs that end at the next multiple of
    /// `check_every` (where the stage's tests are made), at the end of the
    /// shear or after `max_steps`, whichever comes first: one
    /// [`Engine::run`] per run, not one per step, so that the steps
    /// stay inside the thread pool and only a run's last step stores the
    /// contacts' couples. The results are those of stepping one by one.
    pub fn advance(&mut self, max_steps: u64) -> Result<Progress, DemError> {
        self.last_steps = 0;
        while self.last_steps < max_steps {
            let left = max_steps - self.last_steps;
            let k = steps_to_check(self.sim.step_count(), self.spec.check_every).min(left);
            match self.stage {
                Stage::Done => return Ok(Progress::Running),
                Stage::Shear => {
                    let end = self.spec.shear_time - 0.5 * self.spec.dt;
                    let k = steps_before(self.sim.time(), self.sim.dt(), end, k);
                    if k == 0 {
                        self.last_stage_end = (self.sim.time(), self.sim.step_count());
                        self.stage = Stage::Done;
                        return Ok(Progress::StageDone {
                            finished: Stage::Shear,
                            settled: true,
                        });
                    }
                    self.sim.run(k)?;
                    self.last_steps += k;
                    if self.at_check() && !self.spec.keep_trapped {
                        self.absorb_trapped()?;
                    }
                }
                Stage::Walls | Stage::Fill => {
                    self.sim.run(k)?;
                    self.last_steps += k;
                    if self.at_check() {
                        // the energy test and the settling test read the
                        // particles and the diagnostics only
                        self.sim.sync_rows()?;
                        self.check_energy()?;
                    }
                    if self.at_check() && self.sim.time() >= self.spec.min_settle_time {
                        let d = self.sim.diagnostics();
                        let settled = d.e_kin_trans < self.spec.settle_ratio * d.e_el();
                        let timeout = self.sim.time() >= self.spec.max_settle_time;
                        if settled || timeout {
                            let finished = self.stage;
                            self.finish_stage()?;
                            return Ok(Progress::StageDone { finished, settled });
                        }
                    }
                }
            }
        }
        Ok(Progress::Running)
    }

    /// Whether the step count is a multiple of `check_every` (the stage's
    /// tests are due).
    fn at_check(&self) -> bool {
        self.sim.step_count().is_multiple_of(self.spec.check_every)
    }

    /// Mechanical energy E_kin + E_el + Σ m g z of the free particles, and
    /// its scale Σ m g H.
    fn mechanical_energy(&self) -> (f64, f64) {
        let d = self.sim.diagnostics();
        let p = self.sim.particles();
        let g = self.spec.gravity;
        let (mut e_pot, mut m_tot) = (0.0, 0.0);
        for k in 0..p.len() {
            if p.kind[k] == Kind::Free {
                e_pot += p.mass[k] * g * p.pos[k].z;
                m_tot += p.mass[k];
            }
        }
        (
            d.e_kin_trans + d.e_kin_rot + d.e_el() + e_pot,
            m_tot * g * self.spec.height,
        )
    }

    /// Stops an undriven pour whose mechanical energy grows (see
    /// [`POUR_ENERGY_GROWTH`]), naming the fastest particle.
    fn check_energy(&mut self) -> Result<(), DemError> {
        let (e, scale) = self.mechanical_energy();
        let floor = self.energy_floor.map_or(e, |f| f.min(e));
        self.energy_floor = Some(floor);
        if e - floor <= POUR_ENERGY_GROWTH * scale.abs() {
            return Ok(());
        }
        let p = self.sim.particles();
        let fastest = (0..p.len())
            .filter(|&k| p.kind[k] == Kind::Free)
            .max_by(|&a, &b| {
                p.vel[a]
                    .length_squared()
                    .total_cmp(&p.vel[b].length_squared())
            })
            .unwrap_or(0);
        Err(DemError::EnergyGrowth {
            step: self.sim.step_count(),
            floor,
            energy: e,
            id: p.id[fastest],
            pos: p.pos[fastest].to_array(),
            vel: p.vel[fastest].to_array(),
            suggested_dt: self.sim.step_limit().max_stable_dt(),
        })
    }

    /// Takes out flow particles that have entered the rough walls (see
    /// [`remove_trapped`]); the simulation continues from the same state.
    fn absorb_trapped(&mut self) -> Result<(), DemError> {
        let hw = 0.5 * self.spec.width;
        let any = self
            .sim
            .any_particle(|p, k| p.kind[k] == Kind::Free && in_wall_layer(p.pos[k], hw))?;
        if !any {
            return Ok(());
        }
        self.sim.sync()?;
        let mut state = self.sim.state();
        self.removed_from_walls += remove_trapped(&mut state, hw);
        self.sim = Engine::from_state(
            &self.ranks,
            self.spec.sim_config(self.stage),
            state,
            self.spec.species(),
            self.spec.flat_walls(),
        )?;
        Ok(())
    }

    /// Ends the current stage now, as if its settling criterion had been
    /// met, and starts the next one: for previews and for tests that take a
    /// preset through the start of every stage without waiting for a pour to
    /// settle.
    pub fn end_stage_now(&mut self) -> Result<(), DemError> {
        if self.stage == Stage::Done {
            return Ok(());
        }
        self.finish_stage()
    }

    fn finish_stage(&mut self) -> Result<(), DemError> {
        self.sim.sync()?;
        self.last_stage_end = (self.sim.time(), self.sim.step_count());
        self.past_list_work = self.list_work();
        let spec = &self.spec;
        let hw = 0.5 * spec.width;
        match self.stage {
            Stage::Walls => {
                let mut p = self.sim.particles().clone();
                let h = spec.height;
                let keep: Vec<bool> = p
                    .pos
                    .iter()
                    .map(|x| (x.x > hw || x.x < -hw || x.z < 0.0) && x.z < h)
                    .collect();
                p.retain(|k| keep[k]);
                for k in 0..p.len() {
                    p.set_kind(k, Kind::Fixed);
                    p.force[k] = DVec3::ZERO;
                    p.torque[k] = DVec3::ZERO;
                }
                // ids restart in creation order so that fixed particles stay P
                let order = sorted_by_id(&p);
                p.permute(&order);
                for (k, id) in p.id.iter_mut().enumerate() {
                    *id = k as u32;
                }
                let (r_min, r_max) = spec.radius_range();
                let region = InsertRegion {
                    x: (-hw, hw),
                    length: spec.length,
                    height: spec.height,
                    a_step: 0.01 / spec.n_flow.max(1) as f64,
                    wall_stage: false,
                };
                let mut rng = self.rng;
                insert(&mut p, &mut rng, spec, spec.n_flow, &region, r_min, r_max);
                self.rng = rng;
                self.sim = Engine::new(
                    &self.ranks,
                    spec.sim_config(Stage::Fill),
                    p,
                    spec.species(),
                    spec.flat_walls(),
                )?;
                self.stage = Stage::Fill;
                self.energy_floor = None;
            }
            Stage::Fill => {
                let mut state = self.sim.state();
                if !spec.keep_trapped {
                    self.removed_from_walls += remove_trapped(&mut state, hw);
                }
                // the shear stage starts at t = 0 (docs/physics.md §3.5)
                state.time = 0.0;
                state.step = 0;
                let v = spec.wall_velocity;
                let p = &mut state.particles;
                for k in 0..p.len() {
                    if p.kind[k] == Kind::Fixed {
                        let s = if p.pos[k].x > 0.0 { v } else { -v };
                        p.vel[k] = DVec3::new(0.0, s, 0.0);
                    }
                }
                self.sim = Engine::from_state(
                    &self.ranks,
                    spec.sim_config(Stage::Shear),
                    state,
                    spec.species(),
                    spec.flat_walls(),
                )?;
                self.stage = Stage::Shear;
            }
            Stage::Shear | Stage::Done => self.stage = Stage::Done,
        }
        Ok(())
    }

    /// Global quantities of the cell for the time series.
    pub fn observables(&self) -> CellObservables {
        let d = self.sim.diagnostics();
        let p = self.sim.particles();
        let mut f_right = 0.0;
        let mut f_left = 0.0;
        let mut n_free = 0usize;
        let mut n_fixed = 0usize;
        let mut in_walls = 0usize;
        let hw = 0.5 * self.spec.width;
        let mut tops: Vec<f64> = Vec::new();
        // sums in id order: identical after a resume (storage order changes)
        for k in self.sim.order_by_id() {
            let k = k as usize;
            match p.kind[k] {
                Kind::Fixed => {
                    n_fixed += 1;
                    if p.pos[k].x > 0.0 {
                        f_right += p.force[k].y;
                    } else {
                        f_left += p.force[k].y;
                    }
                }
                Kind::Free => {
                    n_free += 1;
                    in_walls += usize::from(in_wall_layer(p.pos[k], hw));
                    tops.push(p.pos[k].z + p.radius[k]);
                }
            }
        }
        CellObservables {
            stage: self.stage,
            time: self.sim.time(),
            diagnostics: d,
            wall_force_y_right: f_right,
            wall_force_y_left: f_left,
            bed_height: bed_height(&mut tops),
            n_free,
            n_fixed,
            in_walls,
        }
    }
}

/// Steps from step `step` to the next multiple of `every` (at least 1;
/// unbounded when `every` is 0, which has no multiple after step 0).
fn steps_to_check(step: u64, every: u64) -> u64 {
    if every == 0 {
        u64::MAX
    } else {
        every - step % every
    }
}

/// How many of at most `k` steps of `dt` from time `t` start before `end`:
/// the shear stage takes a step while its time is below `end`. The time is
/// summed here as the engine sums it (one `+= dt` per step), so the count is
/// the one the per-step test would give.
fn steps_before(t: f64, dt: f64, end: f64, k: u64) -> u64 {
    let (mut t, mut n) = (t, 0);
    // a NaN time never reaches the end, as in the per-step test
    while n < k && matches!(t.partial_cmp(&end), None | Some(std::cmp::Ordering::Less)) {
        t += dt;
        n += 1;
    }
    n
}

/// Whether a centre lies in the rough wall layer of a cell of half-width `hw`.
fn in_wall_layer(x: DVec3, hw: f64) -> bool {
    x.z < 0.0 || x.x.abs() > hw
}

/// Removes free particles inside the rough walls (centre below z = 0 or
/// beyond |x| = W/2) and the springs that involve them; returns how many.
///
/// A flow particle that has fallen into a hole of the rough wall layer
/// would be crushed by the prescribed wall motion (against the flat wall
/// behind the layer, or between the two halves of the split): it is taken
/// out and counted (`removed_from_walls` in run.json).
fn remove_trapped(state: &mut SimState, hw: f64) -> usize {
    let p = &state.particles;
    let trapped: Vec<u32> = (0..p.len())
        .filter(|&k| p.kind[k] == Kind::Free && in_wall_layer(p.pos[k], hw))
        .map(|k| p.id[k])
        .collect();
    if trapped.is_empty() {
        return 0;
    }
    let mut sorted = trapped.clone();
    sorted.sort_unstable();
    let gone = |id: u32| sorted.binary_search(&id).is_ok();
    let ids = state.particles.id.clone();
    state.particles.retain(|k| !gone(ids[k]));
    state.pair_history.retain(|&(a, b, _)| !gone(a) && !gone(b));
    state.wall_history.retain(|&(a, _, _)| !gone(a));
    trapped.len()
}

/// Per-sample global quantities.
#[derive(Debug, Clone, Copy)]
pub struct CellObservables {
    /// Stage at the time of the sample.
    pub stage: Stage,
    /// Simulated time.
    pub time: f64,
    /// Energies, contact count and largest overlap.
    pub diagnostics: granum_dem::Diagnostics,
    /// y force exerted on the wall particles with x > 0 (by the flow).
    pub wall_force_y_right: f64,
    /// y force on the wall particles with x ≤ 0.
    pub wall_force_y_left: f64,
    /// Bed height: the 95th percentile of the flow particles' tops, in d.
    pub bed_height: f64,
    /// Flow particles.
    pub n_free: usize,
    /// Fixed (wall) particles.
    pub n_fixed: usize,
    /// Flow particles whose centre is inside the rough wall layer.
    pub in_walls: usize,
}

/// Bed height: the 95th percentile of the particle tops (robust against a
/// few particles bouncing on the surface); 0 when there are no particles.
pub fn bed_height(tops: &mut [f64]) -> f64 {
    if tops.is_empty() {
        return 0.0;
    }
    // the k-th in the total order, as a full sort would put it (linear time)
    let k = ((tops.len() as f64 - 1.0) * 0.95).round() as usize;
    *tops.select_nth_unstable_by(k, |a, b| a.total_cmp(b)).1
}

fn sorted_by_id(p: &Particles) -> Vec<usize> {
    let mut o: Vec<usize> = (0..p.len()).collect();
    o.sort_by_key(|&k| p.id[k]);
    o
}

struct InsertRegion {
    x: (f64, f64),
    length: f64,
    height: f64,
    a_step: f64,
    wall_stage: bool,
}

/// Random sequential insertion without overlap (docs/physics.md §3.3, §3.4).
fn insert(
    p: &mut Particles,
    rng: &mut Xoshiro256pp,
    spec: &CellSpec,
    n: usize,
    region: &InsertRegion,
    r_min: f64,
    r_max: f64,
) {
    let mut grid = InsertGrid::new(2.0 * r_max, region.length);
    for k in 0..p.len() {
        grid.add(p.pos[k], k as u32);
    }
    let walls = spec.flat_walls();
    let mut a = 0.0f64;
    let mut r = r_max;
    let mut inserted = 0;
    while inserted < n {
        let x = rng.range(region.x.0 + r, region.x.1 - r);
        let y = rng.range(r, region.length - r);
        let z_hi = if region.wall_stage {
            (region.height * a - r).max(r)
        } else {
            region.height * a - r
        };
        let z = rng.range(r, z_hi);
        let pos = DVec3::new(x, y, z);
        let free_of_walls = walls.iter().all(|w| w.distance(pos) >= r);
        if free_of_walls && !grid.overlaps(pos, r, p) {
            let k = p.add_sphere(pos, r, spec.density, 0, Kind::Free);
            grid.add(pos, k as u32);
            inserted += 1;
            r = rng.range(r_min, r_max);
        } else {
            a += region.a_step;
        }
    }
}

/// Hashes the integer cell keys of [`InsertGrid`] with a multiply-rotate
/// mix: the insertion probes 27 cells per attempt, and the standard
/// library's DoS-resistant hasher made it a second or more per pour stage.
/// Lookups give the same answers whatever the hash, so the insertion is
/// unchanged.
#[derive(Default, Clone, Copy)]
struct BuildCellHasher;

impl std::hash::BuildHasher for BuildCellHasher {
    type Hasher = CellHasher;
    fn build_hasher(&self) -> CellHasher {
        CellHasher(0)
    }
}

/// See [`BuildCellHasher`].
struct CellHasher(u64);

impl std::hash::Hasher for CellHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(u64::from(b));
        }
    }
    fn write_i64(&mut self, x: i64) {
        self.write_u64(x as u64);
    }
    fn write_u64(&mut self, x: u64) {
        const K: u64 = 0x9e37_79b9_7f4a_7c15;
        self.0 = (self.0.rotate_left(26) ^ x).wrapping_mul(K);
    }
}

/// A hash grid for the insertion overlap test, periodic in y.
struct InsertGrid {
    cell: f64,
    ny: i64,
    cell_y: f64,
    length: f64,
    map: HashMap<(i64, i64, i64), Vec<u32>, BuildCellHasher>,
}

impl InsertGrid {
    fn new(cell: f64, length: f64) -> Self {
        let ny = ((length / cell).floor() as i64).max(1);
        Self {
            cell,
            ny,
            cell_y: length / ny as f64,
            length,
            map: HashMap::default(),
        }
    }
    fn key(&self, x: DVec3) -> (i64, i64, i64) {
        (
            (x.x / self.cell).floor() as i64,
            ((x.y / self.cell_y).floor() as i64).rem_euclid(self.ny),
            (x.z / self.cell).floor() as i64,
        )
    }
    fn add(&mut self, x: DVec3, k: u32) {
        let key = self.key(x);
        self.map.entry(key).or_default().push(k);
    }
    fn overlaps(&self, x: DVec3, r: f64, p: &Particles) -> bool {
        let (cx, cy, cz) = self.key(x);
        let mut ys = [0i64; 3];
        let mut m = 0;
        for off in -1..=1 {
            let v = (cy + off).rem_euclid(self.ny);
            if !ys[..m].contains(&v) {
                ys[m] = v;
                m += 1;
            }
        }
        for dx in -1..=1 {
            for &y in &ys[..m] {
                for dz in -1..=1 {
                    if let Some(list) = self.map.get(&(cx + dx, y, cz + dz)) {
                        for &j in list {
                            let j = j as usize;
                            let mut d = x - p.pos[j];
                            if d.y > 0.5 * self.length {
                                d.y -= self.length;
                            } else if d.y < -0.5 * self.length {
                                d.y += self.length;
                            }
                            let s = r + p.radius[j];
                            if d.length_squared() < s * s {
                                return true;
                            }
                        }
                    }
                }
            }
        }
        false
    }
}
