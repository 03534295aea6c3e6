//! `timeseries.csv`: one row of a run's energies, contact count, largest
//! overlap, wall forces and bed height per `output.timeseries_every`,
//! written and read by column name through serde.
//!
//! Units: energies m g d, forces m g, lengths d, time √(d/g). The wall
//! forces are the y components of the total force the flow exerts on the
//! right and left moving wall particles.

use std::fs::{self, OpenOptions};
use std::io::Write as _;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

/// One row of `timeseries.csv` (the column names are the field names).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TimeseriesRow {
    /// Stage name: `walls`, `fill` or `shear`.
    pub stage: String,
    /// Simulated time.
    pub time: f64,
    /// Translational kinetic energy of the flow particles.
    pub e_kin_trans: f64,
    /// Rotational kinetic energy of the flow particles.
    pub e_kin_rot: f64,
    /// Elastic energy of the normal springs.
    pub e_el_normal: f64,
    /// Elastic energy of the sliding springs.
    pub e_el_sliding: f64,
    /// Elastic energy of the rolling springs.
    pub e_el_rolling: f64,
    /// Elastic energy of the torsion springs.
    pub e_el_torsion: f64,
    /// Number of contacts.
    pub contacts: u64,
    /// Largest overlap over the radius of the smaller sphere.
    pub max_overlap: f64,
    /// y force on the right moving wall.
    pub wall_force_y_right: f64,
    /// y force on the left moving wall.
    pub wall_force_y_left: f64,
    /// Bed height (95th percentile of the particle tops).
    pub bed_height: f64,
    /// Flow particles whose centre is inside the rough wall layer (below
    /// z = 0 or beyond |x| = W/2); files written before this column read 0.
    #[serde(default)]
    pub in_walls: u64,
}

/// Why the time series could not be written or read.
#[derive(Debug, thiserror::Error)]
pub enum TimeseriesError {
    /// The file could not be opened, written or read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What failed.
        source: std::io::Error,
    },
    /// A row is not what the header says it should be.
    #[error("{path}, line {line}: {msg}")]
    Row {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: u64,
        /// What was wrong (column and value where known).
        msg: String,
    },
}

fn writer() -> csv::Writer<Vec<u8>> {
    csv::WriterBuilder::new()
        .has_headers(false)
        .from_writer(Vec::new())
}

/// The header line (with its newline): the field names of [`TimeseriesRow`].
pub fn header() -> String {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.serialize(TimeseriesRow::default())
        .expect("writing to memory");
    let text = String::from_utf8(w.into_inner().expect("writing to memory")).expect("UTF-8");
    let end = text.find('\n').map_or(text.len(), |i| i + 1);
    text[..end].to_string()
}

/// One row as CSV text (with its newline).
pub fn row_text(row: &TimeseriesRow) -> String {
    let mut w = writer();
    w.serialize(row).expect("writing to memory");
    String::from_utf8(w.into_inner().expect("writing to memory")).expect("UTF-8 row")
}

/// Appends one row to the file at `path`; returns the bytes written.
pub fn append(path: &Path, row: &TimeseriesRow) -> Result<u64, TimeseriesError> {
    let text = row_text(row);
    let io = |source| TimeseriesError::Io {
        path: path.to_path_buf(),
        source,
    };
    let mut f = OpenOptions::new().append(true).open(path).map_err(io)?;
    f.write_all(text.as_bytes()).map_err(io)?;
    Ok(text.len() as u64)
}

/// Parses time-series text; `path` names the source in errors.
pub fn parse(text: &str, path: &Path) -> Result<Vec<TimeseriesRow>, TimeseriesError> {
    let mut rd = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_reader(text.as_bytes());
    let mut rows = Vec::new();
    for r in rd.deserialize::<TimeseriesRow>() {
        rows.push(r.map_err(|e| row_error(path, &e))?);
    }
    Ok(rows)
}

/// Reads the time series of a run.
pub fn read(path: &Path) -> Result<Vec<TimeseriesRow>, TimeseriesError> {
    let text = fs::read_to_string(path).map_err(|source| TimeseriesError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    parse(&text, path)
}

fn row_error(path: &Path, e: &csv::Error) -> TimeseriesError {
    let line = e.position().map_or(0, |p| p.line());
    let msg = match e.kind() {
        csv::ErrorKind::Deserialize { err, .. } => match err.field() {
            Some(k) => format!("column {}: {}", k + 1, err.kind()),
            None => err.kind().to_string(),
        },
        csv::ErrorKind::UnequalLengths {
            expected_len, len, ..
        } => format!("{len} cells, expected {expected_len}"),
        _ => e.to_string(),
    };
    TimeseriesError::Row {
        path: path.to_path_buf(),
        line,
        msg,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(t: f64) -> TimeseriesRow {
        TimeseriesRow {
            stage: "shear".into(),
            time: t,
            e_kin_trans: 1.0 / 3.0,
            e_kin_rot: 1e-300,
            e_el_normal: 6296.600549573417,
            e_el_sliding: -0.0,
            e_el_rolling: 0.0,
            e_el_torsion: 2.5e-17,
            contacts: 42257,
            max_overlap: 0.16847395751357863,
            wall_force_y_right: -5219.196125757688,
            wall_force_y_left: 5234.788872343279,
            bed_height: 26.202845579298486,
            in_walls: 3,
        }
    }

    #[test]
    fn rows_round_trip_bit_for_bit_and_the_header_names_every_field() {
        let rows = [row(303.75894514451363), row(304.7581522009091)];
        let mut text = header();
        for r in &rows {
            text.push_str(&row_text(r));
        }
        let back = parse(&text, Path::new("t.csv")).unwrap();
        assert_eq!(back.len(), 2);
        for (a, b) in rows.iter().zip(&back) {
            assert_eq!(a.time.to_bits(), b.time.to_bits());
            assert_eq!(a.e_kin_trans.to_bits(), b.e_kin_trans.to_bits());
            assert_eq!(a.e_el_sliding.to_bits(), b.e_el_sliding.to_bits());
            assert_eq!(a, b);
        }
        assert_eq!(
            header(),
            "stage,time,e_kin_trans,e_kin_rot,e_el_normal,e_el_sliding,e_el_rolling,\
             e_el_torsion,contacts,max_overlap,wall_force_y_right,wall_force_y_left,bed_height,\
             in_walls\n"
        );
    }

    #[test]
    fn the_older_exponent_notation_still_reads() {
        // and the older header, without `in_walls`
        let old_header = "stage,time,e_kin_trans,e_kin_rot,e_el_normal,e_el_sliding,e_el_rolling,\
             e_el_torsion,contacts,max_overlap,wall_force_y_right,wall_force_y_left,bed_height\n";
        let text = format!(
            "{}shear,303.75894514451363,1.8024566838592184e0,2.0162122830181156e-1,6.296600549573417e3,1.9054431949439186e3,0e0,7.575455024930307e2,42257,1.6847395751357863e-1,-5.219196125757688e3,5.234788872343279e3,26.202845579298486\n",
            old_header
        );
        let r = &parse(&text, Path::new("t.csv")).unwrap()[0];
        assert_eq!(r.e_el_normal, 6296.600549573417);
        assert_eq!(r.contacts, 42257);
        assert_eq!(r.in_walls, 0);
    }

    #[test]
    fn a_bad_cell_names_the_file_line_and_column() {
        let mut text = header();
        text.push_str(&row_text(&row(1.0)));
        text.push_str("shear,2.0,x,0,0,0,0,0,1,0,0,0,1,0\n");
        let e = parse(&text, Path::new("run/timeseries.csv"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("run/timeseries.csv, line 3: column 3"), "{e}");
        let short = format!("{}shear,2.0\n", header());
        let e = parse(&short, Path::new("t.csv")).unwrap_err().to_string();
        assert!(
            e.contains("line 2") && e.contains("2 cells, expected 14"),
            "{e}"
        );
    }
}
