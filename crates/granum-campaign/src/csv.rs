//! The results table `study.csv` as text: writing rows to CSV and reading
//! them back.

use std::fs;
use std::path::Path;

use super::campaigns::Campaign;
use super::coef::Coef;
use super::error::{io_err, CampaignError};
use super::rows::{study_csv_header, Cell, StudyRow, NUM_COLUMNS};

/// The results table.
pub const STUDY_CSV: &str = "study.csv";

fn fmt_opt(v: Option<f64>) -> String {
    v.filter(|x| x.is_finite())
        .map(|x| format!("{x}"))
        .unwrap_or_default()
}

/// The table as CSV text (header plus one line per row; empty cells for missing
/// values; floats in shortest round-trip form).
pub fn rows_to_csv(rows: &[StudyRow]) -> String {
    let mut w = csv::Writer::from_writer(Vec::new());
    let to_mem = "writing CSV to memory";
    w.write_record(study_csv_header()).expect(to_mem);
    for r in rows {
        let cells: Vec<String> = r
            .cells()
            .into_iter()
            .map(|(_, c)| match c {
                Cell::Text(t) => t,
                Cell::Coef(c) => c.to_string(),
                Cell::Num(v) => fmt_opt(v),
                Cell::PerBed(v) => v.into_iter().map(fmt_opt).collect::<Vec<_>>().join("|"),
            })
            .collect();
        w.write_record(&cells).expect(to_mem);
    }
    String::from_utf8(w.into_inner().expect(to_mem)).expect("CSV of UTF-8 cells")
}

/// Columns a table may lack because they were added after it was written
/// (2026-12-25: the replicas' aligned spreads and the per-bed lists); read
/// as absent, which is what a table of single runs holds in them.
const LATER_COLUMNS: [&str; 4] = [
    "s_aligned_replica_sd",
    "peak_aligned_replica_sd",
    "x_peak_beds",
    "t_steady_beds",
];

/// Parses CSV text made by [`rows_to_csv`] (or by an earlier version, without
/// the columns added on 2026-12-25: `s_aligned_replica_sd`,
/// `peak_aligned_replica_sd`, `x_peak_beds`, `t_steady_beds`); columns are
/// found by name. `origin` names the source in errors.
pub fn rows_from_csv(text: &str, origin: &str) -> Result<Vec<StudyRow>, CampaignError> {
    let err = |line: u64, msg: String| CampaignError::Csv {
        path: origin.to_string(),
        line: line as usize,
        msg,
    };
    let header_want = study_csv_header();
    let mut rd = csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let header = rd.headers().map_err(|e| err(1, e.to_string()))?.clone();
    if header.is_empty() || header.iter().all(str::is_empty) {
        return Err(err(1, "empty file".into()));
    }
    // where each column of today's header sits in this file (by name, so a
    // table written before the later columns existed still reads)
    let mut at: Vec<Option<usize>> = vec![None; header_want.len()];
    for (k, name) in header.iter().enumerate() {
        let Some(want) = header_want.iter().position(|w| *w == name) else {
            return Err(err(
                1,
                format!(
                    "unknown column `{name}` (the columns are `{}`)",
                    header_want.join(",")
                ),
            ));
        };
        if at[want].replace(k).is_some() {
            return Err(err(1, format!("column `{name}` given twice")));
        }
    }
    let missing: Vec<&str> = header_want
        .iter()
        .zip(&at)
        .filter(|(name, k)| k.is_none() && !LATER_COLUMNS.contains(name))
        .map(|(name, _)| *name)
        .collect();
    if !missing.is_empty() {
        return Err(err(
            1,
            format!(
                "missing column(s) `{}` (the columns are `{}`)",
                missing.join(","),
                header_want.join(",")
            ),
        ));
    }
    let mut rows = Vec::new();
    for rec in rd.records() {
        let c = rec.map_err(|e| {
            let line = e.position().map_or(0, |p| p.line());
            match e.kind() {
                csv::ErrorKind::UnequalLengths {
                    expected_len, len, ..
                } => err(line, format!("{len} cells, expected {expected_len}")),
                _ => err(line, e.to_string()),
            }
        })?;
        let ln = c.position().map_or(0, |p| p.line());
        if c.iter().all(str::is_empty) {
            continue;
        }
        // the cell of today's column `k` ("" where the file has no such column)
        let cell = |k: usize| at[k].map_or("", |i| &c[i]);
        let coef = |k: usize| -> Result<Coef, CampaignError> {
            cell(k)
                .parse()
                .map_err(|e: CampaignError| err(ln, format!("{}: {e}", header_want[k])))
        };
        let num = |k: usize| -> Result<Option<f64>, CampaignError> {
            if cell(k).is_empty() {
                return Ok(None);
            }
            cell(k)
                .parse::<f64>()
                .map(Some)
                .map_err(|e| err(ln, format!("{}: `{}`: {e}", header_want[k], cell(k))))
        };
        // `|`-separated numbers, one per bed (empty: one run; the lists
        // written have two beds or more)
        let per_bed = |k: usize| -> Result<Vec<Option<f64>>, CampaignError> {
            if cell(k).is_empty() {
                return Ok(Vec::new());
            }
            cell(k)
                .split('|')
                .map(str::trim)
                .map(|v| {
                    if v.is_empty() {
                        return Ok(None);
                    }
                    v.parse::<f64>()
                        .map(Some)
                        .map_err(|e| err(ln, format!("{}: `{v}`: {e}", header_want[k])))
                })
                .collect()
        };
        let mut letters = cell(1).chars();
        let campaign = match (letters.next(), letters.next()) {
            (Some(l), None) => Campaign::from_letter(l),
            _ => None,
        }
        .ok_or_else(|| err(ln, format!("campaign `{}` is not A-F", cell(1))))?;
        let mut row = StudyRow {
            name: cell(0).to_string(),
            campaign,
            value: coef(2)?,
            mu_s: coef(3)?,
            mu_r: coef(4)?,
            mu_t: coef(5)?,
            s_over_d: None,
            s_over_d_err: None,
            skew_max: None,
            skew_max_err: None,
            x_skew_peak: None,
            skew_peak_in_band: None,
            skew_wall: None,
            skew_wall_err: None,
            skew_outside: None,
            skew_outside_err: None,
            s_blocks_mean: None,
            s_blocks_std: None,
            skew_blocks_mean: None,
            skew_blocks_std: None,
            centre_wander: None,
            s_aligned: None,
            s_aligned_err: None,
            skew_aligned: None,
            skew_aligned_err: None,
            p: None,
            t_steady: None,
            steady_by: cell(6 + NUM_COLUMNS.len()).to_string(),
            removed_from_walls: None,
            replicas: None,
            s_replica_sd: None,
            peak_replica_sd: None,
            s_aligned_replica_sd: None,
            peak_aligned_replica_sd: None,
            x_peak_beds: per_bed(6 + NUM_COLUMNS.len() + 1)?,
            t_steady_beds: per_bed(6 + NUM_COLUMNS.len() + 2)?,
            wall_time_s: None,
        };
        for (k, col) in NUM_COLUMNS.iter().enumerate() {
            *col.2(&mut row) = num(6 + k)?;
        }
        rows.push(row);
    }
    Ok(rows)
}

/// Writes `study.csv` (or any path).
pub fn write_csv(path: &Path, rows: &[StudyRow]) -> Result<(), CampaignError> {
    fs::write(path, rows_to_csv(rows)).map_err(io_err(path))
}

/// Reads a table written by [`write_csv`].
pub fn read_csv(path: &Path) -> Result<Vec<StudyRow>, CampaignError> {
    let s = fs::read_to_string(path).map_err(io_err(path))?;
    rows_from_csv(&s, &path.display().to_string())
}
