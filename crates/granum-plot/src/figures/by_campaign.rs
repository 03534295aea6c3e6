//! Figs. 4 and 6: a measure (band width or interior skew peak) against the
//! varied resistance, one curve per campaign, with the centre-aligned and
//! block-mean values beside it.

use plotters::prelude::*;

use crate::style::{campaign_description, campaign_marker, rgb};
use crate::{Figure, PlotError, StudyPoint, StudyReport};

use super::axes::{build_chart, draw_axes, finite_range, padded};
use super::frame::{frame, no_data_figure, Area, Ctx};
use super::legend::{draw_legend, skipped_note, Swatch};
use super::marks::{draw_marker, draw_yerr};
use super::series::campaigns;

const X_DESC_VALUE: &str = "varied resistance: A μₛ, B/D/F μᵣ, C/E μₜ  [–]";

fn campaign_figure<DB: DrawingBackend>(
    root: &Area<DB>,
    report: &StudyReport,
    figure: Figure,
    y_desc: &str,
    get: impl Fn(&StudyPoint) -> (f64, f64),
    alt: impl Fn(&StudyPoint) -> (f64, f64),
) -> Result<(), PlotError> {
    let ctx = Ctx::of(root);
    let usable: Vec<&StudyPoint> = report
        .points
        .iter()
        .filter(|p| p.value.is_finite() && get(p).0.is_finite())
        .collect();
    if usable.is_empty() {
        let msg = if report.points.is_empty() {
            "no study points".to_string()
        } else {
            format!(
                "none of the {} study points has a finite value",
                report.points.len()
            )
        };
        return no_data_figure(root, ctx, figure, &msg);
    }
    let xr = padded(
        finite_range(usable.iter().map(|p| p.value)).unwrap_or((0.0, 1.0)),
        0.05,
    );
    let yr = finite_range(usable.iter().flat_map(|p| {
        let (y, e) = get(p);
        let e = if e.is_finite() { e.abs() } else { 0.0 };
        [y - e, y + e]
    }))
    .unwrap_or((0.0, 1.0));
    let yr = finite_range([yr.0, yr.1].into_iter().chain(usable.iter().flat_map(|p| {
        let (a, b) = alt(p);
        [a, b]
    })))
    .unwrap_or(yr);
    let yr = padded(yr, 0.08);

    let (plot, side) = frame(root, ctx, figure.title(), 225.0)?;
    let mut chart = build_chart(&plot, ctx, xr, yr)?;
    draw_axes(&mut chart, ctx, X_DESC_VALUE, y_desc, true)?;

    let all: Vec<StudyPoint> = usable.iter().map(|p| (*p).clone()).collect();
    let mut items = Vec::new();
    for c in campaigns(&all) {
        let color = rgb(c);
        let mut pts: Vec<&StudyPoint> =
            usable.iter().copied().filter(|p| p.campaign == c).collect();
        pts.sort_by(|a, b| a.value.total_cmp(&b.value));
        chart.draw_series(LineSeries::new(
            pts.iter().map(|p| (p.value, get(p).0)),
            color.stroke_width(ctx.upx(2.0)),
        ))?;
        for p in &pts {
            let (y, e) = get(p);
            draw_yerr(
                &mut chart,
                (p.value, y, e),
                ctx.px(5.0),
                color.stroke_width(ctx.upx(1.5)),
            )?;
        }
        for p in &pts {
            draw_marker(
                &mut chart,
                (p.value, get(p).0),
                campaign_marker(c),
                ctx.s * 5.5,
                color,
            )?;
            let (aligned, block_mean) = alt(p);
            if aligned.is_finite() {
                chart.draw_series(std::iter::once(Circle::new(
                    (p.value, aligned),
                    ctx.px(7.0),
                    color.stroke_width(ctx.upx(1.5)),
                )))?;
            }
            if block_mean.is_finite() {
                chart.draw_series(std::iter::once(Circle::new(
                    (p.value, block_mean),
                    ctx.px(2.5),
                    color.filled(),
                )))?;
            }
        }
        items.push((
            Swatch::Curve(color, campaign_marker(c)),
            format!("{c}: {}", campaign_description(c)),
        ));
    }
    if usable
        .iter()
        .any(|p| alt(p).0.is_finite() || alt(p).1.is_finite())
    {
        items.push((Swatch::Ring(RGBColor(90, 90, 90)), "centre-aligned".into()));
        items.push((
            Swatch::SmallDot(RGBColor(90, 90, 90)),
            "mean of blocks".into(),
        ));
    }
    let y = draw_legend(&side, ctx, ctx.px(16.0), "campaign", &items)?;
    skipped_note(&side, ctx, y, report.points.len() - usable.len())?;
    Ok(())
}

pub(crate) fn fig4<DB: DrawingBackend>(
    root: &Area<DB>,
    report: &StudyReport,
) -> Result<(), PlotError> {
    campaign_figure(
        root,
        report,
        Figure::Fig4,
        "shear band width S / d",
        |p| (p.s_over_d, p.s_err),
        |p| (p.alt.s_aligned, p.alt.s_blocks_mean),
    )
}

pub(crate) fn fig6<DB: DrawingBackend>(
    root: &Area<DB>,
    report: &StudyReport,
) -> Result<(), PlotError> {
    campaign_figure(
        root,
        report,
        Figure::Fig6,
        "interior peak √K₂ / p  [–]",
        |p| (p.max_k2p, p.max_k2p_err),
        |p| (p.alt.peak_aligned, p.alt.peak_blocks_mean),
    )
}
