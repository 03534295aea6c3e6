//! Fig. 7: the skew peak against the band width for every point, marker size
//! by the varied resistance, with the fitted curves and their parameters.

use plotters::prelude::*;

use crate::style::{campaign_description, campaign_marker, fmt_param, rgb, Marker};
use crate::{Figure, PlotError, StudyPoint, StudyReport};

use super::axes::{build_chart, draw_axes, finite_range, padded};
use super::frame::{frame, no_data_figure, Area, Ctx};
use super::legend::{draw_legend, skipped_note, Swatch};
use super::marks::{draw_marker, draw_xerr, draw_yerr};
use super::series::{campaigns, finite_runs};

/// Marker radius (px at default scale) for a varied-resistance value:
/// linear from 4 px at 0 to 11 px at 1; values >= 1 (such as 10) are drawn
/// with the largest size.
pub fn fig7_marker_radius(value: f64) -> f64 {
    let t = if value.is_finite() {
        value.clamp(0.0, 1.0)
    } else {
        0.0
    };
    4.0 + 7.0 * t
}

pub(crate) fn fig7<DB: DrawingBackend>(
    root: &Area<DB>,
    report: &StudyReport,
) -> Result<(), PlotError> {
    let ctx = Ctx::of(root);
    let figure = Figure::Fig7;
    let usable: Vec<&StudyPoint> = report
        .points
        .iter()
        .filter(|p| p.s_over_d.is_finite() && p.max_k2p.is_finite())
        .collect();
    if usable.is_empty() {
        let msg = if report.points.is_empty() {
            "no study points".to_string()
        } else {
            "no study point has both S/d and max √K₂/p".to_string()
        };
        return no_data_figure(root, ctx, figure, &msg);
    }
    let fin = |e: f64| if e.is_finite() { e.abs() } else { 0.0 };
    let xr = finite_range(
        usable
            .iter()
            .flat_map(|p| [p.s_over_d - fin(p.s_err), p.s_over_d + fin(p.s_err)]),
    )
    .unwrap_or((0.0, 1.0));
    let yr = finite_range(usable.iter().flat_map(|p| {
        [
            p.max_k2p - fin(p.max_k2p_err),
            p.max_k2p + fin(p.max_k2p_err),
        ]
    }))
    .unwrap_or((0.0, 1.0));
    let (xr, yr) = (padded(xr, 0.08), padded(yr, 0.08));

    let (plot, side) = frame(root, ctx, figure.title(), 225.0)?;
    let mut chart = build_chart(&plot, ctx, xr, yr)?;
    draw_axes(
        &mut chart,
        ctx,
        "shear band width S / d",
        "max √K₂ / p  [–]",
        true,
    )?;

    // Sampled densely and cut where it leaves the axes (plotters would
    // clamp outside points onto the frame instead of clipping them).
    let curve = |f: &dyn Fn(f64) -> f64, s0: f64| -> Vec<Vec<(f64, f64)>> {
        let a = if s0.is_finite() { xr.0.max(s0) } else { xr.0 };
        if a >= xr.1 {
            return Vec::new();
        }
        let n = 800;
        let pts: Vec<(f64, f64)> = (0..=n)
            .map(|k| a + (xr.1 - a) * k as f64 / n as f64)
            .map(|s| (s, f(s)))
            .collect();
        finite_runs(pts.len(), |i| {
            let y = pts[i].1;
            y.is_finite() && y >= yr.0 && y <= yr.1
        })
        .into_iter()
        .filter(|run| run.len() >= 2)
        .map(|run| run.into_iter().map(|i| pts[i]).collect())
        .collect()
    };
    let mut fit_items = Vec::new();
    if let Some(fit) = &report.log_fit {
        for pts in curve(&|s| fit.eval(s), fit.s0) {
            chart.draw_series(DashedLineSeries::new(
                pts,
                ctx.px(10.0),
                ctx.px(6.0),
                RGBColor(100, 100, 100).stroke_width(ctx.upx(2.0)),
            ))?;
        }
        fit_items.push((
            Swatch::Dashed(RGBColor(100, 100, 100), 2.0),
            "a + b ln(S/d − S₀/d)".to_string(),
        ));
    }
    if let Some(fit) = &report.master_fit {
        for pts in curve(&|s| fit.eval(s), fit.s0) {
            chart.draw_series(LineSeries::new(pts, BLACK.stroke_width(ctx.upx(2.0))))?;
        }
        fit_items.insert(
            0,
            (Swatch::Line(BLACK, 2.0), "α (S/d − S₀/d)^β + ζ".to_string()),
        );
    }

    let mut order: Vec<&StudyPoint> = usable.clone();
    order.sort_by(|a, b| fig7_marker_radius(b.value).total_cmp(&fig7_marker_radius(a.value)));
    for p in &order {
        let color = rgb(p.campaign);
        let style = color.mix(0.6).stroke_width(ctx.upx(1.2));
        draw_xerr(
            &mut chart,
            (p.s_over_d, p.max_k2p, p.s_err),
            ctx.px(3.0),
            style,
        )?;
        draw_yerr(
            &mut chart,
            (p.s_over_d, p.max_k2p, p.max_k2p_err),
            ctx.px(3.0),
            style,
        )?;
    }
    for p in &order {
        draw_marker(
            &mut chart,
            (p.s_over_d, p.max_k2p),
            campaign_marker(p.campaign),
            ctx.s * fig7_marker_radius(p.value),
            rgb(p.campaign),
        )?;
    }

    let all: Vec<StudyPoint> = usable.iter().map(|p| (*p).clone()).collect();
    let camp_items: Vec<(Swatch, String)> = campaigns(&all)
        .into_iter()
        .map(|c| {
            (
                Swatch::Dot(rgb(c), campaign_marker(c), 6.0),
                format!("{c}: {}", campaign_description(c)),
            )
        })
        .collect();
    let grey = RGBColor(150, 150, 150);
    let size_items: Vec<(Swatch, String)> = [(0.0, "0"), (0.5, "0.5"), (1.0, "≥ 1")]
        .into_iter()
        .map(|(v, l)| {
            (
                Swatch::Dot(grey, Marker::Circle, fig7_marker_radius(v)),
                l.to_string(),
            )
        })
        .collect();
    let mut y = draw_legend(&side, ctx, ctx.px(16.0), "campaign", &camp_items)?;
    y = draw_legend(&side, ctx, y, "varied resistance", &size_items)?;
    if !fit_items.is_empty() {
        y = draw_legend(&side, ctx, y, "fits", &fit_items)?;
    }
    let mut params = Vec::new();
    if let Some(f) = &report.master_fit {
        params.push(format!("α = {}", fmt_param(f.alpha, f.alpha_err)));
        params.push(format!("β = {}", fmt_param(f.beta, f.beta_err)));
        params.push(format!("ζ = {}", fmt_param(f.zeta, f.zeta_err)));
        params.push(format!("S₀/d = {}", fmt_param(f.s0, f.s0_err)));
    }
    if let Some(f) = &report.log_fit {
        params.push(format!("a = {}", fmt_param(f.a, f.a_err)));
        params.push(format!("b = {}", fmt_param(f.b, f.b_err)));
    }
    if !params.is_empty() {
        let rows: Vec<(Swatch, String)> = params.into_iter().map(|t| (Swatch::Text, t)).collect();
        y = draw_legend(&side, ctx, y, "", &rows)?;
    }
    skipped_note(&side, ctx, y, report.points.len() - usable.len())?;
    Ok(())
}
