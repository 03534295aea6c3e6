//! The rows of the results table: one per named point, filled from the
//! point's metrics, the table's columns, and the rows of a whole study
//! (with or without replicas).

use std::path::Path;

use granum_analysis::Metrics;

use super::campaigns::Campaign;
use super::coef::{Coef, Friction};
use super::done::{is_done, read_metrics};
use super::plan::Plan;
use super::points::{replica_dir, NamedPoint};

/// One row of `study.csv`: a named point and its results (empty where not finished).
///
/// The skew peak is the study's: the maximum of the ⟨√K2/p⟩_z profile away
/// from the side walls (at least one CG cutoff from them); the maximum over
/// the wall-adjacent points is its own column. √K2 is that of the
/// antisymmetric part `σ_[ij] = (σ_ij − σ_ji)/2`; the ordered-pair reading of the
/// study's eq. (3) gives twice that (`peak_pairs_reading`).
#[derive(Debug, Clone, PartialEq)]
pub struct StudyRow {
    /// Run name, e.g. `B_1`.
    pub name: String,
    /// Campaign.
    pub campaign: Campaign,
    /// Value of the varied resistance.
    pub value: Coef,
    /// μ_s.
    pub mu_s: Coef,
    /// μ_r.
    pub mu_r: Coef,
    /// μ_t.
    pub mu_t: Coef,
    /// S/d of the time-averaged fields.
    pub s_over_d: Option<f64>,
    /// Its block standard error.
    pub s_over_d_err: Option<f64>,
    /// Interior peak of √K2/p (time-averaged fields).
    pub skew_max: Option<f64>,
    /// Its block standard error.
    pub skew_max_err: Option<f64>,
    /// x of the interior peak (of one run, or of the one bed with results;
    /// over several beds None, each bed's in [`Self::x_peak_beds`]: a mean
    /// of peaks on either side of the cell would name a place where neither
    /// bed has one).
    pub x_skew_peak: Option<f64>,
    /// 1 when the interior peak lies inside the band edges, 0 when not;
    /// over replicas the fraction of the beds with results whose peak does
    /// (a bed without the flag counts as not inside, as one run does).
    pub skew_peak_in_band: Option<f64>,
    /// Largest √K2/p at the wall-adjacent points.
    pub skew_wall: Option<f64>,
    /// Its block standard error.
    pub skew_wall_err: Option<f64>,
    /// Mean √K2/p outside the band (interior points ≥ S from the centre).
    pub skew_outside: Option<f64>,
    /// Its block standard error.
    pub skew_outside_err: Option<f64>,
    /// Mean of the blocks' own S/d.
    pub s_blocks_mean: Option<f64>,
    /// Standard deviation of the blocks' S/d.
    pub s_blocks_std: Option<f64>,
    /// Mean of the blocks' own interior skew peak.
    pub skew_blocks_mean: Option<f64>,
    /// Standard deviation of the blocks' skew peaks.
    pub skew_blocks_std: Option<f64>,
    /// Standard deviation of the block band centres (the wander), in d.
    pub centre_wander: Option<f64>,
    /// S/d of the centre-aligned average.
    pub s_aligned: Option<f64>,
    /// Its block standard error.
    pub s_aligned_err: Option<f64>,
    /// Interior skew peak of the centre-aligned average.
    pub skew_aligned: Option<f64>,
    /// Its block standard error.
    pub skew_aligned_err: Option<f64>,
    /// Mean pressure in the analysis window.
    pub p: Option<f64>,
    /// Start of the steady state (of the averaging window); over replicas
    /// the latest bed's, and None when any bed's steady state was refused.
    pub t_steady: Option<f64>,
    /// Which block series decided the steady start (`+`-joined names).
    pub steady_by: String,
    /// Flow particles taken out of the rough walls.
    pub removed_from_walls: Option<f64>,
    /// Number of replicas averaged in this row (None or 1: a single run).
    pub replicas: Option<f64>,
    /// Standard deviation of S/d over the replicas.
    pub s_replica_sd: Option<f64>,
    /// Standard deviation of the peak over the replicas.
    pub peak_replica_sd: Option<f64>,
    /// Standard deviation of the centre-aligned S/d over the replicas.
    pub s_aligned_replica_sd: Option<f64>,
    /// Standard deviation of the centre-aligned peak over the replicas.
    pub peak_aligned_replica_sd: Option<f64>,
    /// Over replicas: the x of the interior peak of each bed with results,
    /// in replica order (empty for one run or one bed with results).
    pub x_peak_beds: Vec<Option<f64>>,
    /// Over replicas: the steady start of each bed with results, in replica
    /// order (None: refused or no decision recorded; empty as above).
    pub t_steady_beds: Vec<Option<f64>>,
    /// Wall-clock time of the run in seconds.
    pub wall_time_s: Option<f64>,
}

/// A numeric column of the table: its name and where its value lives.
type NumColumn = (
    &'static str,
    fn(&StudyRow) -> Option<f64>,
    fn(&mut StudyRow) -> &mut Option<f64>,
);

/// The numeric columns after the six identifying ones, in file order.
pub(super) const NUM_COLUMNS: [NumColumn; 28] = [
    ("s_over_d", |r| r.s_over_d, |r| &mut r.s_over_d),
    ("s_over_d_err", |r| r.s_over_d_err, |r| &mut r.s_over_d_err),
    ("peak_sqrtK2_over_p", |r| r.skew_max, |r| &mut r.skew_max),
    (
        "peak_sqrtK2_over_p_err",
        |r| r.skew_max_err,
        |r| &mut r.skew_max_err,
    ),
    ("x_peak", |r| r.x_skew_peak, |r| &mut r.x_skew_peak),
    (
        "peak_in_band",
        |r| r.skew_peak_in_band,
        |r| &mut r.skew_peak_in_band,
    ),
    ("wall_sqrtK2_over_p", |r| r.skew_wall, |r| &mut r.skew_wall),
    (
        "wall_sqrtK2_over_p_err",
        |r| r.skew_wall_err,
        |r| &mut r.skew_wall_err,
    ),
    (
        "outside_sqrtK2_over_p",
        |r| r.skew_outside,
        |r| &mut r.skew_outside,
    ),
    (
        "outside_sqrtK2_over_p_err",
        |r| r.skew_outside_err,
        |r| &mut r.skew_outside_err,
    ),
    (
        "s_blocks_mean",
        |r| r.s_blocks_mean,
        |r| &mut r.s_blocks_mean,
    ),
    ("s_blocks_std", |r| r.s_blocks_std, |r| &mut r.s_blocks_std),
    (
        "peak_blocks_mean",
        |r| r.skew_blocks_mean,
        |r| &mut r.skew_blocks_mean,
    ),
    (
        "peak_blocks_std",
        |r| r.skew_blocks_std,
        |r| &mut r.skew_blocks_std,
    ),
    (
        "centre_wander",
        |r| r.centre_wander,
        |r| &mut r.centre_wander,
    ),
    ("s_aligned", |r| r.s_aligned, |r| &mut r.s_aligned),
    (
        "s_aligned_err",
        |r| r.s_aligned_err,
        |r| &mut r.s_aligned_err,
    ),
    ("peak_aligned", |r| r.skew_aligned, |r| &mut r.skew_aligned),
    (
        "peak_aligned_err",
        |r| r.skew_aligned_err,
        |r| &mut r.skew_aligned_err,
    ),
    ("p", |r| r.p, |r| &mut r.p),
    ("t_steady", |r| r.t_steady, |r| &mut r.t_steady),
    (
        "removed_from_walls",
        |r| r.removed_from_walls,
        |r| &mut r.removed_from_walls,
    ),
    ("replicas", |r| r.replicas, |r| &mut r.replicas),
    ("s_replica_sd", |r| r.s_replica_sd, |r| &mut r.s_replica_sd),
    (
        "peak_replica_sd",
        |r| r.peak_replica_sd,
        |r| &mut r.peak_replica_sd,
    ),
    (
        "s_aligned_replica_sd",
        |r| r.s_aligned_replica_sd,
        |r| &mut r.s_aligned_replica_sd,
    ),
    (
        "peak_aligned_replica_sd",
        |r| r.peak_aligned_replica_sd,
        |r| &mut r.peak_aligned_replica_sd,
    ),
    ("wall_time_s", |r| r.wall_time_s, |r| &mut r.wall_time_s),
];

/// The text columns after the numeric ones, in file order.
pub(super) const TEXT_COLUMNS: [&str; 3] = ["steady_by", "x_peak_beds", "t_steady_beds"];

/// Column names of `study.csv`.
pub fn study_csv_header() -> Vec<&'static str> {
    let mut h = vec!["name", "campaign", "value", "mu_s", "mu_r", "mu_t"];
    h.extend(NUM_COLUMNS.iter().map(|c| c.0));
    h.extend(TEXT_COLUMNS);
    h
}

/// One cell of the table: text (name, campaign, steady_by), a resistance
/// coefficient, a number (None where the value is missing), or one number
/// per bed (`|`-separated in the file, empty where missing).
#[derive(Debug, Clone, PartialEq)]
pub enum Cell {
    /// A text cell.
    Text(String),
    /// A coefficient, written as given in the plan.
    Coef(Coef),
    /// A numeric cell.
    Num(Option<f64>),
    /// One number per bed.
    PerBed(Vec<Option<f64>>),
}

impl StudyRow {
    /// The row's cells under their column names, in file order
    /// ([`study_csv_header`]).
    pub fn cells(&self) -> Vec<(&'static str, Cell)> {
        let mut c = vec![
            ("name", Cell::Text(self.name.clone())),
            ("campaign", Cell::Text(self.campaign.to_string())),
            ("value", Cell::Coef(self.value)),
            ("mu_s", Cell::Coef(self.mu_s)),
            ("mu_r", Cell::Coef(self.mu_r)),
            ("mu_t", Cell::Coef(self.mu_t)),
        ];
        c.extend(
            NUM_COLUMNS
                .iter()
                .map(|col| (col.0, Cell::Num(col.1(self)))),
        );
        c.push(("steady_by", Cell::Text(self.steady_by.clone())));
        c.push(("x_peak_beds", Cell::PerBed(self.x_peak_beds.clone())));
        c.push(("t_steady_beds", Cell::PerBed(self.t_steady_beds.clone())));
        c
    }

    /// The row of a named point, filled from its metrics when given.
    pub fn new(p: &NamedPoint, m: Option<&Metrics>) -> Self {
        let f = p.friction();
        let w = m.and_then(|m| m.wander.as_ref());
        let al = m.and_then(|m| m.aligned.as_ref());
        let inner = m.and_then(|m| m.skew_max_inner);
        Self {
            name: p.name(),
            campaign: p.campaign,
            value: p.value,
            mu_s: f.mu_s,
            mu_r: f.mu_r,
            mu_t: f.mu_t,
            s_over_d: m.map(|m| m.s_over_d.value),
            s_over_d_err: m.and_then(|m| m.s_over_d.stderr),
            skew_max: inner.map(|e| e.value),
            skew_max_err: inner.and_then(|e| e.stderr),
            x_skew_peak: m.and_then(|m| m.x_at_skew_max_inner),
            skew_peak_in_band: m
                .and_then(|m| m.skew_peak_in_band)
                .map(|b| if b { 1.0 } else { 0.0 }),
            skew_wall: m.and_then(|m| m.skew_wall).map(|e| e.value),
            skew_wall_err: m.and_then(|m| m.skew_wall?.stderr),
            skew_outside: m.and_then(|m| m.skew_outside).map(|e| e.value),
            skew_outside_err: m.and_then(|m| m.skew_outside?.stderr),
            s_blocks_mean: w.and_then(|w| w.s_over_d).map(|s| s.mean),
            s_blocks_std: w.and_then(|w| w.s_over_d?.std),
            skew_blocks_mean: w.and_then(|w| w.skew_peak).map(|s| s.mean),
            skew_blocks_std: w.and_then(|w| w.skew_peak?.std),
            centre_wander: w.and_then(|w| w.centre?.std),
            s_aligned: al.map(|a| a.s_over_d.value),
            s_aligned_err: al.and_then(|a| a.s_over_d.stderr),
            skew_aligned: al.and_then(|a| a.skew_peak).map(|e| e.value),
            skew_aligned_err: al.and_then(|a| a.skew_peak?.stderr),
            p: m.map(|m| m.p_mean.value),
            t_steady: m.and_then(|m| m.steady.as_ref()?.start_time()),
            steady_by: m
                .and_then(|m| m.steady.as_ref())
                .map(|d| d.deciding_series().join("+"))
                .unwrap_or_default(),
            removed_from_walls: m.and_then(|m| m.removed_from_walls).map(|n| n as f64),
            replicas: None,
            s_replica_sd: None,
            peak_replica_sd: None,
            s_aligned_replica_sd: None,
            peak_aligned_replica_sd: None,
            x_peak_beds: Vec::new(),
            t_steady_beds: Vec::new(),
            wall_time_s: m.and_then(|m| m.wall_time_s),
        }
    }

    /// Whether the point has results but its steady state was refused (the
    /// values then come from the whole averaging window).
    pub fn steady_refused(&self) -> bool {
        self.s_over_d.is_some() && self.t_steady.is_none() && !self.steady_by.is_empty()
    }

    /// The same point with every result cleared (as if it had not run).
    pub fn without_results(&self) -> StudyRow {
        let mut r = self.clone();
        for col in NUM_COLUMNS.iter() {
            *col.2(&mut r) = None;
        }
        r.steady_by.clear();
        r.x_peak_beds.clear();
        r.t_steady_beds.clear();
        r
    }

    /// The peak under the ordered-pair reading of the study's eq. (3): twice
    /// the antisymmetric-part value (docs/skew-convention.md).
    pub fn peak_pairs_reading(&self) -> Option<f64> {
        self.skew_max.map(|v| 2.0 * v)
    }

    /// The parameters.
    pub fn friction(&self) -> Friction {
        Friction::new(self.mu_s, self.mu_r, self.mu_t)
    }

    /// Whether the row has results.
    pub fn is_complete(&self) -> bool {
        self.s_over_d.is_some() && self.skew_max.is_some()
    }
}

/// Rows for every named point of the plan, filled from the finished point directories
/// (for `--collect`: unfinished points give rows with empty results).
pub fn collect_rows(plan: &Plan, study_dir: &Path) -> Vec<StudyRow> {
    plan.named
        .iter()
        .map(|p| {
            let dir = study_dir.join(p.friction().dir_name());
            let m = if is_done(&dir) {
                read_metrics(&dir).ok()
            } else {
                None
            };
            StudyRow::new(p, m.as_ref())
        })
        .collect()
}

/// Rows of a study run with `replicas` independent replicas: each named
/// point's numbers are the means over its replicas that have results, with
/// the replicas' spread beside the block errors (the block error of the mean
/// is √(Σ e²)/K). With one replica this is [`collect_rows`].
pub fn collect_rows_replicated(plan: &Plan, study_dir: &Path, replicas: u32) -> Vec<StudyRow> {
    let per: Vec<Vec<StudyRow>> = (0..replicas.max(1))
        .map(|r| collect_rows(plan, &replica_dir(study_dir, r)))
        .collect();
    if per.len() == 1 {
        return per.into_iter().next().unwrap_or_default();
    }
    (0..per[0].len())
        .map(|i| {
            let done: Vec<&StudyRow> = per
                .iter()
                .map(|rows| &rows[i])
                .filter(|r| r.is_complete())
                .collect();
            let mut row = per[0][i].clone();
            if done.is_empty() {
                return row;
            }
            let k = done.len() as f64;
            for col in NUM_COLUMNS.iter() {
                let vals: Vec<f64> = done.iter().filter_map(|r| col.1(r)).collect();
                *col.2(&mut row) =
                    (!vals.is_empty()).then(|| vals.iter().sum::<f64>() / vals.len() as f64);
            }
            // errors of a mean of independent runs
            let err_of_mean = |get: fn(&StudyRow) -> Option<f64>| -> Option<f64> {
                let e: Vec<f64> = done.iter().filter_map(|r| get(r)).collect();
                (e.len() == done.len()).then(|| e.iter().map(|v| v * v).sum::<f64>().sqrt() / k)
            };
            row.s_over_d_err = err_of_mean(|r| r.s_over_d_err);
            row.skew_max_err = err_of_mean(|r| r.skew_max_err);
            row.s_aligned_err = err_of_mean(|r| r.s_aligned_err);
            row.skew_aligned_err = err_of_mean(|r| r.skew_aligned_err);
            row.skew_outside_err = err_of_mean(|r| r.skew_outside_err);
            row.skew_wall_err = err_of_mean(|r| r.skew_wall_err);
            let sd = |get: fn(&StudyRow) -> Option<f64>| -> Option<f64> {
                let v: Vec<f64> = done.iter().filter_map(|r| get(r)).collect();
                granum_analysis::mean_std_err(&v).and_then(|(_, s, _)| s)
            };
            row.replicas = Some(k);
            row.s_replica_sd = sd(|r| r.s_over_d);
            row.peak_replica_sd = sd(|r| r.skew_max);
            row.s_aligned_replica_sd = sd(|r| r.s_aligned);
            row.peak_aligned_replica_sd = sd(|r| r.skew_aligned);
            // the in-band fraction over every bed with results (one without
            // the flag is not inside); the peak's place and the steady
            // start are per bed
            let inside = done
                .iter()
                .filter(|r| r.skew_peak_in_band == Some(1.0))
                .count();
            row.skew_peak_in_band = done
                .iter()
                .any(|r| r.skew_peak_in_band.is_some())
                .then_some(inside as f64 / k);
            if done.len() > 1 {
                row.x_skew_peak = None;
                row.x_peak_beds = done.iter().map(|r| r.x_skew_peak).collect();
                row.t_steady_beds = done.iter().map(|r| r.t_steady).collect();
                row.t_steady = if done.iter().any(|r| r.steady_refused()) {
                    None
                } else {
                    done.iter().filter_map(|r| r.t_steady).reduce(f64::max)
                };
            }
            // each bed's deciding series ("-" for a bed without, none when
            // no bed has a decision; no cell begins or ends with a blank,
            // which the table's reader would trim)
            row.steady_by = if done.iter().all(|r| r.steady_by.is_empty()) {
                String::new()
            } else {
                done.iter()
                    .map(|r| match r.steady_by.as_str() {
                        "" => "-",
                        s => s,
                    })
                    .collect::<Vec<_>>()
                    .join(" | ")
            };
            row
        })
        .collect()
}
