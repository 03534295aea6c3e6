//! The typed scenario: one struct per TOML table, the paper's defaults, and the
//! `"auto"`-or-value types [`Count`] and [`WindowStart`].

use std::fmt;

use serde::de::{self, Visitor};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use super::limits::MIN_BLOCKS;

/// A validated-on-parse description of one shear-cell run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Run name (letters, digits, `_`, `-`, `.`; used as a directory name).
    pub name: String,
    /// Seed of every random draw of the run.
    pub seed: u64,
    /// `[box]`: the cell geometry.
    #[serde(rename = "box")]
    pub geometry: Geometry,
    /// `[particles]`: size distribution, density and counts.
    #[serde(default)]
    pub particles: Particles,
    /// `[contact]`: the contact law's parameters.
    pub contact: Contact,
    /// `[time]`: the time step.
    #[serde(default)]
    pub time: TimeStep,
    /// `[walls]`: wall motion during the shear stage.
    pub walls: Walls,
    /// `[stages]`: stopping criteria and lengths of the three stages.
    pub stages: Stages,
    /// `[output]`: what the run writes and how often.
    #[serde(default)]
    pub output: Output,
    /// `[cg]`: coarse-graining grid, kernel, sampling and averaging window.
    #[serde(default)]
    pub cg: CoarseGraining,
}

/// `[box]`: flow region x ∈ [−W/2, W/2], y ∈ [0, L) periodic, z ∈ [0, H].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Geometry {
    /// W, width of the flow region in x (d).
    pub width: f64,
    /// L, periodic length in y (d).
    pub length: f64,
    /// H, flow height used for insertion and the side walls (d).
    pub height: f64,
    /// Thickness of the particle walls (d).
    #[serde(default = "defaults::wall_thickness")]
    pub wall_thickness: f64,
}

/// `[particles]`: radii uniform in [r_min, s·r_min] with mean volume that of a
/// sphere of diameter `diameter`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Particles {
    /// s = r_max / r_min (paper: 2^(1/3)).
    pub size_ratio: f64,
    /// Mean-volume diameter d (the length unit, 1).
    pub diameter: f64,
    /// Particle density (paper 6/π, so that the mean mass is 1).
    pub density: f64,
    /// Flow particles inserted in the fill stage (`auto`: round(W·L·H)).
    pub n_flow: Count,
    /// Particles poured in the wall-making stage (`auto`: round(W·L·1.8·H)).
    pub n_wall_stage: Count,
}

/// `[contact]`: linear spring-dashpot in all four degrees of freedom (docs/physics.md §1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Contact {
    /// Normal stiffness k_n.
    #[serde(default = "defaults::k_n")]
    pub k_n: f64,
    /// k_s / k_n (paper 2/7).
    #[serde(default = "defaults::k_s_over_k_n")]
    pub k_s_over_k_n: f64,
    /// k_r / k_n (paper 2/5).
    #[serde(default = "defaults::k_r_over_k_n")]
    pub k_r_over_k_n: f64,
    /// k_t / k_n (paper 2/5).
    #[serde(default = "defaults::k_t_over_k_n")]
    pub k_t_over_k_n: f64,
    /// Normal dissipation γ_n.
    #[serde(default = "defaults::gamma")]
    pub gamma_n: f64,
    /// Sliding dissipation γ_s.
    #[serde(default = "defaults::gamma")]
    pub gamma_s: f64,
    /// Rolling dissipation γ_r.
    #[serde(default = "defaults::gamma")]
    pub gamma_r: f64,
    /// Torsion dissipation γ_t.
    #[serde(default = "defaults::gamma")]
    pub gamma_t: f64,
    /// Sliding friction coefficient (static = dynamic).
    pub mu_s: f64,
    /// Rolling friction coefficient (static = dynamic).
    pub mu_r: f64,
    /// Torsion friction coefficient (static = dynamic).
    pub mu_t: f64,
}

/// `[time]`: the time step as a fraction of the collision time.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TimeStep {
    /// dt / t_c (paper drivers 0.1; textbook 0.02).
    pub dt_over_tc: f64,
    /// Accept dt beyond [`MAX_STABLE_DT_OVER_TC`](super::limits::MAX_STABLE_DT_OVER_TC) (for blow-up tests only).
    pub allow_unstable_dt: bool,
}

/// `[walls]`: prescribed wall-particle motion in the shear stage.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Walls {
    /// v_y of wall particles with x > 0; those with x ≤ 0 move with −v_y.
    pub velocity: f64,
}

/// `[stages]`: wall making, filling, shearing (docs/physics.md §3.3–§3.5).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Stages {
    /// Wall stage ends when E_kin < ratio · E_el.
    #[serde(default = "defaults::ke_ratio")]
    pub wall_ke_ratio: f64,
    /// Steps between checks of the wall-stage criterion.
    #[serde(default = "defaults::check_every")]
    pub wall_check_every: u64,
    /// Longest wall stage (time units) even if the criterion is not met.
    #[serde(default = "defaults::stage_max_time")]
    pub wall_max_time: f64,
    /// Fill stage ends when E_kin < ratio · E_el.
    #[serde(default = "defaults::ke_ratio")]
    pub fill_ke_ratio: f64,
    /// Steps between checks of the fill criterion.
    #[serde(default = "defaults::check_every")]
    pub fill_check_every: u64,
    /// Longest fill stage (time units) even if the criterion is not met.
    #[serde(default = "defaults::stage_max_time")]
    pub fill_max_time: f64,
    /// Length of the shear stage, t_max (time units; paper 4000).
    pub shear_time: f64,
    /// Keep flow particles that enter the rough wall layer (centre below
    /// z = 0 or beyond |x| = W/2) instead of taking them out at the end of
    /// the fill and at every shear-stage check (docs/physics.md §3.5).
    #[serde(default)]
    pub keep_trapped: bool,
}

/// `[output]`: cadences in simulated time units.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Output {
    /// Time between rows of `timeseries.csv`.
    pub timeseries_every: f64,
    /// Time between checkpoints.
    pub checkpoint_every: f64,
    /// Time between ParaView snapshots (0 = none).
    pub snapshot_every: f64,
    /// Store the CG samples on disk for later re-analysis.
    pub store_samples: bool,
}

/// `[cg]`: Gaussian coarse graining on an x–z grid (docs/physics.md §4, §6 item 8).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CoarseGraining {
    /// w, the kernel's standard deviation (d).
    pub width: f64,
    /// Cutoff in units of w.
    pub cutoff: f64,
    /// Grid points in x.
    pub nx: u32,
    /// Grid points in z.
    pub nz: u32,
    /// Time between samples taken for the average (time units).
    pub sample_every: f64,
    /// Start of the averaging window in shear-stage time, or `auto`.
    pub window_start: WindowStart,
    /// Blocks for block-average standard errors.
    pub n_blocks: u32,
}

/// A particle count: derived from the box (`"auto"`) or given.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Count {
    /// Derived from the box (docs/physics.md §3.3, §3.4).
    #[default]
    Auto,
    /// Given explicitly.
    Fixed(u64),
}

/// Where the averaging window starts.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum WindowStart {
    /// Steady-state detection decides.
    #[default]
    Auto,
    /// A fixed shear-stage time.
    At(f64),
}

/// The three built-in scales (the presets table of docs/study.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Preset {
    /// CI and a first look: a few hundred particles, well under a minute.
    Smoke,
    /// A laptop reproduction of the paper's orderings of the skew peak
    /// between points, about 2 minutes a point on one core.
    Quick,
    /// The study as published.
    Paper,
}

impl Preset {
    /// All presets, smallest first.
    pub const ALL: [Preset; 3] = [Preset::Smoke, Preset::Quick, Preset::Paper];

    /// The preset's name as used on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Preset::Smoke => "smoke",
            Preset::Quick => "quick",
            Preset::Paper => "paper",
        }
    }
}

impl fmt::Display for Preset {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The paper's values of the keys that have a default (used by serde and the presets).
mod defaults {
    pub(super) fn wall_thickness() -> f64 {
        1.0
    }
    pub(super) fn size_ratio() -> f64 {
        2f64.powf(1.0 / 3.0)
    }
    pub(super) fn density() -> f64 {
        6.0 / std::f64::consts::PI
    }
    pub(super) fn k_n() -> f64 {
        2000.0
    }
    pub(super) fn k_s_over_k_n() -> f64 {
        2.0 / 7.0
    }
    pub(super) fn k_r_over_k_n() -> f64 {
        0.4
    }
    pub(super) fn k_t_over_k_n() -> f64 {
        0.4
    }
    pub(super) fn gamma() -> f64 {
        2.5
    }
    pub(super) fn ke_ratio() -> f64 {
        1.0
    }
    pub(super) fn check_every() -> u64 {
        101
    }
    pub(super) fn stage_max_time() -> f64 {
        1000.0
    }
}

impl Default for Particles {
    fn default() -> Self {
        Self {
            size_ratio: defaults::size_ratio(),
            diameter: 1.0,
            density: defaults::density(),
            n_flow: Count::Auto,
            n_wall_stage: Count::Auto,
        }
    }
}

impl Default for TimeStep {
    fn default() -> Self {
        Self {
            dt_over_tc: 0.1,
            allow_unstable_dt: false,
        }
    }
}

impl Default for Output {
    fn default() -> Self {
        Self {
            timeseries_every: 1.0,
            checkpoint_every: 100.0,
            snapshot_every: 0.0,
            store_samples: false,
        }
    }
}

impl Default for CoarseGraining {
    fn default() -> Self {
        Self {
            width: 1.0,
            cutoff: 3.0,
            nx: 50,
            nz: 50,
            sample_every: 10.0,
            window_start: WindowStart::Auto,
            n_blocks: MIN_BLOCKS,
        }
    }
}

impl Contact {
    /// The paper's contact law (docs/physics.md §1.9) with the given friction coefficients.
    pub(super) fn paper(mu_s: f64, mu_r: f64, mu_t: f64) -> Self {
        Self {
            k_n: defaults::k_n(),
            k_s_over_k_n: defaults::k_s_over_k_n(),
            k_r_over_k_n: defaults::k_r_over_k_n(),
            k_t_over_k_n: defaults::k_t_over_k_n(),
            gamma_n: defaults::gamma(),
            gamma_s: defaults::gamma(),
            gamma_r: defaults::gamma(),
            gamma_t: defaults::gamma(),
            mu_s,
            mu_r,
            mu_t,
        }
    }
}

impl Stages {
    /// The paper's stopping criteria (E_kin < E_el every 101 steps) with the given
    /// stage caps and shear length.
    pub(super) fn with_times(wall_max_time: f64, fill_max_time: f64, shear_time: f64) -> Self {
        Self {
            wall_ke_ratio: defaults::ke_ratio(),
            wall_check_every: defaults::check_every(),
            wall_max_time,
            fill_ke_ratio: defaults::ke_ratio(),
            fill_check_every: defaults::check_every(),
            fill_max_time,
            shear_time,
            keep_trapped: false,
        }
    }
}

// ---------------------------------------------------------------------------------
// Count and WindowStart: integer / number or the string "auto".

impl Serialize for Count {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Count::Auto => s.serialize_str("auto"),
            Count::Fixed(n) => s.serialize_u64(*n),
        }
    }
}

impl<'de> Deserialize<'de> for Count {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = Count;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a particle count (an integer >= 1) or \"auto\"")
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Count, E> {
                u64::try_from(v)
                    .map(Count::Fixed)
                    .map_err(|_| E::invalid_value(de::Unexpected::Signed(v), &self))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Count, E> {
                Ok(Count::Fixed(v))
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<Count, E> {
                if v == "auto" {
                    Ok(Count::Auto)
                } else {
                    Err(E::invalid_value(de::Unexpected::Str(v), &self))
                }
            }
        }
        d.deserialize_any(V)
    }
}

impl Serialize for WindowStart {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            WindowStart::Auto => s.serialize_str("auto"),
            WindowStart::At(t) => s.serialize_f64(*t),
        }
    }
}

impl<'de> Deserialize<'de> for WindowStart {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = WindowStart;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a shear-stage time (a number >= 0) or \"auto\"")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<WindowStart, E> {
                Ok(WindowStart::At(v))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<WindowStart, E> {
                Ok(WindowStart::At(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<WindowStart, E> {
                Ok(WindowStart::At(v as f64))
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<WindowStart, E> {
                if v == "auto" {
                    Ok(WindowStart::Auto)
                } else {
                    Err(E::invalid_value(de::Unexpected::Str(v), &self))
                }
            }
        }
        d.deserialize_any(V)
    }
}
