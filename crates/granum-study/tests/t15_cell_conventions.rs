//! docs/physics.md T15 on a real (smoke) cell: the time-averaged V_y tends to the
//! wall velocity next to the right wall and the right half of the bottom, to
//! minus it on the left; ∂_x V_y > 0 with its maximum near x = 0 low in the
//! bed; the density vanishes above the bed.

use granum_io::scenario::{Preset, WindowStart};
use granum_run::run::RunOptions;
use granum_study::point::{run_point, window_fields, xz_fields};

#[test]
fn t15_direction_conventions_in_the_cell() {
    let mut s = Preset::Smoke.scenario();
    s.stages.shear_time = 200.0;
    s.cg.window_start = WindowStart::At(50.0);
    let v = s.walls.velocity;
    let dir = tempfile::tempdir().unwrap();
    let m = run_point(dir.path(), &s, RunOptions::default())
        .unwrap()
        .unwrap();
    let (_, fields) = window_fields(dir.path(), &m).unwrap();
    let f = xz_fields(&fields).unwrap();
    let (nx, nz) = (f.nx(), f.nz());
    let at = |ix: usize, iz: usize| iz * nx + ix;
    // rows in the lower bed where there is material
    let rows: Vec<usize> = (0..nz)
        .filter(|&iz| f.z[iz] > 1.0 && f.z[iz] < 5.0)
        .collect();
    assert!(!rows.is_empty());
    for &iz in &rows {
        let (l, r) = (at(0, iz), at(nx - 1, iz));
        // next to the walls the flow is dragged with them (rough walls: within 40 %)
        assert!(
            f.vy[r] > 0.6 * v,
            "z = {}: V_y at the right wall {} (wall {v})",
            f.z[iz],
            f.vy[r]
        );
        assert!(
            f.vy[l] < -0.6 * v,
            "z = {}: V_y at the left wall {}",
            f.z[iz],
            f.vy[l]
        );
        assert!(f.vy[r] < 1.2 * v && f.vy[l] > -1.2 * v);
    }
    // ∂_x V_y positive in the middle, largest near x = 0 at small z
    let iz = rows[0];
    let (imax, gmax) = (0..nx)
        .map(|ix| (ix, f.dvydx[at(ix, iz)]))
        .fold((0, f64::NEG_INFINITY), |a, b| if b.1 > a.1 { b } else { a });
    assert!(gmax > 0.0);
    assert!(
        f.x[imax].abs() < 2.0,
        "strain-rate maximum at x = {}",
        f.x[imax]
    );
    let mid = nx / 2;
    assert!(f.dvydx[at(mid, iz)] > 0.0);
    // the density falls off above the bed (the top row is within one kernel
    // width of the free surface; fixed particles are never sampled, see
    // samples_orientation.rs)
    let top = nz - 1;
    assert!(f.z[top] > 9.5);
    let rho_top = (0..nx).map(|ix| f.density[at(ix, top)]).fold(0.0, f64::max);
    let rho_mid = (0..nx)
        .map(|ix| f.density[at(ix, rows[0])])
        .fold(0.0, f64::max);
    assert!(
        rho_top < 0.5 * rho_mid,
        "density at the top {rho_top}, in the bed {rho_mid}"
    );
}
