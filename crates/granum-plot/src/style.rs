//! Font, campaign palette and text helpers shared by all figures.

use std::sync::OnceLock;

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::FontStyle;

use crate::PlotError;

/// The font family name every figure uses; the bundled DejaVu Sans is
/// registered under it.
pub const FONT_FAMILY: &str = "sans-serif";

/// DejaVu Sans (Debian fonts-dejavu-core; Bitstream Vera licence permits
/// redistribution), shipped inside the binary so no system font is needed.
static FONT_BYTES: &[u8] = include_bytes!("../assets/fonts/DejaVuSans.ttf");

/// Registers the bundled font under [`FONT_FAMILY`] (normal, bold, italic and
/// oblique all map to it). Idempotent and thread safe; every drawing entry
/// point calls it.
pub fn register_bundled_font() -> Result<(), PlotError> {
    static DONE: OnceLock<bool> = OnceLock::new();
    let ok = *DONE.get_or_init(|| {
        [
            FontStyle::Normal,
            FontStyle::Bold,
            FontStyle::Italic,
            FontStyle::Oblique,
        ]
        .into_iter()
        .all(|style| plotters::style::register_font(FONT_FAMILY, style, FONT_BYTES).is_ok())
    });
    if ok {
        Ok(())
    } else {
        Err(PlotError::Font)
    }
}

/// The fixed colour of a campaign (`A`..`F`), the same in every figure;
/// anything else is grey.
pub fn campaign_color(campaign: char) -> [u8; 3] {
    match campaign.to_ascii_uppercase() {
        'A' => [31, 119, 180],
        'B' => [255, 127, 14],
        'C' => [44, 160, 44],
        'D' => [214, 39, 40],
        'E' => [148, 103, 189],
        'F' => [140, 86, 75],
        _ => [110, 110, 110],
    }
}

/// What a campaign varies (Table 1 of the study), for legends.
pub fn campaign_description(campaign: char) -> &'static str {
    match campaign.to_ascii_uppercase() {
        'A' => "μₛ varied",
        'B' => "μᵣ varied",
        'C' => "μₜ varied",
        'D' => "μᵣ varied, μₜ = 10",
        'E' => "μₜ varied, μᵣ = 10",
        'F' => "μᵣ = μₜ varied",
        _ => "other",
    }
}

pub(crate) fn rgb(campaign: char) -> RGBColor {
    let [r, g, b] = campaign_color(campaign);
    RGBColor(r, g, b)
}

/// The marker shape of a campaign, so that campaigns stay apart in grey
/// print and for colour-blind readers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Marker {
    Circle,
    Square,
    TriangleUp,
    Diamond,
    TriangleDown,
    Pentagon,
}

pub(crate) fn campaign_marker(campaign: char) -> Marker {
    match campaign.to_ascii_uppercase() {
        'A' => Marker::Circle,
        'B' => Marker::Square,
        'C' => Marker::TriangleUp,
        'D' => Marker::Diamond,
        'E' => Marker::TriangleDown,
        'F' => Marker::Pentagon,
        _ => Marker::Circle,
    }
}

/// Pixel outline of a marker of "radius" `r` around (0, 0).
pub(crate) fn marker_polygon(marker: Marker, r: f64) -> Option<Vec<(i32, i32)>> {
    let poly = |n: usize, phase: f64, scale: f64| -> Vec<(i32, i32)> {
        (0..n)
            .map(|k| {
                let a = phase + std::f64::consts::TAU * k as f64 / n as f64;
                (
                    (scale * r * a.cos()).round() as i32,
                    (-scale * r * a.sin()).round() as i32,
                )
            })
            .collect()
    };
    use std::f64::consts::FRAC_PI_2;
    match marker {
        Marker::Circle => None,
        Marker::Square => Some(poly(4, FRAC_PI_2 / 2.0, 1.1)),
        Marker::TriangleUp => Some(poly(3, FRAC_PI_2, 1.3)),
        Marker::Diamond => Some(poly(4, 0.0, 1.25)),
        Marker::TriangleDown => Some(poly(3, -FRAC_PI_2, 1.3)),
        Marker::Pentagon => Some(poly(5, FRAC_PI_2, 1.15)),
    }
}

/// A text style of the bundled font.
pub(crate) fn text(size: f64) -> TextStyle<'static> {
    TextStyle::from((FONT_FAMILY, size).into_font()).color(&BLACK)
}

pub(crate) fn text_at(size: f64, h: HPos, v: VPos) -> TextStyle<'static> {
    text(size).pos(Pos::new(h, v))
}

/// Number of decimals that shows ticks `step` apart without noise.
pub(crate) fn decimals_for(step: f64) -> usize {
    if !(step.is_finite() && step > 0.0) {
        return 2;
    }
    let d = -step.log10().floor();
    d.clamp(0.0, 6.0) as usize
}

/// Formats a number for tables; `–` for NaN.
pub(crate) fn fmt_num(v: f64, decimals: usize) -> String {
    if v.is_finite() {
        format!("{v:.decimals$}")
    } else {
        "–".to_string()
    }
}

/// Formats a value with its error (`1.23 ± 0.05`), `–` when the value is missing.
pub(crate) fn fmt_pm(v: f64, e: f64, decimals: usize) -> String {
    if !v.is_finite() {
        "–".to_string()
    } else if e.is_finite() {
        format!("{v:.decimals$} ± {e:.decimals$}")
    } else {
        format!("{v:.decimals$}")
    }
}

/// Formats a fitted parameter with adaptive precision (2 significant digits
/// of the error, or 3 of the value when there is no error).
pub(crate) fn fmt_param(v: f64, e: f64) -> String {
    if !v.is_finite() {
        return "–".to_string();
    }
    let digits = if e.is_finite() && e > 0.0 {
        1.0 - e.log10().floor()
    } else {
        2.0 - v.abs().max(1e-12).log10().floor()
    };
    let decimals = digits.clamp(0.0, 10.0) as usize;
    fmt_pm(v, e, decimals)
}
