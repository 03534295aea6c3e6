//! Axis ranges, tick labels, the axes with their mesh, and the chart a figure
//! draws into.

use plotters::prelude::*;

use crate::style::decimals_for;
use crate::PlotError;

use super::frame::{Area, Chart, Ctx};

/// (min, max) over the finite values; None when there are none.
pub(super) fn finite_range(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// Widens (lo, hi) by `frac` of its span on both sides; a degenerate range
/// becomes a small one around its value.
pub(super) fn padded((lo, hi): (f64, f64), frac: f64) -> (f64, f64) {
    let span = hi - lo;
    let out = if span > 1e-12 * lo.abs().max(hi.abs()).max(1e-300) {
        (lo - frac * span, hi + frac * span)
    } else {
        let h = if lo == 0.0 { 0.5 } else { 0.1 * lo.abs() };
        (lo - h, hi + h)
    };
    if out.0.is_finite() && out.1.is_finite() && out.1 > out.0 {
        out
    } else {
        (lo, hi)
    }
}

pub(super) fn tick_label(v: f64, decimals: usize) -> String {
    let half_ulp = 0.5 * 10f64.powi(-(decimals as i32));
    let v = if v.abs() < half_ulp { 0.0 } else { v };
    format!("{v:.decimals$}")
}

pub(super) fn draw_axes<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    ctx: Ctx,
    x_desc: &str,
    y_desc: &str,
    grid: bool,
) -> Result<(), PlotError> {
    let (xr, yr) = (chart.x_range(), chart.y_range());
    let xd = decimals_for((xr.end - xr.start) / 10.0);
    let yd = decimals_for((yr.end - yr.start) / 8.0);
    let xf = move |v: &f64| tick_label(*v, xd);
    let yf = move |v: &f64| tick_label(*v, yd);
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(x_desc)
        .y_desc(y_desc)
        .x_labels(10)
        .y_labels(8)
        .x_label_formatter(&xf)
        .y_label_formatter(&yf)
        .label_style(ctx.font(14.5))
        .axis_desc_style(ctx.font(17.0))
        .axis_style(BLACK.stroke_width(1))
        .bold_line_style(BLACK.mix(0.12))
        .light_line_style(BLACK.mix(0.035))
        .max_light_lines(2)
        .set_all_tick_mark_size(ctx.px(5.0));
    if !grid {
        mesh.disable_mesh();
    }
    mesh.draw()?;
    Ok(())
}

pub(super) fn build_chart<'a, DB: DrawingBackend>(
    area: &'a Area<DB>,
    ctx: Ctx,
    x: (f64, f64),
    y: (f64, f64),
) -> Result<Chart<'a, DB>, PlotError> {
    Ok(ChartBuilder::on(area)
        .margin_top(ctx.px(12.0))
        .margin_right(ctx.px(18.0))
        .margin_left(ctx.px(10.0))
        .margin_bottom(ctx.px(10.0))
        .x_label_area_size(ctx.px(62.0))
        .y_label_area_size(ctx.px(78.0))
        .build_cartesian_2d(x.0..x.1, y.0..y.1)?)
}
