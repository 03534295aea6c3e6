//! What the tests of this crate share: metrics of a synthetic cell.

use granum_analysis::{analyse_run, AnalysisOptions, Metrics, XzFields};

/// Metrics of a cell with its band of half-width `width` at x = 0 (a
/// Gaussian strain rate), p falling with height and a skew stress of 1 %
/// of p everywhere, over two equal blocks.
pub fn metrics(width: f64) -> Metrics {
    let x: Vec<f64> = (0..50).map(|i| -14.7 + 0.6 * i as f64).collect();
    let z: Vec<f64> = (0..50).map(|j| 0.3 + 0.6 * j as f64).collect();
    let mut f = XzFields::zeros(x.clone(), z.clone());
    for (iz, &zz) in z.iter().enumerate() {
        for (ix, &xx) in x.iter().enumerate() {
            let i = f.index(ix, iz);
            f.dvydx[i] = (-(xx * xx) / (width * width)).exp();
            f.density[i] = 1.9;
            f.p[i] = 31.0 - zz;
            f.skew_xz[i] = 0.01 * f.p[i];
        }
    }
    analyse_run(&f, &[f.clone(), f.clone()], &AnalysisOptions::paper()).unwrap()
}
