//! Drawing of figures 3-7 on any plotters backend.
//!
//! Every figure has the same frame: a title on top, the plot on the left and
//! a side panel on the right holding the legend (and on Fig. 3 the colour
//! bar), so legends never cover data. Sizes scale with the drawing area
//! relative to the default 1000 x 750 px.
//!
//! One file per figure family: the strain-rate map of Fig. 3
//! (`strain_map`), the campaign curves of Figs. 4 and 6 (`by_campaign`), the
//! skew-stress profiles of Fig. 5 (`profiles`), the master curve of Fig. 7
//! (`master_curve`), the band wander over time (`wander`) and the
//! velocity rows collapsed on their erf fits (`erf`). They share the
//! frame (`frame`), the axes (`axes`), the marks (`marks`), the legend
//! (`legend`) and helpers over the series (`series`).

mod axes;
mod by_campaign;
mod erf;
mod frame;
mod legend;
mod marks;
mod master_curve;
mod profiles;
mod series;
mod strain_map;
mod wander;

pub(crate) use self::by_campaign::{fig4, fig6};
pub(crate) use self::erf::erf_collapse;
pub(crate) use self::master_curve::fig7;
pub use self::master_curve::fig7_marker_radius;
pub(crate) use self::profiles::fig5;
pub(crate) use self::strain_map::fig3;
pub(crate) use self::wander::band_time;
