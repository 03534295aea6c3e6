//! The three built-in presets: their scenarios and the one-line descriptions
//! generated from them.

use std::str::FromStr;

use super::errors::ScenarioError;
use super::limits::MIN_BLOCKS;
use super::schema::{
    CoarseGraining, Contact, Geometry, Output, Particles, Preset, Scenario, Stages, TimeStep,
    Walls, WindowStart,
};

impl Preset {
    /// Looks a preset up by name.
    pub fn from_name(name: &str) -> Result<Preset, ScenarioError> {
        Preset::ALL
            .into_iter()
            .find(|p| p.name() == name)
            .ok_or_else(|| ScenarioError::UnknownPreset {
                name: name.to_string(),
            })
    }

    /// One line saying what the preset is for, with its cell, wall speed, shear
    /// time and averaging window taken from [`Preset::scenario`] (so the text
    /// cannot drift from the numbers). The bed height is the estimate
    /// `H · π / (6 · 0.6)` for a packing fraction of 0.6 (docs/physics.md §3.4).
    ///
    /// ```
    /// use granum_io::scenario::Preset;
    /// for p in Preset::ALL {
    ///     let (s, text) = (p.scenario(), p.description());
    ///     assert!(text.contains(&format!("t = {}", s.stages.shear_time)), "{text}");
    ///     assert!(text.contains(&format!("{} flow particles", s.n_flow())), "{text}");
    ///     assert!(text.contains(&format!("v = {}", s.walls.velocity)), "{text}");
    /// }
    /// let smoke = Preset::Smoke.description();
    /// assert!(smoke.ends_with("t = 600, averaging window from the steady-state detection"));
    /// ```
    pub fn description(self) -> String {
        let s = self.scenario();
        let purpose = match self {
            Preset::Smoke => "CI and a first look",
            Preset::Quick => {
                "laptop reproduction of the paper's orderings of the skew peak between \
                 points (of S/d only in part; not the values: peaks up to 3x, widths up to \
                 2.8 d off; one bed per point scatters by up to 3 block errors, so close \
                 orderings need --replicas)"
            }
            Preset::Paper => "the study as published",
        };
        let g = &s.geometry;
        let bed = g.height * std::f64::consts::PI / (6.0 * 0.6);
        let v = s.walls.velocity;
        let paper_v = Preset::Paper.scenario().walls.velocity;
        let speed = if v == paper_v {
            format!("v = {v}")
        } else {
            format!("v = {v} ({}x the paper's speed)", v / paper_v)
        };
        let window = match s.cg.window_start {
            WindowStart::At(t0) => format!("average over t >= {t0}"),
            WindowStart::Auto => "averaging window from the steady-state detection".to_string(),
        };
        format!(
            "{purpose}: W = {}, L = {}, H = {} ({} flow particles, bed ~{bed:.0} d), {speed}, \
             t = {}, {window}",
            g.width,
            g.length,
            g.height,
            s.n_flow(),
            s.stages.shear_time
        )
    }

    /// The preset as a scenario, with the reference point A_0.5 (mu_s = 0.5,
    /// mu_r = mu_t = 0) as friction.
    pub fn scenario(self) -> Scenario {
        let (w, l, h, v, t, stage_cap) = match self {
            Preset::Smoke => (10.0, 4.0, 10.0, 0.05, 600.0, 300.0),
            // the paper's x-z section (the band needs its width and depth),
            // a thin periodic slab and half the shear
            Preset::Quick => (30.0, 4.0, 30.0, 0.0125, 2000.0, 1000.0),
            Preset::Paper => (30.0, 20.0, 30.0, 0.0125, 4000.0, 1000.0),
        };
        let (checkpoint_every, sample_every, window_start, n_blocks) = match self {
            Preset::Smoke => (25.0, 2.0, WindowStart::Auto, MIN_BLOCKS),
            Preset::Quick => (100.0, 5.0, WindowStart::At(1000.0), MIN_BLOCKS),
            Preset::Paper => (100.0, 10.0, WindowStart::At(1000.0), 12),
        };
        // grid spacing ≈ 0.6 d in every preset, as the paper's 50 × 50 on 30 × 30
        let (nx, nz) = match self {
            Preset::Smoke => (17, 17),
            Preset::Quick => (50, 50),
            Preset::Paper => (50, 50),
        };
        Scenario {
            name: self.name().to_string(),
            seed: 1,
            geometry: Geometry {
                width: w,
                length: l,
                height: h,
                wall_thickness: 1.0,
            },
            particles: Particles::default(),
            contact: Contact::paper(0.5, 0.0, 0.0),
            time: TimeStep::default(),
            walls: Walls { velocity: v },
            stages: Stages::with_times(stage_cap, stage_cap, t),
            output: Output {
                checkpoint_every,
                ..Output::default()
            },
            cg: CoarseGraining {
                sample_every,
                window_start,
                n_blocks,
                nx,
                nz,
                ..CoarseGraining::default()
            },
        }
    }
}

impl FromStr for Preset {
    type Err = ScenarioError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Preset::from_name(s)
    }
}
