//! The study's findings, tested against the data of one study.
//!
//! Each finding of the published study is turned into a measurable effect
//! with an error, and a verdict by a rule fixed here in advance (never by the
//! value one expects): an effect is *resolved* when it differs from its
//! reference by more than [`K_SIGMA`] combined standard errors. The errors are
//! those of the table (block-average standard errors of each point, or the
//! replica spread where a study has replicas); they understate the scatter
//! when the band drifts more slowly than one block, which the report says.
//!
//! The findings (study, §conclusions):
//! - (a) sliding resistance alone gives almost no skew stress;
//! - (b) rolling resistance has the strongest effect on the skew stress,
//!   torsion a similar but smaller one;
//! - (c) the skew stress peaks where the shear band is and stays finite
//!   outside it, where the shear rate vanishes;
//! - (d) the resistances change the shear band width;
//! - (e) across campaigns B–F the peak skew stress grows with the band width
//!   along one master curve.

use serde::{Deserialize, Serialize};

use crate::fit::MasterCurve;
use crate::{Campaign, StudyRow};

/// Number of combined standard errors that make a difference resolved.
pub const K_SIGMA: f64 = 2.0;

/// "Almost no skew stress": campaign A's largest peak below this fraction of
/// the largest peak of campaigns B–F.
pub const ALMOST_NONE: f64 = 0.1;

/// What the data says of a finding.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// The effect is resolved and goes the way the finding says.
    Supports,
    /// The effect is resolved and goes the other way.
    Contradicts,
    /// The data exists but the effect is within the errors.
    CannotResolve,
    /// The points the test needs have not run.
    NoData,
}

impl Verdict {
    /// Words for the report.
    pub fn describe(self) -> &'static str {
        match self {
            Verdict::Supports => "supported",
            Verdict::Contradicts => "contradicted",
            Verdict::CannotResolve => "cannot be resolved",
            Verdict::NoData => "no data",
        }
    }
}

/// One finding with its test.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Finding {
    /// `a` .. `e`.
    pub key: char,
    /// The study's claim.
    pub claim: String,
    /// How it is measured here (quantities, rule).
    pub test: String,
    /// The numbers measured, with their errors.
    pub measured: String,
    /// The verdict.
    pub verdict: Verdict,
}

/// A value with its standard error (None: unknown).
#[derive(Debug, Clone, Copy)]
struct Val {
    v: f64,
    e: Option<f64>,
}

impl Val {
    fn minus(self, o: Val) -> Val {
        Val {
            v: self.v - o.v,
            e: match (self.e, o.e) {
                (Some(a), Some(b)) => Some(a.hypot(b)),
                _ => None,
            },
        }
    }
    /// +1 / −1 when resolved above / below zero, 0 when within the errors,
    /// None without an error.
    fn sign(self) -> Option<i32> {
        let e = self.e?;
        Some(if self.v > K_SIGMA * e {
            1
        } else if self.v < -K_SIGMA * e {
            -1
        } else {
            0
        })
    }
    fn text(self, digits: usize) -> String {
        match self.e {
            Some(e) => format!("{:.*} ± {:.*}", digits, self.v, digits, e),
            None => format!("{:.*} (no error)", digits, self.v),
        }
    }
}

/// Which measure of the table a test uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Measure {
    /// The time-averaged fields (the study's literal procedure).
    TimeAveraged,
    /// The centre-aligned average of the blocks.
    Aligned,
}

impl Measure {
    fn describe(self) -> &'static str {
        match self {
            Measure::TimeAveraged => "time-averaged fields",
            Measure::Aligned => "centre-aligned average",
        }
    }
    fn width(self, r: &StudyRow) -> Option<Val> {
        let (v, e) = match self {
            Measure::TimeAveraged => (r.s_over_d, r.s_over_d_err),
            Measure::Aligned => (r.s_aligned, r.s_aligned_err),
        };
        let sd = match self {
            Measure::TimeAveraged => r.s_replica_sd,
            Measure::Aligned => r.s_aligned_replica_sd,
        };
        v.filter(|v| v.is_finite()).map(|v| Val {
            v,
            e: with_replicas(e, sd, r.replicas),
        })
    }
    fn peak(self, r: &StudyRow) -> Option<Val> {
        let (v, e) = match self {
            Measure::TimeAveraged => (r.skew_max, r.skew_max_err),
            Measure::Aligned => (r.skew_aligned, r.skew_aligned_err),
        };
        let sd = match self {
            Measure::TimeAveraged => r.peak_replica_sd,
            Measure::Aligned => r.peak_aligned_replica_sd,
        };
        v.filter(|v| v.is_finite()).map(|v| Val {
            v,
            e: with_replicas(e, sd, r.replicas),
        })
    }
}

/// The error of a mean over replicas: the larger of the block error of the
/// mean and the replicas' standard error sd/√K (the replicas also see the
/// scatter that blocks of one run miss).
pub fn with_replicas(block: Option<f64>, sd: Option<f64>, k: Option<f64>) -> Option<f64> {
    match (sd, k) {
        (Some(sd), Some(k)) if k > 1.0 => Some(block.unwrap_or(0.0).max(sd / k.sqrt())),
        _ => block,
    }
}

/// The finished row named `name`.
pub(crate) fn row<'a>(rows: &'a [StudyRow], name: &str) -> Option<&'a StudyRow> {
    rows.iter().find(|r| r.name == name && r.is_complete())
}

/// The finished rows of campaign `c`, by the varied value.
pub(crate) fn campaign_rows(rows: &[StudyRow], c: Campaign) -> Vec<&StudyRow> {
    let mut v: Vec<&StudyRow> = rows
        .iter()
        .filter(|r| r.campaign == c && r.is_complete())
        .collect();
    v.sort_by_key(|r| r.value);
    v
}

/// Runs every test on the table. `fit` is the master-curve fit of the same rows.
pub fn findings(rows: &[StudyRow], fit: &MasterCurve, measure: Measure) -> Vec<Finding> {
    vec![
        sliding_alone(rows, measure),
        rolling_vs_torsion(rows, measure),
        peak_in_band(rows),
        band_width_changes(rows, measure),
        master_curve(rows, fit, measure),
    ]
}

fn finding(key: char, claim: &str, test: String, measured: String, verdict: Verdict) -> Finding {
    Finding {
        key,
        claim: claim.to_string(),
        test,
        measured,
        verdict,
    }
}

fn sliding_alone(rows: &[StudyRow], m: Measure) -> Finding {
    let claim = "sliding resistance alone gives almost no skew stress";
    let test = format!(
        "ratio of campaign A's largest peak √K2/p to the largest peak of campaigns B-F ({}); \
         supported when it lies below {ALMOST_NONE} by more than {K_SIGMA} standard errors, \
         contradicted when above it by as much",
        m.describe()
    );
    let best = |it: &mut dyn Iterator<Item = &StudyRow>| -> Option<(String, Val)> {
        it.filter_map(|r| m.peak(r).map(|v| (r.name.clone(), v)))
            .max_by(|a, b| a.1.v.total_cmp(&b.1.v))
    };
    let a = best(
        &mut rows
            .iter()
            .filter(|r| r.campaign == Campaign::A && r.is_complete()),
    );
    let bf = best(
        &mut rows
            .iter()
            .filter(|r| r.campaign != Campaign::A && r.is_complete()),
    );
    let (Some((an, av)), Some((bn, bv))) = (a, bf) else {
        return finding(
            'a',
            claim,
            test,
            "needs points of campaign A and of B-F".into(),
            Verdict::NoData,
        );
    };
    if bv.v <= 0.0 {
        return finding(
            'a',
            claim,
            test,
            format!("largest B-F peak {} is not positive", bv.text(4)),
            Verdict::CannotResolve,
        );
    }
    // ratio q = A / B with first-order error propagation:
    // σ_q² = (σ_A / B)² + (q σ_B / B)²
    let ratio = av.v / bv.v;
    let r = Val {
        v: ratio,
        e: match (av.e, bv.e) {
            (Some(ea), Some(eb)) => Some((ea / bv.v).hypot(ratio * eb / bv.v)),
            _ => None,
        },
    };
    let verdict = match (Val {
        v: ALMOST_NONE,
        e: Some(0.0),
    })
    .minus(r)
    .sign()
    {
        Some(1) => Verdict::Supports,
        Some(-1) => Verdict::Contradicts,
        Some(_) => Verdict::CannotResolve,
        None => Verdict::CannotResolve,
    };
    finding(
        'a',
        claim,
        test,
        format!(
            "A peak {} ({an}), B-F peak {} ({bn}), ratio {}",
            av.text(4),
            bv.text(4),
            r.text(3)
        ),
        verdict,
    )
}

fn rolling_vs_torsion(rows: &[StudyRow], m: Measure) -> Finding {
    let claim = "rolling resistance has the strongest effect on the skew stress, torsion a similar but smaller one";
    let test = format!(
        "effects Δ_r = peak(B_1) − peak(B_0) and Δ_t = peak(C_1) − peak(C_0) ({}); supported when \
         Δ_t > 0 and Δ_r − Δ_t > 0, each by more than {K_SIGMA} standard errors; contradicted \
         when Δ_t − Δ_r > 0 by as much",
        m.describe()
    );
    let get = |n: &str| row(rows, n).and_then(|r| m.peak(r));
    let (Some(b1), Some(b0), Some(c1), Some(c0)) = (get("B_1"), get("B_0"), get("C_1"), get("C_0"))
    else {
        return finding(
            'b',
            claim,
            test,
            "needs B_0, B_1, C_0 and C_1".into(),
            Verdict::NoData,
        );
    };
    let dr = b1.minus(b0);
    let dt = c1.minus(c0);
    let gap = dr.minus(dt);
    let verdict = match (dt.sign(), gap.sign()) {
        (_, Some(-1)) => Verdict::Contradicts,
        (Some(1), Some(1)) => Verdict::Supports,
        (Some(-1), _) => Verdict::Contradicts,
        _ => Verdict::CannotResolve,
    };
    finding(
        'b',
        claim,
        test,
        format!(
            "Δ_r = {}, Δ_t = {}, Δ_r − Δ_t = {}",
            dr.text(4),
            dt.text(4),
            gap.text(4)
        ),
        verdict,
    )
}

fn peak_in_band(rows: &[StudyRow]) -> Finding {
    let claim = "the skew stress peaks where the shear band is and stays finite outside it";
    let test = format!(
        "for every point of campaigns B-F whose peak is resolved (> {K_SIGMA} errors): does the \
         interior peak lie between the band edges (a point of several beds counts by the fraction \
         of its beds whose peak does), and is the mean √K2/p at least one band width from the \
         centre resolved above zero? Supported when all such points say yes to both; \
         contradicted when most peaks lie outside the band or most outside values are not above \
         zero; time-averaged fields"
    );
    let mut n = 0;
    // a point of several beds counts by the fraction of its beds whose peak
    // lies inside the band (one half for two beds that disagree): all of
    // them for a yes, none for a no
    let mut in_band = 0.0;
    let mut split = Vec::new();
    let mut outside_finite = 0;
    let mut outside_known = 0;
    let mut ratios = Vec::new();
    for r in rows
        .iter()
        .filter(|r| r.campaign != Campaign::A && r.is_complete())
    {
        let Some(p) = Measure::TimeAveraged.peak(r) else {
            continue;
        };
        if p.sign() != Some(1) {
            continue;
        }
        // each distinct point once
        if rows
            .iter()
            .take_while(|o| !std::ptr::eq(*o, r))
            .any(|o| o.campaign != Campaign::A && o.friction() == r.friction() && o.is_complete())
        {
            continue;
        }
        n += 1;
        let f = r.skew_peak_in_band.unwrap_or(0.0);
        in_band += f;
        if f > 0.0 && f < 1.0 {
            split.push(format!(
                "{} {:.0} of {:.0} beds",
                r.name,
                f * r.replicas.unwrap_or(1.0),
                r.replicas.unwrap_or(1.0)
            ));
        }
        if let Some(o) = r.skew_outside {
            outside_known += 1;
            let ov = Val {
                v: o,
                e: r.skew_outside_err,
            };
            if ov.sign() == Some(1) {
                outside_finite += 1;
            }
            ratios.push((r.name.clone(), o / p.v));
        }
    }
    if n == 0 {
        return finding(
            'c',
            claim,
            test,
            "no point of B-F with a resolved peak".into(),
            Verdict::NoData,
        );
    }
    let verdict = if in_band == n as f64 && outside_known == n && outside_finite == n {
        Verdict::Supports
    } else if 2.0 * in_band < n as f64 || (outside_known > 0 && 2 * outside_finite < outside_known)
    {
        Verdict::Contradicts
    } else {
        Verdict::CannotResolve
    };
    let ratio_text = ratios
        .iter()
        .map(|(n, q)| format!("{n} {q:.2}"))
        .collect::<Vec<_>>()
        .join(", ");
    finding(
        'c',
        claim,
        test,
        format!(
            "{} of {n} peaks inside the band{}; outside value resolved above zero in \
             {outside_finite} of {outside_known}; outside / peak: {ratio_text}",
            count_text(in_band),
            if split.is_empty() {
                String::new()
            } else {
                format!(" (split: {})", split.join(", "))
            }
        ),
        verdict,
    )
}

/// A count that may hold halves (a point whose beds disagree).
fn count_text(x: f64) -> String {
    if (x - x.round()).abs() < 1e-9 {
        format!("{x:.0}")
    } else {
        format!("{x:.1}")
    }
}

fn band_width_changes(rows: &[StudyRow], m: Measure) -> Finding {
    let claim = "the resistances change the shear band width";
    let test = format!(
        "per campaign, ΔS/d = S/d at the largest value − S/d at the smallest ({}); a change is \
         resolved beyond {K_SIGMA} standard errors; supported when at least one campaign has a \
         resolved change (sliding counts: campaign A varies μ_s), cannot be resolved when none has",
        m.describe()
    );
    let mut parts = Vec::new();
    let mut any = false;
    let mut known = false;
    for c in Campaign::ALL {
        let rs = campaign_rows(rows, c);
        let (Some(lo), Some(hi)) = (rs.first(), rs.last()) else {
            continue;
        };
        if lo.value == hi.value {
            continue;
        }
        let (Some(a), Some(b)) = (m.width(lo), m.width(hi)) else {
            continue;
        };
        let d = b.minus(a);
        let word = match d.sign() {
            Some(1) => "wider",
            Some(-1) => "narrower",
            Some(_) => "within errors",
            None => "no error",
        };
        known = true;
        if matches!(d.sign(), Some(1) | Some(-1)) {
            any = true;
        }
        parts.push(format!(
            "{}: {} → {}: {} ({word})",
            c.letter(),
            lo.name,
            hi.name,
            d.text(2)
        ));
    }
    let verdict = if !known {
        Verdict::NoData
    } else if any {
        Verdict::Supports
    } else {
        Verdict::CannotResolve
    };
    finding('d', claim, test, parts.join("; "), verdict)
}

/// Spearman rank correlation of (x, y).
fn spearman(pairs: &[(f64, f64)]) -> f64 {
    let rank = |v: Vec<f64>| -> Vec<f64> {
        let mut idx: Vec<usize> = (0..v.len()).collect();
        idx.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
        let mut r = vec![0.0; v.len()];
        let mut i = 0;
        while i < idx.len() {
            let mut j = i;
            while j + 1 < idx.len() && v[idx[j + 1]] == v[idx[i]] {
                j += 1;
            }
            let avg = 0.5 * (i + j) as f64;
            for k in i..=j {
                r[idx[k]] = avg;
            }
            i = j + 1;
        }
        r
    };
    let rx = rank(pairs.iter().map(|p| p.0).collect());
    let ry = rank(pairs.iter().map(|p| p.1).collect());
    let n = rx.len() as f64;
    let mx = rx.iter().sum::<f64>() / n;
    let my = ry.iter().sum::<f64>() / n;
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (a, b) in rx.iter().zip(&ry) {
        sxy += (a - mx) * (b - my);
        sxx += (a - mx).powi(2);
        syy += (b - my).powi(2);
    }
    if sxx == 0.0 || syy == 0.0 {
        0.0
    } else {
        sxy / (sxx * syy).sqrt()
    }
}

fn master_curve(rows: &[StudyRow], fit: &MasterCurve, m: Measure) -> Finding {
    let claim = "across campaigns B-F the peak skew stress grows with the band width along one master curve";
    let test = format!(
        "Spearman rank correlation ρ of peak √K2/p against S/d over the distinct points of B-F \
         ({}), resolved when |ρ| > {K_SIGMA}/√(n−1); and the fit α (S/d − S0/d)^β + ζ: bounded \
         (S0 not on its bound), every parameter error below its value, χ²/dof ≤ 3. Supported \
         when ρ > 0 is resolved and the fit is bounded; contradicted when ρ < 0 is resolved",
        m.describe()
    );
    let mut pairs: Vec<(f64, f64)> = Vec::new();
    let mut seen = Vec::new();
    for r in rows
        .iter()
        .filter(|r| r.campaign != Campaign::A && r.is_complete())
    {
        if seen.contains(&r.friction()) {
            continue;
        }
        if let (Some(x), Some(y)) = (m.width(r), m.peak(r)) {
            seen.push(r.friction());
            pairs.push((x.v, y.v));
        }
    }
    if pairs.len() < 3 {
        return finding(
            'e',
            claim,
            test,
            format!("{} distinct points of B-F, at least 3 needed", pairs.len()),
            Verdict::NoData,
        );
    }
    let rho = spearman(&pairs);
    let limit = K_SIGMA / ((pairs.len() - 1) as f64).sqrt();
    let fit_text;
    let bounded = match &fit.power_law {
        Some(f) => {
            let ok_errs = [&f.alpha, &f.beta, &f.zeta, &f.s0]
                .iter()
                .all(|p| p.stderr.is_finite() && p.stderr < p.value.abs());
            let b = !f.s0_at_bound && ok_errs && f.chi2_reduced <= 3.0;
            fit_text = format!(
                "α = {:.4} ± {:.4}, β = {:.2} ± {:.2}, ζ = {:.4} ± {:.4}, S0/d = {:.2} ± {:.2}{}, χ²/dof = {:.2}: {}",
                f.alpha.value,
                f.alpha.stderr,
                f.beta.value,
                f.beta.stderr,
                f.zeta.value,
                f.zeta.stderr,
                f.s0.value,
                f.s0.stderr,
                if f.s0_at_bound { " (on its bound)" } else { "" },
                f.chi2_reduced,
                if b { "bounded" } else { "degenerate or poor" }
            );
            b
        }
        None => {
            fit_text = format!(
                "no power-law fit ({})",
                fit.power_law_error.as_deref().unwrap_or("not attempted")
            );
            false
        }
    };
    let verdict = if rho < -limit {
        Verdict::Contradicts
    } else if rho > limit && bounded {
        Verdict::Supports
    } else {
        Verdict::CannotResolve
    };
    finding(
        'e',
        claim,
        test,
        format!(
            "ρ = {rho:.2} over {} points (resolved beyond ±{limit:.2}); {fit_text}",
            pairs.len()
        ),
        verdict,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spearman_of_monotone_and_reversed_data() {
        let up: Vec<(f64, f64)> = (0..6).map(|i| (i as f64, (i * i) as f64)).collect();
        assert!((spearman(&up) - 1.0).abs() < 1e-12);
        let down: Vec<(f64, f64)> = (0..6).map(|i| (i as f64, -(i as f64))).collect();
        assert!((spearman(&down) + 1.0).abs() < 1e-12);
    }

    #[test]
    fn a_difference_is_resolved_only_beyond_the_errors() {
        let a = Val {
            v: 1.0,
            e: Some(0.1),
        };
        let b = Val {
            v: 1.2,
            e: Some(0.1),
        };
        assert_eq!(b.minus(a).sign(), Some(0)); // 0.2 < 2 * 0.141
        let c = Val {
            v: 1.4,
            e: Some(0.1),
        };
        assert_eq!(c.minus(a).sign(), Some(1));
        assert_eq!(a.minus(c).sign(), Some(-1));
        assert_eq!(Val { v: 1.0, e: None }.sign(), None);
    }
}
