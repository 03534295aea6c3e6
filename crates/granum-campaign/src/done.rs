//! Whether a point has finished: reading a point's `metrics.json` and writing
//! it together with the marker that says the point's products are complete.

use std::fs;
use std::path::Path;

use granum_analysis::Metrics;

use super::error::{io_err, CampaignError};

/// Marker written last, when the point's products are complete.
pub use granum_run::rundir::DONE as DONE_MARKER;
/// File with a point's analysis products.
pub use granum_run::rundir::METRICS as METRICS_FILE;

/// Whether a point directory holds finished products: the [`DONE_MARKER`] file exists
/// and [`METRICS_FILE`] parses as [`Metrics`].
pub fn is_done(point_dir: &Path) -> bool {
    point_dir.join(DONE_MARKER).is_file() && read_metrics(point_dir).is_ok()
}

/// Reads `point_dir/metrics.json`.
pub fn read_metrics(point_dir: &Path) -> Result<Metrics, CampaignError> {
    let path = point_dir.join(METRICS_FILE);
    let s = fs::read_to_string(&path).map_err(io_err(&path))?;
    serde_json::from_str(&s).map_err(|source| CampaignError::Json {
        path: path.display().to_string(),
        source,
    })
}

/// Writes `metrics.json` (through a temporary file and a rename, so a killed run never
/// leaves a half-written file) and then the [`DONE_MARKER`].
pub fn write_metrics_and_mark_done(point_dir: &Path, m: &Metrics) -> Result<(), CampaignError> {
    let path = point_dir.join(METRICS_FILE);
    let json = serde_json::to_string_pretty(m).map_err(|source| CampaignError::Json {
        path: path.display().to_string(),
        source,
    })?;
    let tmp = point_dir.join(format!("{METRICS_FILE}.tmp"));
    fs::write(&tmp, json + "\n").map_err(io_err(&tmp))?;
    fs::rename(&tmp, &path).map_err(io_err(&path))?;
    let done = point_dir.join(DONE_MARKER);
    fs::write(&done, "done\n").map_err(io_err(&done))
}
