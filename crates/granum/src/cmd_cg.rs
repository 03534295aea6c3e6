//! `granum cg` (re-coarse-grain stored samples) and `granum analyze`
//! (re-analyse a finished run from its block accumulator).

use crate::args::{AnalyzeArgs, CgArgs};
use anyhow::{bail, Result};
use granum_run::cgrun::{coarse_grain_again, CgOverrides};
use granum_run::foreign::{coarse_grain_foreign, write_foreign_fields, ForeignCg};
use granum_run::rundir::RunDir;

/// `granum cg DIR`, or `granum cg --lammps/--mercury/--plain ... --out DIR`.
pub fn cg(a: CgArgs) -> Result<()> {
    let window = match a.window.as_deref() {
        None => None,
        Some(&[t0, t1]) if t0 <= t1 => Some((t0, t1)),
        Some(_) => bail!("--window needs T0 T1 with T0 <= T1"),
    };
    let Some(dir) = a.dir.clone() else {
        return foreign(a, window);
    };
    let changes = CgOverrides {
        width: a.width,
        grid: a.grid.as_deref().map(|g| (g[0], g[1])),
        window,
        blocks: a.blocks,
        out: a.out,
    };
    let r = coarse_grain_again(&dir, &changes)?;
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

/// Another code's output: LAMMPS/LIGGGHTS, MercuryDPM or the plain format.
fn foreign(a: CgArgs, window: Option<(f64, f64)>) -> Result<()> {
    use granum_ingest::{Mapping, Source};
    let pair = |v: &[std::path::PathBuf]| (v[0].clone(), v.get(1).cloned());
    let (source, what) = if let Some(v) = &a.lammps {
        let (atoms, contacts) = pair(v);
        (Source::lammps(&atoms, contacts.as_ref()), "LAMMPS dump")
    } else if let Some(v) = &a.mercury {
        let (data, fstat) = pair(v);
        (Source::mercury(&data, fstat.as_ref()), "MercuryDPM output")
    } else if let Some(d) = &a.plain {
        (Source::PlainDir(d.clone()), "plain CSV frames")
    } else {
        bail!("give a run directory, --lammps, --mercury or --plain");
    };
    let Some(out) = a.out.clone() else {
        bail!("--out DIR is required when coarse-graining {what}");
    };
    let mapping = match &a.mapping {
        Some(p) => Mapping::from_toml_file(p)?,
        None => Mapping::default(),
    };
    let opts = ForeignCg {
        width: a.width.unwrap_or(1.0),
        grid: a.grid.as_deref().map(|g| (g[0], g[1])),
        window,
        blocks: a.blocks.unwrap_or(8),
        region: a.region.as_deref().map(|r| [r[0], r[1], r[2], r[3]]),
        ..ForeignCg::default()
    };
    let mut shown = std::time::Instant::now();
    let r = coarse_grain_foreign(&source, &mapping, &opts, |pass, p| {
        if shown.elapsed().as_secs_f64() >= 2.0 {
            shown = std::time::Instant::now();
            let what = if pass == 1 {
                "finding the frames' times"
            } else {
                "coarse graining"
            };
            eprintln!(
                "pass {pass} ({what}): {} frames, {:.0}% of {:.1} MB",
                p.frames,
                100.0 * p.fraction(),
                p.bytes_total as f64 / 1e6
            );
        }
    })?;
    let input: Vec<String> = a
        .lammps
        .iter()
        .chain(a.mercury.iter())
        .flatten()
        .chain(a.plain.iter())
        .map(|p| p.display().to_string())
        .collect();
    write_foreign_fields(&out, &r, &input.join(" "))?;
    let s = &r.settings;
    eprintln!(
        "coarse-grained {} of {} frames of {what} (t = {} .. {}; w = {}, {} x {} grid over x [{}, {}], z [{}, {}], window [{}, {}], {} blocks) into {}",
        r.frames_used,
        r.frames_read,
        r.span.0,
        r.span.1,
        s.width,
        s.nx,
        s.nz,
        s.domain.lo[0],
        s.domain.hi[0],
        s.domain.lo[2],
        s.domain.hi[2],
        s.window.0,
        s.window.1,
        s.n_blocks,
        out.display()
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
    eprintln!("wrote {}", RunDir::new(&a.dir).metrics().display());
    Ok(())
}
