//! How much a point needs: CPUs, memory and wall time, sized from its scenario.
//!
//! The estimates are upper bounds with a margin, for a batch system's request:
//!
//! - **work** in particle-steps: the wall stage runs the wall-stage particles for at
//!   most `wall_max_time`, the fill and shear stages at most every particle (wall
//!   and flow) for `fill_max_time + shear_time`;
//! - **time**: work / speed (particle-steps per second at the point's thread count,
//!   measured with `granum bench engine` or given), times [`CG_OVERHEAD`] for the
//!   coarse graining, times [`TIME_MARGIN`], at least [`MIN_TIME_S`];
//! - **memory**: per particle (state, neighbour cells and lists, contact springs at
//!   [`CONTACTS_PER_PARTICLE`]), plus the CG grid's running sums per block, plus the
//!   process itself, times [`MEM_MARGIN`], at least [`MIN_MEM_MIB`].

use granum_io::scenario::Scenario;

/// Contacts per particle assumed for memory (a dense packing has about 6).
pub const CONTACTS_PER_PARTICLE: f64 = 8.0;
/// Bytes per particle: state, forces, neighbour-cell entries, Verlet list slots.
pub const BYTES_PER_PARTICLE: f64 = 1024.0;
/// Bytes per contact: the three tangential springs and the twist (4 × 3 f64) and keys.
pub const BYTES_PER_CONTACT: f64 = 160.0;
/// Fields accumulated per CG grid point (stress, couple stress, density, velocity, …).
pub const CG_FIELDS: f64 = 48.0;
/// Resident size of the process before it holds any particle, MiB.
pub const BASE_MIB: f64 = 48.0;
/// Factor on the memory estimate.
pub const MEM_MARGIN: f64 = 2.0;
/// Smallest memory request, MiB.
pub const MIN_MEM_MIB: u64 = 256;
/// Factor on the engine's speed for the coarse graining and the writers.
pub const CG_OVERHEAD: f64 = 1.25;
/// Factor on the time estimate.
pub const TIME_MARGIN: f64 = 1.5;
/// Shortest time request, seconds.
pub const MIN_TIME_S: u64 = 10 * 60;

/// A point's request.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JobSize {
    /// CPUs (the point's threads).
    pub cpus: u32,
    /// Memory, MiB.
    pub mem_mib: u64,
    /// Wall-time limit, seconds (a whole number of minutes).
    pub time_s: u64,
    /// The work estimate it came from, particle-steps.
    pub particle_steps: f64,
}

/// Errors of the sizing.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SizingError {
    /// The speed is not a positive number.
    #[error("speed must be a positive number of particle-steps per second, got {0}")]
    Speed(f64),
    /// No thread.
    #[error("threads must be at least 1")]
    Threads,
}

/// Upper bound of the particle-steps of one run of `s`.
pub fn particle_steps(s: &Scenario) -> f64 {
    let dt = s.time_step();
    let n_wall = s.n_wall_stage() as f64;
    let n_all = n_wall + s.n_flow() as f64;
    let walls = (s.stages.wall_max_time / dt).ceil();
    let rest = ((s.stages.fill_max_time + s.stages.shear_time) / dt).ceil();
    n_wall * walls + n_all * rest
}

/// Peak memory estimate of one run of `s`, MiB, before the margin.
pub fn memory_estimate_mib(s: &Scenario) -> f64 {
    let n = (s.n_wall_stage() + s.n_flow()) as f64;
    let particles = n * (BYTES_PER_PARTICLE + CONTACTS_PER_PARTICLE * BYTES_PER_CONTACT);
    let blocks = f64::from(s.cg.n_blocks.max(1)) + 1.0; // the blocks and the running one
    let cg = f64::from(s.cg.nx) * f64::from(s.cg.nz) * CG_FIELDS * 8.0 * blocks;
    BASE_MIB + (particles + cg) / (1024.0 * 1024.0)
}

/// The request for one point of `s` at `threads`, with the engine running at
/// `speed` particle-steps per second at that thread count.
pub fn job_size(s: &Scenario, threads: usize, speed: f64) -> Result<JobSize, SizingError> {
    if !(speed.is_finite() && speed > 0.0) {
        return Err(SizingError::Speed(speed));
    }
    if threads == 0 {
        return Err(SizingError::Threads);
    }
    let work = particle_steps(s);
    let secs = work / speed * CG_OVERHEAD * TIME_MARGIN;
    let time_s = ((secs.max(MIN_TIME_S as f64) / 60.0).ceil() as u64) * 60;
    let mem = (memory_estimate_mib(s) * MEM_MARGIN).ceil() as u64;
    // whole 64 MiB steps read better in a job script
    let mem_mib = mem.max(MIN_MEM_MIB).div_ceil(64) * 64;
    Ok(JobSize {
        cpus: threads as u32,
        mem_mib,
        time_s,
        particle_steps: work,
    })
}

/// SLURM's `--time` syntax: `D-HH:MM:SS`, or `HH:MM:SS` under a day.
pub fn slurm_time(secs: u64) -> String {
    let (d, r) = (secs / 86_400, secs % 86_400);
    let (h, m, s) = (r / 3600, r % 3600 / 60, r % 60);
    if d > 0 {
        format!("{d}-{h:02}:{m:02}:{s:02}")
    } else {
        format!("{h:02}:{m:02}:{s:02}")
    }
}

/// SLURM's `--mem` syntax for `mib` MiB: `G` when a whole number of GiB, else `M`.
pub fn slurm_mem(mib: u64) -> String {
    if mib.is_multiple_of(1024) {
        format!("{}G", mib / 1024)
    } else {
        format!("{mib}M")
    }
}

/// A request that is either sized here (`auto`) or given as it is.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum Limit {
    /// Sized from the work ([`job_size`]).
    #[default]
    Auto,
    /// Given as it is (SLURM syntax, e.g. `12:00:00` or `4G`).
    Given(String),
}

impl Limit {
    /// The given value, or `auto()` for [`Limit::Auto`].
    pub fn or_else(&self, auto: impl FnOnce() -> String) -> String {
        match self {
            Limit::Auto => auto(),
            Limit::Given(v) => v.clone(),
        }
    }
}

impl std::str::FromStr for Limit {
    type Err = std::convert::Infallible;

    /// `auto` is [`Limit::Auto`]; anything else is given as it is.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Ok(if s == "auto" {
            Limit::Auto
        } else {
            Limit::Given(s.to_string())
        })
    }
}

impl std::fmt::Display for Limit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Limit::Auto => f.write_str("auto"),
            Limit::Given(v) => f.write_str(v),
        }
    }
}

/// Free particles of the speed measurement behind `auto` time limits.
pub const SPEED_PARTICLES: usize = 3000;
/// Timed steps of that measurement (also its untimed settling steps).
pub const SPEED_STEPS: u64 = 300;

/// Engine speed at `threads`, particle-steps/s: a short run of the `granum bench
/// engine` workload (a settled packing, the full contact law) on this machine.
pub fn measure_speed(threads: usize) -> f64 {
    let mut sim = granum_dem::bench::engine_workload(SPEED_PARTICLES, threads, SPEED_STEPS);
    granum_dem::bench::time_steps(&mut sim, SPEED_STEPS).particle_steps_per_s
}

/// Parses SLURM's `--time` forms `MM`, `MM:SS`, `HH:MM:SS`, `D-HH`, `D-HH:MM`,
/// `D-HH:MM:SS` into seconds (None for anything else, e.g. `UNLIMITED`).
pub fn parse_slurm_time(t: &str) -> Option<u64> {
    let num = |s: &str| -> Option<u64> {
        (!s.is_empty() && s.bytes().all(|b| b.is_ascii_digit()))
            .then(|| s.parse().ok())
            .flatten()
    };
    let (days, rest) = match t.split_once('-') {
        Some((d, r)) => (Some(num(d)?), r),
        None => (None, t),
    };
    let parts: Vec<u64> = rest.split(':').map(num).collect::<Option<_>>()?;
    let s = match (days, parts.as_slice()) {
        (None, [m]) => m * 60,
        (None, [m, s]) => m * 60 + s,
        (None, [h, m, s]) => h * 3600 + m * 60 + s,
        (Some(d), [h]) => d * 86_400 + h * 3600,
        (Some(d), [h, m]) => d * 86_400 + h * 3600 + m * 60,
        (Some(d), [h, m, s]) => d * 86_400 + h * 3600 + m * 60 + s,
        _ => return None,
    };
    Some(s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use granum_io::scenario::Preset;

    #[test]
    fn bigger_scenarios_need_more_and_margins_hold() {
        let smoke = job_size(&Preset::Smoke.scenario(), 1, 1e6).unwrap();
        let paper = job_size(&Preset::Paper.scenario(), 4, 1e6).unwrap();
        assert!(paper.particle_steps > 100.0 * smoke.particle_steps);
        assert!(paper.mem_mib > smoke.mem_mib || smoke.mem_mib == MIN_MEM_MIB);
        assert!(paper.time_s > smoke.time_s);
        assert_eq!(paper.cpus, 4);
        assert_eq!(smoke.time_s, MIN_TIME_S, "smoke is minutes at 1e6 ps/s");
        let raw = paper.particle_steps / 1e6;
        assert!(paper.time_s as f64 >= raw * CG_OVERHEAD * TIME_MARGIN);
        assert!(paper.time_s as f64 <= raw * CG_OVERHEAD * TIME_MARGIN + 60.0);
        // twice the speed, about half the time
        let fast = job_size(&Preset::Paper.scenario(), 4, 2e6).unwrap();
        assert!((fast.time_s as f64 / paper.time_s as f64 - 0.5).abs() < 0.01);
        assert_eq!(paper.mem_mib % 64, 0);
    }

    #[test]
    fn bad_speed_and_threads_are_refused() {
        let s = Preset::Smoke.scenario();
        assert_eq!(job_size(&s, 1, 0.0), Err(SizingError::Speed(0.0)));
        assert!(job_size(&s, 1, f64::NAN).is_err());
        assert_eq!(job_size(&s, 0, 1e6), Err(SizingError::Threads));
    }

    #[test]
    fn slurm_syntax_round_trips() {
        for s in [600, 3600, 86_399, 86_400, 200_000] {
            assert_eq!(parse_slurm_time(&slurm_time(s)), Some(s));
        }
        assert_eq!(slurm_time(90_061), "1-01:01:01");
        assert_eq!(parse_slurm_time("30"), Some(1800));
        assert_eq!(parse_slurm_time("2-00"), Some(172_800));
        assert_eq!(parse_slurm_time("UNLIMITED"), None);
        assert_eq!(parse_slurm_time("1:2:3:4"), None);
        assert_eq!(slurm_mem(2048), "2G");
        assert_eq!(slurm_mem(320), "320M");
    }

    #[test]
    fn auto_or_given() {
        assert_eq!("auto".parse::<Limit>().unwrap(), Limit::Auto);
        let g: Limit = "4G".parse().unwrap();
        assert_eq!(g, Limit::Given("4G".into()));
        assert_eq!(g.or_else(|| "x".into()), "4G");
        assert_eq!(Limit::Auto.or_else(|| "x".into()), "x");
        assert_eq!(g.to_string(), "4G");
    }
}
