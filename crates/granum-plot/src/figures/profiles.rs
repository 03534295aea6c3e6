//! Fig. 5: the skew-stress profiles across the cell of selected runs, with
//! their error bands and band edges.

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

use crate::style::rgb;
use crate::{Figure, PlotError, StudyReport};

use super::axes::{build_chart, draw_axes, finite_range, padded, tick_label};
use super::frame::{frame, no_data_figure, Area, Ctx};
use super::legend::{draw_legend, Swatch};
use super::series::{finite_runs, shade};

pub(crate) fn fig5<DB: DrawingBackend>(
    root: &Area<DB>,
    report: &StudyReport,
) -> Result<(), PlotError> {
    let ctx = Ctx::of(root);
    let figure = Figure::Fig5;
    let ok =
        |p: &crate::Profile, i: usize| i < p.y.len() && p.x[i].is_finite() && p.y[i].is_finite();
    let profiles: Vec<&crate::Profile> = report
        .profiles
        .iter()
        .filter(|p| (0..p.x.len()).any(|i| ok(p, i)))
        .collect();
    if profiles.is_empty() {
        return no_data_figure(
            root,
            ctx,
            figure,
            "no skew-stress profiles of A_0.5, B_1 or C_1",
        );
    }
    let err = |p: &crate::Profile, i: usize| {
        p.yerr
            .as_ref()
            .and_then(|e| e.get(i).copied())
            .filter(|e| e.is_finite())
            .map(f64::abs)
    };
    let xr = finite_range(profiles.iter().flat_map(|p| {
        let edges = p.band_edges.map(|(a, b)| [a, b]).unwrap_or([f64::NAN; 2]);
        (0..p.x.len())
            .filter(|&i| ok(p, i))
            .map(|i| p.x[i])
            .chain(edges)
    }))
    .unwrap_or((0.0, 1.0));
    let xr = padded(xr, 0.02);
    let yr = finite_range(profiles.iter().flat_map(|p| {
        (0..p.x.len()).filter(|&i| ok(p, i)).flat_map(|i| {
            let e = err(p, i).unwrap_or(0.0);
            [p.y[i] - e, p.y[i] + e]
        })
    }))
    .unwrap_or((0.0, 1.0));
    let yr = (yr.0.min(0.0), yr.1);
    let yr = padded(yr, 0.06);
    let yr = (
        if yr.0 < 0.0 && yr.0 > -0.07 * (yr.1 - yr.0) {
            0.0
        } else {
            yr.0
        },
        yr.1,
    );

    let (plot, side) = frame(root, ctx, figure.title(), 225.0)?;
    let mut chart = build_chart(&plot, ctx, xr, yr)?;
    draw_axes(&mut chart, ctx, "x / d", "√K₂ / p  [–]", true)?;

    let mut items = Vec::new();
    let mut seen: Vec<char> = Vec::new();
    for p in &profiles {
        let c = p.name.chars().next().unwrap_or('?');
        let repeat = seen.iter().filter(|&&s| s == c).count();
        seen.push(c);
        let base = rgb(c);
        let color = match repeat {
            0 => base,
            k => shade(base, k),
        };
        let n = p.x.len().min(p.y.len());
        for run in finite_runs(n, |i| ok(p, i) && err(p, i).is_some()) {
            let mut poly: Vec<(f64, f64)> = run
                .iter()
                .map(|&i| (p.x[i], p.y[i] + err(p, i).unwrap_or(0.0)))
                .collect();
            poly.extend(
                run.iter()
                    .rev()
                    .map(|&i| (p.x[i], p.y[i] - err(p, i).unwrap_or(0.0))),
            );
            chart.draw_series(std::iter::once(Polygon::new(poly, color.mix(0.2).filled())))?;
        }
        for run in finite_runs(n, |i| ok(p, i)) {
            chart.draw_series(LineSeries::new(
                run.iter().map(|&i| (p.x[i], p.y[i])),
                color.stroke_width(ctx.upx(2.5)),
            ))?;
        }
        if let Some((a, b)) = p.band_edges {
            for xe in [a, b] {
                if xe.is_finite() {
                    chart.draw_series(DashedLineSeries::new(
                        vec![(xe, yr.0), (xe, yr.1)],
                        ctx.px(10.0),
                        ctx.px(7.0),
                        color.stroke_width(ctx.upx(2.0)),
                    ))?;
                }
            }
        }
        items.push((Swatch::Line(color, 2.5), p.name.clone()));
    }
    items.push((
        Swatch::Dashed(RGBColor(90, 90, 90), 2.0),
        "band edges".into(),
    ));
    if profiles.iter().any(|p| p.yerr.is_some()) {
        items.push((Swatch::Band(RGBColor(90, 90, 90)), "± 1 s.e.".into()));
    }
    let y = draw_legend(&side, ctx, ctx.px(16.0), "run", &items)?;
    if let Some((z0, z1)) = report.analysis_window {
        side.draw_text(
            &format!(
                "mean over z/d ∈ [{}, {}]",
                tick_label(z0, 1),
                tick_label(z1, 1)
            ),
            &ctx.font_at(12.5, HPos::Left, VPos::Top),
            (ctx.px(6.0), y),
        )?;
    }
    Ok(())
}
