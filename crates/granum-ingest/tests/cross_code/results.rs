//! What one code's run gives the cross-code test: per-frame checks and the
//! coarse-grained frames with the summaries the report prints.

use granum_cg::{Fields, TimeAverager};
use granum_run::cgrun::averager_from_block;

use super::vec3::{add3, norm3, sub3};

/// Checks of one frame that need no time average.
#[derive(Clone, Copy, Debug, Default)]
pub struct FrameCheck {
    pub step: u64,
    /// Σ m of the free particles.
    pub mass: f64,
    /// ∫ρ dV over the grid (midpoint rule, × L_y).
    pub mass_cg: f64,
    /// Σ_α (contact forces on α + m_α g) / (M g): the net force on the flow
    /// material from the contact data (free–free contacts cancel).
    pub net: [f64; 3],
    /// The same from the code's own per-particle forces.
    pub net_ref: [f64; 3],
    /// rms |f_data − f_code| / rms Σ_c |F_c| over free particles: how well
    /// the contact data reproduce the code's per-particle force.
    pub force_dev: f64,
    /// The same for the torque (NaN where the code gives none).
    pub torque_dev: f64,
    pub contacts: usize,
}

/// What one run gives: the coarse-grained frames (one averaging block per
/// frame), the net-force density of each frame, and per-frame checks.
pub struct RunResult {
    pub name: String,
    pub avg: TimeAverager,
    /// Per frame, on the grid: A_z from the code's own per-particle forces
    /// (LAMMPS's dumped f, granum's engine force), independent of the contact
    /// data.
    pub accel: Vec<Vec<f64>>,
    pub frames: Vec<FrameCheck>,
    /// Seconds reading (granum: filling the samples) and coarse-graining,
    /// and the CPU seconds of both (the CG runs on the rayon pool).
    pub read_s: f64,
    pub cg_s: f64,
    pub read_cg_cpu_s: f64,
    /// Seconds and CPU seconds of the simulation.
    pub sim_s: f64,
    pub sim_cpu_s: f64,
    pub bytes: u64,
    /// The last frame of the local dump: touching rows, rows with p9 ≠ 0,
    /// and those among them at the Coulomb limit μ_t |F_n|.
    pub twist: (usize, usize, usize),
}

impl RunResult {
    /// Time-averaged fields of every frame.
    pub fn fields(&self) -> Fields {
        averager_from_block(&self.avg, 0).unwrap().fields().unwrap()
    }
    /// The matching average of the net-force density.
    pub fn accel_mean(&self) -> Vec<f64> {
        let n = self.accel.len() as f64;
        let mut out = vec![0.0; self.accel[0].len()];
        for a in &self.accel {
            for (o, v) in out.iter_mut().zip(a) {
                *o += v / n;
            }
        }
        out
    }
    /// NaN for granum (its samples are checked by the net force).
    pub fn max_force_dev(&self) -> f64 {
        self.frames
            .iter()
            .map(|c| c.force_dev)
            .fold(f64::NAN, f64::max)
    }
    /// NaN where no frame has torques to check.
    pub fn max_torque_dev(&self) -> f64 {
        self.frames
            .iter()
            .map(|c| c.torque_dev)
            .fold(f64::NAN, f64::max)
    }
    /// max over frames of |net − net_ref| / (M g).
    pub fn max_net_dev(&self) -> f64 {
        self.frames
            .iter()
            .map(|c| norm3(sub3(c.net, c.net_ref)))
            .fold(0.0, f64::max)
    }
    pub fn max_mass_dev(&self) -> f64 {
        self.frames
            .iter()
            .map(|c| (c.mass_cg / c.mass - 1.0).abs())
            .fold(0.0, f64::max)
    }
    /// The mean over frames of the net force / (M g).
    pub fn mean_net(&self) -> [f64; 3] {
        let n = self.frames.len() as f64;
        let s = self.frames.iter().fold([0.0; 3], |a, c| add3(a, c.net));
        [s[0] / n, s[1] / n, s[2] / n]
    }
    pub fn fps(&self) -> f64 {
        self.frames.len() as f64 / (self.read_s + self.cg_s)
    }
}
