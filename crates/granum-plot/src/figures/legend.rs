//! The legend in the side panel: its swatches, the rows drawn from them, and
//! the note on points left out for lack of data.

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

use crate::style::{marker_polygon, Marker};
use crate::PlotError;

use super::frame::{Area, Ctx};

pub(super) enum Swatch {
    /// Line with a marker in the middle (a campaign curve).
    Curve(RGBColor, Marker),
    /// A marker of the given radius in px at default scale.
    Dot(RGBColor, Marker, f64),
    /// Solid line of a width.
    Line(RGBColor, f64),
    /// Dashed line of a width.
    Dashed(RGBColor, f64),
    /// A translucent band.
    Band(RGBColor),
    /// An opaque patch.
    Patch(RGBColor),
    /// The Fig. 3 contour style (white core, black rim) on a dark patch.
    Contour,
    /// A white dashed line on a dark patch (Fig. 3 window).
    WhiteDashed,
    /// Text only (e.g. fit parameters).
    Text,
    /// An open circle (secondary measure).
    Ring(RGBColor),
    /// A small filled dot (secondary measure).
    SmallDot(RGBColor),
}

/// Colour of map cells without data.
pub(super) const NAN_GREY: RGBColor = RGBColor(200, 200, 200);

/// The darkest viridis colour: the background of swatches of white lines.
const DARK_PATCH: RGBColor = RGBColor(68, 1, 84);

fn dashed_h<DB: DrawingBackend>(
    side: &Area<DB>,
    (xa, xb, y): (i32, i32, i32),
    dash: i32,
    gap: i32,
    style: ShapeStyle,
) -> Result<(), PlotError> {
    let mut x = xa;
    while x < xb {
        let x1 = (x + dash).min(xb);
        side.draw(&PathElement::new(vec![(x, y), (x1, y)], style))?;
        x = x1 + gap;
    }
    Ok(())
}

/// Draws legend rows into the side panel from pixel row `y`; returns the row
/// after the last one.
pub(super) fn draw_legend<DB: DrawingBackend>(
    side: &Area<DB>,
    ctx: Ctx,
    mut y: i32,
    heading: &str,
    items: &[(Swatch, String)],
) -> Result<i32, PlotError> {
    let x0 = ctx.px(6.0);
    let sw = ctx.px(34.0);
    let xt = x0 + sw + ctx.px(8.0);
    if !heading.is_empty() {
        side.draw_text(heading, &ctx.font_at(14.5, HPos::Left, VPos::Top), (x0, y))?;
        y += ctx.px(26.0);
    }
    for (swatch, label) in items {
        let row = match swatch {
            Swatch::Dot(_, _, r) => ctx.px((2.0 * r + 6.0).max(24.0)),
            Swatch::Text => ctx.px(20.0),
            _ => ctx.px(24.0),
        };
        let cy = y + row / 2;
        let cx = x0 + sw / 2;
        match swatch {
            Swatch::Curve(c, m) => {
                side.draw(&PathElement::new(
                    vec![(x0, cy), (x0 + sw, cy)],
                    c.stroke_width(ctx.upx(2.0)),
                ))?;
                legend_marker(side, (cx, cy), *m, ctx.s * 5.5, *c)?;
            }
            Swatch::Dot(c, m, r) => legend_marker(side, (cx, cy), *m, ctx.s * r, *c)?,
            Swatch::Line(c, w) => side.draw(&PathElement::new(
                vec![(x0, cy), (x0 + sw, cy)],
                c.stroke_width(ctx.upx(*w)),
            ))?,
            Swatch::Dashed(c, w) => dashed_h(
                side,
                (x0, x0 + sw, cy),
                ctx.px(7.0),
                ctx.px(5.0),
                c.stroke_width(ctx.upx(*w)),
            )?,
            Swatch::Patch(c) => side.draw(&Rectangle::new(
                [(x0, cy - ctx.px(7.0)), (x0 + sw, cy + ctx.px(7.0))],
                c.filled(),
            ))?,
            Swatch::Contour | Swatch::WhiteDashed => {
                side.draw(&Rectangle::new(
                    [(x0, cy - ctx.px(8.0)), (x0 + sw, cy + ctx.px(8.0))],
                    DARK_PATCH.filled(),
                ))?;
                let (xa, xb) = (x0 + ctx.px(3.0), x0 + sw - ctx.px(3.0));
                if matches!(swatch, Swatch::Contour) {
                    for (color, width) in [(BLACK, 5.0), (WHITE, 2.5)] {
                        side.draw(&PathElement::new(
                            vec![(xa, cy), (xb, cy)],
                            color.stroke_width(ctx.upx(width)),
                        ))?;
                    }
                } else {
                    dashed_h(
                        side,
                        (xa, xb, cy),
                        ctx.px(7.0),
                        ctx.px(4.0),
                        WHITE.stroke_width(ctx.upx(2.0)),
                    )?;
                }
            }
            Swatch::Band(c) => side.draw(&Rectangle::new(
                [(x0, cy - ctx.px(7.0)), (x0 + sw, cy + ctx.px(7.0))],
                c.mix(0.25).filled(),
            ))?,
            Swatch::Text => {}
            Swatch::Ring(c) => side.draw(&Circle::new(
                (cx, cy),
                ctx.px(7.0),
                c.stroke_width(ctx.upx(1.5)),
            ))?,
            Swatch::SmallDot(c) => side.draw(&Circle::new((cx, cy), ctx.px(2.5), c.filled()))?,
        }
        let (tx, size) = match swatch {
            Swatch::Text => (x0, 12.5),
            _ => (xt, 13.5),
        };
        side.draw_text(
            label,
            &ctx.font_at(size, HPos::Left, VPos::Center),
            (tx, cy),
        )?;
        y += row;
    }
    Ok(y + ctx.px(10.0))
}

fn legend_marker<DB: DrawingBackend>(
    side: &Area<DB>,
    at: (i32, i32),
    marker: Marker,
    r: f64,
    color: RGBColor,
) -> Result<(), PlotError> {
    let edge = BLACK.mix(0.55).stroke_width(1);
    match marker_polygon(marker, r) {
        None => {
            let ri = r.round() as i32;
            side.draw(&Circle::new(at, ri, color.filled()))?;
            side.draw(&Circle::new(at, ri, edge))?;
        }
        Some(pts) => {
            let abs: Vec<(i32, i32)> = pts.iter().map(|p| (p.0 + at.0, p.1 + at.1)).collect();
            let mut closed = abs.clone();
            closed.push(abs[0]);
            side.draw(&Polygon::new(abs, color.filled()))?;
            side.draw(&PathElement::new(closed, edge))?;
        }
    }
    Ok(())
}

/// "n points without data" under a legend, when some points were skipped.
pub(super) fn skipped_note<DB: DrawingBackend>(
    side: &Area<DB>,
    ctx: Ctx,
    y: i32,
    skipped: usize,
) -> Result<i32, PlotError> {
    if skipped == 0 {
        return Ok(y);
    }
    let s = if skipped == 1 { "" } else { "s" };
    side.draw_text(
        &format!("{skipped} point{s} without data"),
        &ctx.font_at(12.5, HPos::Left, VPos::Top)
            .color(&RGBColor(110, 110, 110)),
        (ctx.px(6.0), y),
    )?;
    Ok(y + ctx.px(22.0))
}
