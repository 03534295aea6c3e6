//! The band-wander figure: band centre and block width against shear time,
//! one line per run, with the start of each averaging window.

use plotters::prelude::*;

use crate::style::rgb;
use crate::{Figure, PlotError, StudyReport};

use super::axes::{build_chart, draw_axes, finite_range, padded};
use super::frame::{frame, no_data_figure, Area, Ctx};
use super::legend::{draw_legend, Swatch};
use super::series::{finite_runs, shade};

pub(crate) fn band_time<DB: DrawingBackend>(
    root: &Area<DB>,
    report: &StudyReport,
) -> Result<(), PlotError> {
    let ctx = Ctx::of(root);
    let figure = Figure::BandTime;
    let series: Vec<&crate::BandSeries> = report
        .band_series
        .iter()
        .filter(|s| {
            s.t.iter()
                .zip(&s.centre)
                .any(|(t, c)| t.is_finite() && c.is_finite())
        })
        .collect();
    if series.is_empty() {
        return no_data_figure(root, ctx, figure, "no block-level band data");
    }
    let (plot, side) = frame(root, ctx, figure.title(), 225.0)?;
    let (top, bottom) = {
        let (_, h) = plot.dim_in_pixel();
        plot.split_vertically(h as i32 / 2)
    };
    let tr = padded(
        finite_range(series.iter().flat_map(|s| s.t.iter().copied())).unwrap_or((0.0, 1.0)),
        0.03,
    );
    let mut items = Vec::new();
    let mut seen: Vec<char> = Vec::new();
    let colors: Vec<RGBColor> = series
        .iter()
        .map(|s| {
            let c = s.name.chars().next().unwrap_or('?');
            let k = seen.iter().filter(|&&x| x == c).count();
            seen.push(c);
            if k == 0 {
                rgb(c)
            } else {
                shade(rgb(c), k)
            }
        })
        .collect();
    for (panel, values, y_desc) in [
        (&top, 0usize, "band centre x / d"),
        (&bottom, 1usize, "block S / d"),
    ] {
        let get = |s: &crate::BandSeries| -> Vec<f64> {
            if values == 0 {
                s.centre.clone()
            } else {
                s.width.clone()
            }
        };
        let yr = padded(
            finite_range(series.iter().flat_map(|s| get(s))).unwrap_or((0.0, 1.0)),
            0.08,
        );
        let mut chart = build_chart(panel, ctx, tr, yr)?;
        draw_axes(&mut chart, ctx, "shear time t / √(d/g)", y_desc, true)?;
        for (s, &color) in series.iter().zip(&colors) {
            let v = get(s);
            let n = s.t.len().min(v.len());
            for run in finite_runs(n, |i| s.t[i].is_finite() && v[i].is_finite()) {
                chart.draw_series(LineSeries::new(
                    run.iter().map(|&i| (s.t[i], v[i])),
                    color.stroke_width(ctx.upx(2.0)),
                ))?;
                for &i in &run {
                    chart.draw_series(std::iter::once(Circle::new(
                        (s.t[i], v[i]),
                        ctx.px(3.0),
                        color.filled(),
                    )))?;
                }
            }
            if s.window_start.is_finite() {
                chart.draw_series(DashedLineSeries::new(
                    vec![(s.window_start, yr.0), (s.window_start, yr.1)],
                    ctx.px(8.0),
                    ctx.px(6.0),
                    color.mix(0.7).stroke_width(ctx.upx(1.5)),
                ))?;
            }
        }
    }
    for (s, &color) in series.iter().zip(&colors) {
        items.push((Swatch::Line(color, 2.0), s.name.clone()));
    }
    items.push((
        Swatch::Dashed(RGBColor(90, 90, 90), 1.5),
        "window start".into(),
    ));
    draw_legend(&side, ctx, ctx.px(16.0), "run", &items)?;
    Ok(())
}
