//! Writes every figure (full data, empty report, smoke-like subset) into the
//! directory named by `GRANUM_PLOTCHECK_DIR`, for a person to look at:
//!
//! ```sh
//! GRANUM_PLOTCHECK_DIR=/tmp/plotcheck cargo test --release -p granum-plot --test plotcheck
//! ```
//!
//! Without the variable the test only renders into a temporary directory.

mod common;

use std::path::PathBuf;

use granum_plot::{render_all, render_figure_png, Figure, StudyReport, DEFAULT_SIZE};

#[test]
fn write_figures_for_inspection() {
    let tmp = tempfile::tempdir().unwrap();
    let root = std::env::var_os("GRANUM_PLOTCHECK_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| tmp.path().to_path_buf());

    let full = common::synthetic_report();
    render_all(&root.join("full"), &full).unwrap();

    render_all(&root.join("empty"), &StudyReport::new("empty study")).unwrap();

    // Smoke-like: 4 points, no A_0.5 profile, no fits, a few NaNs.
    let mut smoke = common::synthetic_report();
    smoke
        .points
        .retain(|p| ["A_0", "A_1", "B_1", "C_1"].contains(&p.name.as_str()));
    smoke.points[1].max_k2p = f64::NAN;
    smoke.profiles.retain(|p| p.name != "A_0.5");
    smoke.strain_rate_map.as_mut().unwrap().name = "A_1".into();
    smoke.master_fit = None;
    smoke.log_fit = None;
    render_all(&root.join("smoke"), &smoke).unwrap();

    let small = root.join("small");
    std::fs::create_dir_all(&small).unwrap();
    for fig in Figure::ALL {
        let path = small.join(format!("{}.png", fig.stem()));
        render_figure_png(&path, fig, &full, (DEFAULT_SIZE.0 / 2, DEFAULT_SIZE.1 / 2)).unwrap();
    }
}
