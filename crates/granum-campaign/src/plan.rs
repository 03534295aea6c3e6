//! The expanded study: every named point of a preset or custom selection,
//! the distinct points in run order, which are still pending, their
//! directories and the plan as text.

use std::collections::HashMap;
use std::fmt;
use std::fs;
use std::path::{Path, PathBuf};

use super::campaigns::{Campaign, Preset};
use super::coef::{Coef, Friction};
use super::done::is_done;
use super::error::{io_err, CampaignError};
use super::points::{DistinctPoint, NamedPoint, BED_DIR, PARAMS_FILE};

/// Run priority of a value: endpoints first, then the middle, then the rest, so that
/// an interrupted study has every campaign's trend at coarse resolution.
fn value_level(v: Coef) -> u32 {
    match v.thousandths() {
        0 | 1000 => 0,
        500 => 1,
        200 | 800 => 2,
        _ => 3,
    }
}

/// The expanded study: every named point and the distinct points to run.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Plan {
    /// Label (preset name or `custom`).
    pub label: String,
    /// Every named point, by campaign then value.
    pub named: Vec<NamedPoint>,
    /// Distinct points in run order (see [`Plan::run_order`]).
    pub distinct: Vec<DistinctPoint>,
}

impl Plan {
    /// The plan of a preset.
    pub fn new(preset: Preset) -> Self {
        let values: Vec<(Campaign, Vec<Coef>)> = Campaign::ALL
            .into_iter()
            .map(|c| (c, preset.values(c)))
            .collect();
        Self::custom(preset.name(), &values)
    }

    /// A plan from explicit values per campaign (duplicates are dropped).
    pub fn custom(label: &str, values: &[(Campaign, Vec<Coef>)]) -> Self {
        let mut named: Vec<NamedPoint> = values
            .iter()
            .flat_map(|(c, vs)| vs.iter().map(|v| NamedPoint::new(*c, *v)))
            .collect();
        named.sort();
        named.dedup();
        let mut index: HashMap<Friction, usize> = HashMap::new();
        let mut distinct: Vec<DistinctPoint> = Vec::new();
        for p in &named {
            let f = p.friction();
            match index.get(&f) {
                Some(&i) => distinct[i].members.push(*p),
                None => {
                    index.insert(f, distinct.len());
                    distinct.push(DistinctPoint {
                        friction: f,
                        members: vec![*p],
                    });
                }
            }
        }
        // Run order: coarse-to-fine over every campaign, shared points first at a level.
        distinct.sort_by_key(|d| {
            let level = d.members.iter().map(|m| value_level(m.value)).min();
            let first = d.members[0];
            (level, !d.is_shared(), first.campaign, first.value)
        });
        Self {
            label: label.to_string(),
            named,
            distinct,
        }
    }

    /// Number of named points.
    pub fn named_count(&self) -> usize {
        self.named.len()
    }

    /// Number of distinct parameter sets.
    pub fn distinct_count(&self) -> usize {
        self.distinct.len()
    }

    /// The distinct points in the order to run them: values 0 and 1 of every campaign
    /// first, then 0.5, then 0.2 and 0.8, then the rest; within a level shared points
    /// first, then by campaign and value. An interrupted study thus already shows
    /// every campaign's trend.
    pub fn run_order(&self) -> &[DistinctPoint] {
        &self.distinct
    }

    /// The distinct point a named point maps to.
    pub fn distinct_of(&self, p: &NamedPoint) -> Option<&DistinctPoint> {
        let f = p.friction();
        self.distinct.iter().find(|d| d.friction == f)
    }

    /// The directory of a distinct point under the study directory.
    pub fn point_dir(&self, study_dir: &Path, d: &DistinctPoint) -> PathBuf {
        study_dir.join(d.dir_name())
    }

    /// Points whose products are missing, in run order.
    pub fn pending(&self, study_dir: &Path) -> Vec<&DistinctPoint> {
        self.distinct
            .iter()
            .filter(|d| !is_done(&self.point_dir(study_dir, d)))
            .collect()
    }

    /// The distinct points a selection asks for, in run order: those with a
    /// member among `points` or in one of `campaigns` (both empty: all).
    /// A named point or campaign the plan does not have is an error naming it
    /// and what the plan offers.
    pub fn select(
        &self,
        points: &[NamedPoint],
        campaigns: &[Campaign],
    ) -> Result<Vec<&DistinctPoint>, CampaignError> {
        for p in points {
            if !self.named.contains(p) {
                return Err(CampaignError::NotInPlan {
                    what: p.name(),
                    plan: self.label.clone(),
                    offered: self
                        .named
                        .iter()
                        .map(|n| n.name())
                        .collect::<Vec<_>>()
                        .join(", "),
                });
            }
        }
        for c in campaigns {
            if !self.named.iter().any(|n| n.campaign == *c) {
                return Err(CampaignError::NotInPlan {
                    what: format!("campaign {}", c.letter()),
                    plan: self.label.clone(),
                    offered: "campaigns A-F".into(),
                });
            }
        }
        let all = points.is_empty() && campaigns.is_empty();
        Ok(self
            .distinct
            .iter()
            .filter(|d| {
                all || d
                    .members
                    .iter()
                    .any(|m| points.contains(m) || campaigns.contains(&m.campaign))
            })
            .collect())
    }

    /// Creates every point directory with its `params.json` (rewritten only when its
    /// content differs). Returns the directories in run order.
    pub fn write_point_dirs(&self, study_dir: &Path) -> Result<Vec<PathBuf>, CampaignError> {
        self.write_point_dirs_with(study_dir, 0, false)
    }

    /// [`Self::write_point_dirs`] for replica `replica`, with every point's
    /// shear starting from the shared bed of `study_dir` when `shared_bed`.
    pub fn write_point_dirs_with(
        &self,
        study_dir: &Path,
        replica: u32,
        shared_bed: bool,
    ) -> Result<Vec<PathBuf>, CampaignError> {
        let mut out = Vec::with_capacity(self.distinct.len());
        for d in &self.distinct {
            let dir = self.point_dir(study_dir, d);
            fs::create_dir_all(&dir).map_err(io_err(&dir))?;
            let path = dir.join(PARAMS_FILE);
            let mut params = d.params();
            params.replica = replica;
            params.bed = shared_bed.then(|| format!("../{BED_DIR}/stage_fill.bin"));
            let json = params.to_json();
            if fs::read_to_string(&path).ok().as_deref() != Some(json.as_str()) {
                fs::write(&path, &json).map_err(io_err(&path))?;
            }
            out.push(dir);
        }
        Ok(out)
    }

    /// The plan as text for `--dry-run`: every named point with its directory, which
    /// are shared, how many distinct, and the run order.
    pub fn describe(&self) -> String {
        use fmt::Write;
        let mut s = String::new();
        let shared: Vec<&DistinctPoint> = self.distinct.iter().filter(|d| d.is_shared()).collect();
        let _ = writeln!(s, "study plan `{}`", self.label);
        let _ = writeln!(
            s,
            "{} named points, {} distinct parameter sets ({} shared by several names, {} runs saved)",
            self.named_count(),
            self.distinct_count(),
            shared.len(),
            self.named_count() - self.distinct_count()
        );
        for c in Campaign::ALL {
            let pts: Vec<&NamedPoint> = self.named.iter().filter(|p| p.campaign == c).collect();
            if pts.is_empty() {
                continue;
            }
            let _ = writeln!(
                s,
                "\ncampaign {c}: vary {} ({}), {} points",
                c.varied(),
                c.fixed(),
                pts.len()
            );
            for p in pts {
                let d = self
                    .distinct_of(p)
                    .expect("every named point has a distinct point");
                let others: Vec<String> = d
                    .members
                    .iter()
                    .filter(|m| *m != p)
                    .map(NamedPoint::name)
                    .collect();
                let note = if others.is_empty() {
                    String::new()
                } else {
                    format!("  shared with {}", others.join(", "))
                };
                let _ = writeln!(s, "  {:<8} {:<22}{note}", p.name(), d.dir_name());
            }
        }
        if !shared.is_empty() {
            let _ = writeln!(s, "\nshared parameter sets (run once):");
            for d in &shared {
                let _ = writeln!(s, "  {:<22} {}", d.dir_name(), d.names().join(" = "));
            }
        }
        let _ = writeln!(s, "\nrun order ({} runs):", self.distinct_count());
        for (i, d) in self.distinct.iter().enumerate() {
            let _ = writeln!(
                s,
                "  {:>3}. {:<22} {}",
                i + 1,
                d.dir_name(),
                d.names().join(", ")
            );
        }
        s
    }
}
