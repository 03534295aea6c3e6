//! The scenario mapped onto the cell's numbers.

use granum_io::scenario::Scenario;

use crate::cell::CellSpec;

/// Maps a validated scenario onto the cell's numbers.
pub fn cell_spec(s: &Scenario, threads: usize) -> CellSpec {
    let c = &s.contact;
    let contact = granum_dem::ContactParams {
        k_n: c.k_n,
        gamma_n: c.gamma_n,
        k_s: c.k_s_over_k_n * c.k_n,
        gamma_s: c.gamma_s,
        mu_s: c.mu_s,
        k_r: c.k_r_over_k_n * c.k_n,
        gamma_r: c.gamma_r,
        mu_r: c.mu_r,
        k_t: c.k_t_over_k_n * c.k_n,
        gamma_t: c.gamma_t,
        mu_t: c.mu_t,
    };
    CellSpec {
        width: s.geometry.width,
        length: s.geometry.length,
        height: s.geometry.height,
        wall_thickness: s.geometry.wall_thickness,
        n_wall_stage: s.n_wall_stage() as usize,
        n_flow: s.n_flow() as usize,
        diameter: s.particles.diameter,
        radius_ratio: s.particles.size_ratio,
        density: s.particles.density,
        contact,
        dt: s.time_step(),
        allow_unstable_dt: s.time.allow_unstable_dt,
        gravity: 1.0,
        wall_velocity: s.walls.velocity,
        settle_ratio: s.stages.fill_ke_ratio,
        check_every: s.stages.fill_check_every,
        min_settle_time: crate::cell::MIN_SETTLE_TIME,
        max_settle_time: s.stages.fill_max_time,
        shear_time: s.stages.shear_time,
        skin: 0.2,
        shear_skin: 0.1,
        threads,
        seed: s.seed,
        keep_trapped: s.stages.keep_trapped,
    }
}
