//! The limits validation holds a scenario to, and the wall-stage count factor.

/// Largest particle count of any stage granum accepts (checked before anything is
/// allocated). The box volume is limited so that the derived wall-stage count stays
/// below it, too.
pub const MAX_PARTICLES: u64 = 50_000_000;
/// Largest scenario file read, in bytes. Real scenario files are a few kB.
pub const MAX_SCENARIO_BYTES: usize = 1 << 20;
/// Largest `time.dt_over_tc` (for the stiffest active mode) accepted without
/// `time.allow_unstable_dt = true`. At 0.2 t_c the stiffest pair of the paper's
/// distribution has ω·dt ≈ 0.76, well inside the Verlet limit ω·dt < 2.
pub const MAX_STABLE_DT_OVER_TC: f64 = 0.2;
/// Fewest blocks for a block-average standard error (`cg.n_blocks`).
pub const MIN_BLOCKS: u32 = 8;
/// Most integration steps a single stage may take (a run beyond it never finishes).
pub const MAX_STEPS: f64 = 1e10;
/// Most snapshot frames a run may write.
pub const MAX_FRAMES: f64 = 1e6;
/// Most CG grid points per direction.
pub const MAX_GRID: u32 = 4096;
/// Wall-stage particles per unit flow volume (docs/physics.md §3.3: 30·20·1.8·30 = 32400).
pub const WALL_STAGE_FACTOR: f64 = 1.8;
