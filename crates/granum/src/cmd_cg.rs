//! `granum cg` (re-coarse-grain stored samples) and `granum analyze`
//! (re-analyse a finished run from its block accumulator).

use crate::args::{AnalyzeArgs, CgArgs};
use anyhow::{bail, Result};
use granum_study::cgrun::{coarse_grain_again, CgOverrides};

/// `granum cg DIR`.
pub fn cg(a: CgArgs) -> Result<()> {
    let window = match a.window.as_deref() {
        None => None,
        Some(&[t0, t1]) if t0 <= t1 => Some((t0, t1)),
        Some(_) => bail!("--window needs T0 T1 with T0 <= T1"),
    };
    let changes = CgOverrides {
        width: a.width,
        grid: a.grid.as_deref().map(|g| (g[0], g[1])),
        window,
        blocks: a.blocks,
        out: a.out,
    };
    let r = coarse_grain_again(&a.dir, &changes)?;
    let s = &r.settings;
    eprintln!(
        "coarse-grained {} samples (w = {}, {} x {} grid, window [{}, {}], {} blocks) into {}",
        r.n_samples,
        s.width,
        s.nx,
        s.nz,
        s.window.0,
        s.window.1,
        s.n_blocks,
        r.out.display()
    );
    Ok(())
}

/// `granum analyze DIR`.
pub fn analyze(a: AnalyzeArgs) -> Result<()> {
    let m = granum_study::point::reanalyse(&a.dir)?;
    println!(
        "S/d = {:.4} ± {:.4}; peak sqrt(K2)/p over |x| <= {:.1} = {:.5} ± {:.5} (next to the walls: {}); p = {:.3}; steady: {}",
        m.s_over_d.value,
        m.s_over_d.stderr.unwrap_or(f64::NAN),
        m.options.x_inner_max,
        m.skew_max_inner.map_or(f64::NAN, |e| e.value),
        m.skew_max_inner.and_then(|e| e.stderr).unwrap_or(f64::NAN),
        m.skew_wall
            .as_ref()
            .map(|e| format!("{:.5}", e.value))
            .unwrap_or_else(|| "-".into()),
        m.p_mean.value,
        m.steady.as_ref().map(|s| s.summary()).unwrap_or_default()
    );
    eprintln!("wrote {}", a.dir.join("metrics.json").display());
    Ok(())
}
