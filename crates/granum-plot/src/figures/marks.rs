//! Marks drawn in a chart's data coordinates: campaign markers and
//! horizontal or vertical error bars.

use plotters::prelude::*;

use crate::style::{marker_polygon, Marker};
use crate::PlotError;

use super::frame::Chart;

pub(super) fn draw_marker<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    at: (f64, f64),
    marker: Marker,
    r: f64,
    color: RGBColor,
) -> Result<(), PlotError> {
    let edge = BLACK.mix(0.55).stroke_width(1);
    match marker_polygon(marker, r) {
        None => {
            let ri = r.round() as i32;
            chart.draw_series(std::iter::once(Circle::new(at, ri, color.filled())))?;
            chart.draw_series(std::iter::once(Circle::new(at, ri, edge)))?;
        }
        Some(pts) => {
            let mut closed = pts.clone();
            closed.push(pts[0]);
            chart.draw_series(std::iter::once(
                EmptyElement::at(at) + Polygon::new(pts, color.filled()),
            ))?;
            chart.draw_series(std::iter::once(
                EmptyElement::at(at) + PathElement::new(closed, edge),
            ))?;
        }
    }
    Ok(())
}

/// Vertical error bar from y - e to y + e with caps of half-width `cap` px.
pub(super) fn draw_yerr<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    (x, y, e): (f64, f64, f64),
    cap: i32,
    style: ShapeStyle,
) -> Result<(), PlotError> {
    if !(e.is_finite() && e > 0.0) {
        return Ok(());
    }
    chart.draw_series(std::iter::once(PathElement::new(
        vec![(x, y - e), (x, y + e)],
        style,
    )))?;
    chart.draw_series([y - e, y + e].into_iter().map(|yy| {
        EmptyElement::at((x, yy)) + PathElement::new(vec![(-cap, 0), (cap, 0)], style)
    }))?;
    Ok(())
}

/// Horizontal error bar from x - e to x + e with caps of half-height `cap` px.
pub(super) fn draw_xerr<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    (x, y, e): (f64, f64, f64),
    cap: i32,
    style: ShapeStyle,
) -> Result<(), PlotError> {
    if !(e.is_finite() && e > 0.0) {
        return Ok(());
    }
    chart.draw_series(std::iter::once(PathElement::new(
        vec![(x - e, y), (x + e, y)],
        style,
    )))?;
    chart.draw_series([x - e, x + e].into_iter().map(|xx| {
        EmptyElement::at((xx, y)) + PathElement::new(vec![(0, -cap), (0, cap)], style)
    }))?;
    Ok(())
}
