//! Fig. 3: the map of the normalised strain rate of one run, with the band
//! contour, the z window and a colour bar.

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

use crate::style::decimals_for;
use crate::{join_segments, marching_squares, Figure, PlotError, StudyReport, BAND_THRESHOLD};

use super::axes::{build_chart, draw_axes, finite_range, tick_label};
use super::frame::{frame, no_data_figure, Area, Ctx};
use super::legend::{draw_legend, Swatch, NAN_GREY};

pub(crate) fn fig3<DB: DrawingBackend>(
    root: &Area<DB>,
    report: &StudyReport,
) -> Result<(), PlotError> {
    let ctx = Ctx::of(root);
    let figure = Figure::Fig3;
    let Some(map) = report.strain_rate_map.as_ref() else {
        return no_data_figure(
            root,
            ctx,
            figure,
            "no strain-rate map of the reference point",
        );
    };
    let (nx, nz) = (map.x.len(), map.z.len());
    if nx < 2 || nz < 2 || map.values.len() != nx * nz {
        let msg = format!(
            "map of {} values does not fit a {} x {} grid",
            map.values.len(),
            nx,
            nz
        );
        return no_data_figure(root, ctx, figure, &msg);
    }
    let Some((vmin, vmax)) = finite_range(map.values.iter().copied()) else {
        return no_data_figure(root, ctx, figure, "the map has no finite values");
    };
    let (xs, zs) = (&map.x, &map.z);
    let increasing =
        |c: &[f64]| c.iter().all(|v| v.is_finite()) && c.windows(2).all(|w| w[1] > w[0]);
    if !increasing(xs) || !increasing(zs) {
        return no_data_figure(
            root,
            ctx,
            figure,
            "the map grid is not finite and increasing",
        );
    }
    let (lo, hi) = (vmin.min(0.0), vmax.max(1.0));

    // The reference point goes by several names (A_0.5 = B_0 = C_0 = F_0);
    // any other run is named in the title instead of the reference parameters.
    let title = figure.title_for(report);
    let (plot, side) = frame(root, ctx, &title, 190.0)?;
    let ex = cell_edges(xs);
    let ez = cell_edges(zs);
    let mut chart = build_chart(&plot, ctx, (ex[0], ex[nx]), (ez[0], ez[nz]))?;
    draw_axes(&mut chart, ctx, "x / d", "z / d", false)?;

    chart.draw_series((0..nz).flat_map(|iz| {
        let (ex, ez) = (&ex, &ez);
        (0..nx).map(move |ix| {
            let v = map.values[iz * nx + ix];
            let c = if v.is_finite() {
                ViridisRGB::get_color_normalized(v, lo, hi)
            } else {
                NAN_GREY
            };
            Rectangle::new([(ex[ix], ez[iz]), (ex[ix + 1], ez[iz + 1])], c.filled())
        })
    }))?;

    if let Some((z0, z1)) = report.analysis_window {
        for zw in [z0, z1] {
            if zw.is_finite() {
                chart.draw_series(DashedLineSeries::new(
                    vec![(ex[0], zw), (ex[nx], zw)],
                    ctx.px(10.0),
                    ctx.px(7.0),
                    WHITE.stroke_width(ctx.upx(2.0)),
                ))?;
            }
        }
    }

    let lines = join_segments(&marching_squares(xs, zs, &map.values, BAND_THRESHOLD));
    for (color, width) in [(BLACK, 5.0), (WHITE, 2.5)] {
        chart.draw_series(
            lines
                .iter()
                .map(|l| PathElement::new(l.clone(), color.stroke_width(ctx.upx(width)))),
        )?;
    }

    // Colour bar.
    let (_, side_h) = side.dim_in_pixel();
    let bar_h = (side_h as f64 * 0.62) as i32;
    let (bar_area, legend_area) = side.split_vertically(bar_h);
    let mut bar = ChartBuilder::on(&bar_area)
        .margin_top(ctx.px(12.0))
        .margin_bottom(ctx.px(4.0))
        .margin_right(ctx.px(70.0))
        .y_label_area_size(ctx.px(92.0))
        .build_cartesian_2d(0.0..1.0, lo..hi)?;
    let yd = decimals_for((hi - lo) / 6.0);
    let yf = move |v: &f64| tick_label(*v, yd);
    let unit = if map.unit.is_empty() {
        String::new()
    } else {
        format!("  [{}]", map.unit)
    };
    let desc = format!("{}{}", map.label, unit);
    bar.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_labels(6)
        .y_label_formatter(&yf)
        .y_desc(desc)
        .label_style(ctx.font(13.5))
        .axis_desc_style(ctx.font(15.0))
        .set_all_tick_mark_size(ctx.px(4.0))
        .draw()?;
    let steps = 200;
    bar.draw_series((0..steps).map(|k| {
        let a = lo + (hi - lo) * k as f64 / steps as f64;
        let b = lo + (hi - lo) * (k + 1) as f64 / steps as f64;
        let c = ViridisRGB::get_color_normalized(0.5 * (a + b), lo, hi);
        Rectangle::new([(0.0, a), (1.0, b)], c.filled())
    }))?;
    bar.draw_series(std::iter::once(Rectangle::new(
        [(0.0, lo), (1.0, hi)],
        BLACK.stroke_width(1),
    )))?;
    for (color, width) in [(BLACK, 5.0), (WHITE, 2.5)] {
        bar.draw_series(std::iter::once(PathElement::new(
            vec![(0.0, BAND_THRESHOLD), (1.0, BAND_THRESHOLD)],
            color.stroke_width(ctx.upx(width)),
        )))?;
    }

    let mut items = vec![(Swatch::Contour, format!("ĝ = {BAND_THRESHOLD} contour"))];
    if report.analysis_window.is_some() {
        items.push((Swatch::WhiteDashed, "z window".into()));
    }
    if map.values.iter().any(|v| !v.is_finite()) {
        items.push((Swatch::Patch(NAN_GREY), "no data".into()));
    }
    let mut y = draw_legend(&legend_area, ctx, ctx.px(14.0), "", &items)?;
    if let Some((z0, z1)) = report.analysis_window {
        legend_area.draw_text(
            &format!("z/d ∈ [{}, {}]", tick_label(z0, 1), tick_label(z1, 1)),
            &ctx.font_at(12.5, HPos::Left, VPos::Top),
            (ctx.px(6.0), y),
        )?;
        y += ctx.px(20.0);
    }
    if !map.name.is_empty() {
        legend_area.draw_text(
            &format!("run {}", map.name),
            &ctx.font_at(12.5, HPos::Left, VPos::Top),
            (ctx.px(6.0), y),
        )?;
    }
    Ok(())
}

/// Cell boundaries around grid centres (midpoints; half a spacing outside).
fn cell_edges(c: &[f64]) -> Vec<f64> {
    let n = c.len();
    let mut e = Vec::with_capacity(n + 1);
    e.push(c[0] - 0.5 * (c[1] - c[0]));
    for i in 0..n - 1 {
        e.push(0.5 * (c[i] + c[i + 1]));
    }
    e.push(c[n - 1] + 0.5 * (c[n - 1] - c[n - 2]));
    e
}
