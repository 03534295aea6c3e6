//! What the study published, beside what this data gives under every readout
//! (docs/study.md, "The published numbers").
//!
//! The study states its skew-stress results as approximate values read off
//! its figures ("approximately 7 %", "around 3 %", "below 0.5 %"). Each is
//! compared here with our value under every readout of the skew peak (the
//! interior peak of the time-averaged fields, the same under the
//! ordered-pair reading of eq. (3), i.e. doubled, the centre-aligned
//! average, the mean of the blocks' own peaks, the wall-adjacent maximum) and
//! the factor published / ours is given. The rule, fixed before the
//! comparison: a readout **agrees** when the published value lies within a
//! factor 1.25 of it (0.8 ≤ published/ours ≤ 1.25; the published values are
//! approximate readings of figures), and, for a bound ("below 0.5 %"), when
//! ours is below it by more than 2 standard errors. The width statements are
//! orderings and are compared as such, under the three readouts of S/d.
//! Finally the study's own master curve is evaluated on our points under both
//! readings of the skew peak, with χ² per point against our errors. Over
//! replicas the errors are those the findings use ([`with_replicas`]: the
//! larger of the block error of the mean and the beds' sd/√K), for the
//! time-averaged and the centre-aligned readouts, each with its own spread.

use serde::{Deserialize, Serialize};

use crate::findings::{campaign_rows, row, with_replicas};
use crate::fit::MasterCurve;
use crate::{Campaign, StudyRow};

/// The study's master curve (Fig. 7): α (S/d − S0/d)^β + ζ.
pub const STUDY_CURVE: StudyCurve = StudyCurve {
    alpha: 48.48,
    beta: 0.000_668_9,
    zeta: -48.43,
    s0: 3.4,
};

/// Parameters of a master curve.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StudyCurve {
    /// α.
    pub alpha: f64,
    /// β.
    pub beta: f64,
    /// ζ.
    pub zeta: f64,
    /// S0/d.
    pub s0: f64,
}

impl StudyCurve {
    /// The curve at S/d = `x` (NaN at or below S0/d).
    pub fn eval(&self, x: f64) -> f64 {
        if x > self.s0 {
            self.alpha * (x - self.s0).powf(self.beta) + self.zeta
        } else {
            f64::NAN
        }
    }
}

/// Largest factor between a published value and ours that still agrees.
pub const AGREE_FACTOR: f64 = 1.25;

/// One line of the comparison.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Comparison {
    /// Where the study says it.
    pub source: String,
    /// What it says.
    pub statement: String,
    /// The published value, as a number where it is one.
    pub published: String,
    /// Ours, per readout: (readout, value text, verdict text).
    pub ours: Vec<(String, String, String)>,
}

#[derive(Clone, Copy)]
struct Readout {
    name: &'static str,
    get: fn(&StudyRow) -> Option<f64>,
    err: fn(&StudyRow) -> Option<f64>,
}

const PEAK_READOUTS: [Readout; 5] = [
    Readout {
        name: "interior peak",
        get: |r| r.skew_max,
        err: |r| with_replicas(r.skew_max_err, r.peak_replica_sd, r.replicas),
    },
    Readout {
        name: "ordered-pair reading (×2)",
        get: |r| r.skew_max.map(|v| 2.0 * v),
        err: |r| with_replicas(r.skew_max_err, r.peak_replica_sd, r.replicas).map(|e| 2.0 * e),
    },
    Readout {
        name: "centre-aligned",
        get: |r| r.skew_aligned,
        err: |r| with_replicas(r.skew_aligned_err, r.peak_aligned_replica_sd, r.replicas),
    },
    Readout {
        name: "block mean",
        get: |r| r.skew_blocks_mean,
        err: |r| r.skew_blocks_std,
    },
    Readout {
        name: "wall-adjacent",
        get: |r| r.skew_wall,
        err: |r| r.skew_wall_err,
    },
];

const WIDTH_READOUTS: [Readout; 3] = [
    Readout {
        name: "time-averaged",
        get: |r| r.s_over_d,
        err: |r| with_replicas(r.s_over_d_err, r.s_replica_sd, r.replicas),
    },
    Readout {
        name: "centre-aligned",
        get: |r| r.s_aligned,
        err: |r| with_replicas(r.s_aligned_err, r.s_aligned_replica_sd, r.replicas),
    },
    Readout {
        name: "blocks' own",
        get: |r| r.s_blocks_mean,
        err: |r| r.s_blocks_std,
    },
];

fn pm(v: f64, e: Option<f64>) -> String {
    match e {
        Some(e) => format!("{v:.4} ± {e:.4}"),
        None => format!("{v:.4}"),
    }
}

/// A published approximate value against one readout.
fn against(published: f64, ours: f64) -> String {
    let f = published / ours;
    if !f.is_finite() {
        return "no value".into();
    }
    let word = if (1.0 / AGREE_FACTOR..=AGREE_FACTOR).contains(&f) {
        "agrees"
    } else if f > 1.0 {
        "disagrees: ours lower"
    } else {
        "disagrees: ours higher"
    };
    format!("{word} (published/ours = {f:.2})")
}

fn value_claim(
    rows: &[StudyRow],
    source: &str,
    statement: &str,
    names: &[&str],
    published: f64,
) -> Comparison {
    let mut ours = Vec::new();
    for r in PEAK_READOUTS {
        let vals: Vec<(String, f64, Option<f64>)> = names
            .iter()
            .filter_map(|n| {
                row(rows, n).and_then(|x| Some((n.to_string(), (r.get)(x)?, (r.err)(x))))
            })
            .collect();
        if vals.is_empty() {
            ours.push((
                r.name.into(),
                "no data".into(),
                format!("{} not run", names.join(", ")),
            ));
            continue;
        }
        let text = vals
            .iter()
            .map(|(n, v, e)| format!("{n}: {}", pm(*v, *e)))
            .collect::<Vec<_>>()
            .join("; ");
        let verdict = vals
            .iter()
            .map(|(n, v, _)| format!("{n} {}", against(published, *v)))
            .collect::<Vec<_>>()
            .join("; ");
        ours.push((r.name.into(), text, verdict));
    }
    Comparison {
        source: source.into(),
        statement: statement.into(),
        published: format!("{published}"),
        ours,
    }
}

/// Campaign A below a bound (with sliding friction) and zero without any.
fn sliding_bound(rows: &[StudyRow]) -> Comparison {
    let bound = 0.005;
    let a = campaign_rows(rows, Campaign::A);
    let mut ours = Vec::new();
    for r in PEAK_READOUTS {
        let vals: Vec<(String, f64, Option<f64>)> = a
            .iter()
            .filter(|x| x.mu_s.as_f64() > 0.0)
            .filter_map(|x| Some((x.name.clone(), (r.get)(x)?, (r.err)(x))))
            .collect();
        let Some((n, v, e)) = vals.iter().cloned().max_by(|p, q| p.1.total_cmp(&q.1)) else {
            ours.push((
                r.name.into(),
                "no data".into(),
                "no point of A with μ_s > 0".into(),
            ));
            continue;
        };
        let below = v + 2.0 * e.unwrap_or(0.0) < bound;
        ours.push((
            r.name.into(),
            format!("largest of {} points: {n} {}", vals.len(), pm(v, e)),
            if below {
                format!("agrees ({:.1} % of p)", 100.0 * v)
            } else {
                format!("disagrees: {:.2} % of p", 100.0 * v)
            },
        ));
    }
    let zero = row(rows, "A_0").and_then(|r| r.skew_max);
    ours.push((
        "A_0 (no friction)".into(),
        zero.map_or("not run".into(), |v| format!("{v:.1e}")),
        match zero {
            Some(v) if v < 1e-9 => "agrees: zero to rounding".into(),
            Some(v) => format!("disagrees: {v:.2e}"),
            None => "no data".into(),
        },
    ));
    Comparison {
        source: "campaign A".into(),
        statement: "sliding resistance alone: peak skew stress below 0.5 % of the pressure; zero with no friction (A_0)".into(),
        published: "< 0.005; 0".into(),
        ours,
    }
}

/// A width ordering: `lo` narrower than `hi` under each readout.
fn ordering(
    rows: &[StudyRow],
    source: &str,
    statement: &str,
    published: &str,
    pairs: &[(&str, &str)],
    expect: i32,
) -> Comparison {
    let mut ours = Vec::new();
    for r in WIDTH_READOUTS {
        let mut text = Vec::new();
        let mut verdicts = Vec::new();
        for (a, b) in pairs {
            let (Some(x), Some(y)) = (row(rows, a), row(rows, b)) else {
                text.push(format!("{a} → {b}: not run"));
                continue;
            };
            let (Some(va), Some(vb)) = ((r.get)(x), (r.get)(y)) else {
                continue;
            };
            let e = (r.err)(x).unwrap_or(0.0).hypot((r.err)(y).unwrap_or(0.0));
            let d = vb - va;
            text.push(format!("{a} → {b}: {d:+.2} ± {e:.2}"));
            let s = if d > 2.0 * e {
                1
            } else if d < -2.0 * e {
                -1
            } else {
                0
            };
            verdicts.push(match (s, expect) {
                (0, 0) => "agrees (no resolved change)".to_string(),
                (0, _) => "no resolved change".to_string(),
                (s, e) if s == e => "agrees".to_string(),
                (_, 0) => "disagrees: a resolved change".to_string(),
                _ => "disagrees: the other way".to_string(),
            });
        }
        ours.push((r.name.into(), text.join("; "), verdicts.join("; ")));
    }
    Comparison {
        source: source.into(),
        statement: statement.into(),
        published: published.into(),
        ours,
    }
}

/// The study's curve on our points: χ² per point under both readings, and
/// our own fit's.
fn master_curve(rows: &[StudyRow], mc: &MasterCurve) -> Comparison {
    let pts: Vec<&StudyRow> = rows
        .iter()
        .filter(|r| r.campaign != Campaign::A && r.is_complete())
        .collect();
    let mut seen = Vec::new();
    let mut ours = Vec::new();
    for (name, k) in [("interior peak", 1.0), ("ordered-pair reading (×2)", 2.0)] {
        let (mut chi2, mut n, mut sq) = (0.0, 0usize, 0.0);
        seen.clear();
        for r in &pts {
            let key = r.friction();
            if seen.contains(&key) {
                continue;
            }
            seen.push(key);
            let (Some(s), Some(y)) = (r.s_over_d, r.skew_max) else {
                continue;
            };
            let e = k * with_replicas(r.skew_max_err, r.peak_replica_sd, r.replicas)
                .unwrap_or(f64::NAN);
            let res = k * y - STUDY_CURVE.eval(s);
            chi2 += (res / e).powi(2);
            sq += res * res;
            n += 1;
        }
        ours.push((
            format!("study's curve, {name}"),
            format!(
                "{n} points, rms residual {:.4}",
                (sq / n.max(1) as f64).sqrt()
            ),
            format!("χ² per point {:.0}", chi2 / n.max(1) as f64),
        ));
    }
    if let Some(f) = &mc.power_law {
        ours.push((
            "our fit".into(),
            format!(
                "α = {:.3}, β = {:.3}, ζ = {:.3}, S0/d = {:.2}{}",
                f.alpha.value,
                f.beta.value,
                f.zeta.value,
                f.s0.value,
                if f.s0_at_bound { " (at its bound)" } else { "" }
            ),
            format!("χ²/dof {:.1}, rms {:.4}", f.chi2_reduced, f.rms),
        ));
    }
    Comparison {
        source: "Fig. 7".into(),
        statement: "excluding campaign A, the points collapse on α (S/d − S0/d)^β + ζ".into(),
        published: "α = 48.48, β = 0.0006689, ζ = −48.43, S0/d = 3.4".into(),
        ours,
    }
}

/// Every comparison, in the order of the study's text.
pub fn compare_with_study(rows: &[StudyRow], mc: &MasterCurve) -> Vec<Comparison> {
    vec![
        sliding_bound(rows),
        value_claim(
            rows,
            "Fig. 5",
            "rolling resistance (B_1): the peak reaches approximately 7 % of the pressure",
            &["B_1"],
            0.07,
        ),
        value_claim(
            rows,
            "Fig. 5",
            "torsion resistance (C_1): the peak only gets up to around 3 %",
            &["C_1"],
            0.03,
        ),
        value_claim(
            rows,
            "Fig. 6",
            "high rolling and torsion resistance (D_1, E_1): around 7 % of the pressure",
            &["D_1", "E_1"],
            0.07,
        ),
        ordering(
            rows,
            "Fig. 4",
            "S/d is smallest with no friction at all",
            "A_0.5 and A_1 wider than A_0",
            &[("A_0", "A_0.5"), ("A_0", "A_1")],
            1,
        ),
        ordering(
            rows,
            "Fig. 4",
            "rolling resistance widens the band slightly (B)",
            "B_1 wider than B_0",
            &[("B_0", "B_1")],
            1,
        ),
        ordering(
            rows,
            "Fig. 4",
            "torsion resistance has little effect on the width (C)",
            "C_1 as wide as C_0",
            &[("C_0", "C_1")],
            0,
        ),
        ordering(
            rows,
            "Fig. 4",
            "high rolling resistance widens the band (D, E, F)",
            "D_1, E_1, F_1 wider than A_0.5",
            &[("A_0.5", "D_1"), ("A_0.5", "E_1"), ("A_0.5", "F_1")],
            1,
        ),
        master_curve(rows, mc),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_study_curve_is_its_logarithmic_limit() {
        // β ≪ 1: α (x − x0)^β + ζ ≈ (α + ζ) + αβ ln(x − x0) = 0.05 + 0.0324 ln(x − 3.4)
        for x in [4.0, 5.0, 7.0, 9.0] {
            let log = 0.05 + 48.48 * 0.000_668_9 * (x - 3.4f64).ln();
            // the next term, α β² ln²(x − x0) / 2, is below 1e-4 here
            assert!((STUDY_CURVE.eval(x) - log).abs() < 1e-4, "{x}");
        }
        assert!(STUDY_CURVE.eval(3.4).is_nan());
    }

    #[test]
    fn a_value_agrees_within_the_factor_and_names_it_otherwise() {
        assert!(against(0.07, 0.0571).starts_with("agrees"));
        assert!(against(0.07, 0.0875).starts_with("agrees"));
        let low = against(0.07, 0.0264);
        assert!(low.starts_with("disagrees: ours lower"), "{low}");
        assert!(low.contains("2.65"), "{low}");
        assert!(against(0.03, 0.05).starts_with("disagrees: ours higher"));
        assert_eq!(against(0.03, 0.0), "no value");
    }
}
