//! The frame every figure shares: the drawing area types, the scale of a
//! figure relative to the default size, the title with the side panel, and
//! the "no data" placeholders.

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

use crate::style::{text, text_at};
use crate::{Figure, PlotError};

pub(super) type Area<DB> = DrawingArea<DB, Shift>;
pub(super) type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Scale of one figure relative to the default size.
#[derive(Clone, Copy)]
pub(super) struct Ctx {
    pub(super) s: f64,
}

impl Ctx {
    pub(super) fn of<DB: DrawingBackend>(root: &Area<DB>) -> Ctx {
        let (w, h) = root.dim_in_pixel();
        Ctx {
            s: (w as f64 / 1000.0).min(h as f64 / 750.0).max(0.25),
        }
    }
    pub(super) fn px(&self, v: f64) -> i32 {
        (v * self.s).round().max(1.0) as i32
    }
    pub(super) fn upx(&self, v: f64) -> u32 {
        self.px(v) as u32
    }
    /// A text style whose glyphs are about `size` px tall at default scale
    /// (plotters renders a font of size f at f / 1.24 px).
    pub(super) fn font(&self, size: f64) -> TextStyle<'static> {
        text((1.24 * size * self.s).max(8.0))
    }
    pub(super) fn font_at(&self, size: f64, h: HPos, v: VPos) -> TextStyle<'static> {
        text_at((1.24 * size * self.s).max(8.0), h, v)
    }
}

/// White background, title; returns (plot area, side panel).
pub(super) fn frame<DB: DrawingBackend>(
    root: &Area<DB>,
    ctx: Ctx,
    title: &str,
    side_width: f64,
) -> Result<(Area<DB>, Area<DB>), PlotError> {
    root.fill(&WHITE)?;
    let body = root
        .margin(ctx.px(8.0), 0, 0, 0)
        .titled(title, ctx.font(21.0))?;
    let (w, _) = body.dim_in_pixel();
    let side = ctx.px(side_width).min(w as i32 / 2);
    Ok(body.split_horizontally(w as i32 - side))
}

/// Draws the "no data" placeholder into `area`.
fn no_data<DB: DrawingBackend>(area: &Area<DB>, ctx: Ctx, message: &str) -> Result<(), PlotError> {
    let (w, h) = area.dim_in_pixel();
    let m = ctx.px(30.0);
    area.draw(&Rectangle::new(
        [(m, m), (w as i32 - m, h as i32 - m)],
        RGBColor(150, 150, 150).stroke_width(ctx.upx(2.0)),
    ))?;
    let grey = RGBColor(110, 110, 110);
    area.draw_text(
        "No data",
        &ctx.font_at(30.0, HPos::Center, VPos::Bottom).color(&grey),
        (w as i32 / 2, h as i32 / 2 - ctx.px(6.0)),
    )?;
    area.draw_text(
        message,
        &ctx.font_at(16.0, HPos::Center, VPos::Top).color(&grey),
        (w as i32 / 2, h as i32 / 2 + ctx.px(6.0)),
    )?;
    Ok(())
}

/// A whole-figure placeholder: title plus "no data" message.
pub(super) fn no_data_figure<DB: DrawingBackend>(
    root: &Area<DB>,
    ctx: Ctx,
    figure: Figure,
    message: &str,
) -> Result<(), PlotError> {
    root.fill(&WHITE)?;
    let body = root
        .margin(ctx.px(8.0), 0, 0, 0)
        .titled(figure.title(), ctx.font(21.0))?;
    no_data(&body, ctx, message)?;
    Ok(())
}
