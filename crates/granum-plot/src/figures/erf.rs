//! The band as the split-bottom literature measures it: every window row's
//! velocity profile V_y/v against (x − x_c)/W from its own erf fit, beside
//! the universal profile erf(u).

use plotters::prelude::*;

use crate::style::{rgb, Marker};
use crate::{Figure, PlotError, StudyReport};

use super::axes::{build_chart, draw_axes};
use super::frame::{frame, no_data_figure, Ctx};
use super::legend::{draw_legend, Swatch};
use super::series::shade;

pub(crate) fn erf_collapse<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    report: &StudyReport,
) -> Result<(), PlotError> {
    let ctx = Ctx::of(root);
    let figure = Figure::ErfCollapse;
    let runs: Vec<&crate::ErfCollapse> = report
        .erf_collapse
        .iter()
        .filter(|r| {
            r.u.iter()
                .zip(&r.y)
                .any(|(u, y)| u.is_finite() && y.is_finite())
        })
        .collect();
    if runs.is_empty() {
        return no_data_figure(
            root,
            ctx,
            figure,
            "no run with erf fits of its velocity rows",
        );
    }
    let (xr, yr) = ((-4.0, 4.0), (-1.25, 1.25));
    let (plot, side) = frame(root, ctx, figure.title(), 225.0)?;
    let mut chart = build_chart(&plot, ctx, xr, yr)?;
    draw_axes(&mut chart, ctx, "(x − x_c) / W", "V_y / v  [–]", true)?;
    let mut items = Vec::new();
    let mut seen: Vec<char> = Vec::new();
    for r in &runs {
        let c = r.name.chars().next().unwrap_or('?');
        let repeat = seen.iter().filter(|&&s| s == c).count();
        seen.push(c);
        let color = match repeat {
            0 => rgb(c),
            k => shade(rgb(c), k),
        };
        chart.draw_series(
            r.u.iter()
                .zip(&r.y)
                .filter(|(u, y)| u.is_finite() && y.is_finite() && u.abs() <= 4.0)
                .map(|(&u, &y)| Circle::new((u, y), ctx.px(2.2), color.mix(0.55).filled())),
        )?;
        items.push((
            Swatch::Dot(color, Marker::Circle, 3.0),
            format!("{} ({} rows)", short_bed_name(&r.name), r.rows),
        ));
    }
    let n = 400;
    chart.draw_series(LineSeries::new(
        (0..=n).map(|k| {
            let u = xr.0 + (xr.1 - xr.0) * k as f64 / n as f64;
            (u, libm::erf(u))
        }),
        RGBColor(30, 30, 30).stroke_width(ctx.upx(2.5)),
    ))?;
    items.push((Swatch::Line(RGBColor(30, 30, 30), 2.5), "erf(u)".into()));
    draw_legend(&side, ctx, ctx.px(16.0), "run", &items)?;
    Ok(())
}

/// A bed's name short enough for the legend: "B_1 (replica 2)" as
/// "B_1, bed 2"; other names as they are.
fn short_bed_name(name: &str) -> String {
    match name.split_once(" (replica ") {
        Some((point, rest)) => format!("{point}, bed {}", rest.trim_end_matches(')')),
        None => name.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::short_bed_name;

    #[test]
    fn bed_names_shortened_for_the_legend() {
        assert_eq!(short_bed_name("B_1 (replica 2)"), "B_1, bed 2");
        assert_eq!(
            short_bed_name("A_0.5 = B_0 (replica 3)"),
            "A_0.5 = B_0, bed 3"
        );
        assert_eq!(short_bed_name("C_1"), "C_1");
    }
}
