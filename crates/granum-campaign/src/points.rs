//! Single parameter points: a named point such as `A_0.5`, a distinct
//! parameter set shared by several names, and the `params.json` that a point
//! directory holds.

use std::fmt;
use std::fs;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::campaigns::Campaign;
use super::coef::{Coef, Friction};
use super::error::{io_err, CampaignError};

/// File with a point's parameters.
pub use granum_run::rundir::PARAMS as PARAMS_FILE;

/// A named point of a campaign, e.g. `B_1`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct NamedPoint {
    /// Campaign.
    pub campaign: Campaign,
    /// Value of the varied resistance.
    pub value: Coef,
}

impl NamedPoint {
    /// A named point.
    pub fn new(campaign: Campaign, value: Coef) -> Self {
        Self { campaign, value }
    }

    /// `A_0.5`.
    pub fn name(&self) -> String {
        format!("{}_{}", self.campaign.letter(), self.value)
    }

    /// Its parameters.
    pub fn friction(&self) -> Friction {
        self.campaign.friction(self.value)
    }

    /// Parses `A_0.5`.
    pub fn parse(s: &str) -> Result<Self, CampaignError> {
        let bad = || CampaignError::Name(s.to_string());
        let (c, v) = s.split_once('_').ok_or_else(bad)?;
        let mut chars = c.chars();
        let campaign = match (chars.next(), chars.next()) {
            (Some(l), None) => Campaign::from_letter(l).ok_or_else(bad)?,
            _ => return Err(bad()),
        };
        Ok(Self::new(campaign, v.parse().map_err(|_| bad())?))
    }
}

impl fmt::Display for NamedPoint {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.name())
    }
}

/// A distinct parameter set, run once, with the named points it stands for.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DistinctPoint {
    /// Its parameters.
    pub friction: Friction,
    /// The named points sharing it, in plan order.
    pub members: Vec<NamedPoint>,
}

impl DistinctPoint {
    /// Directory name.
    pub fn dir_name(&self) -> String {
        self.friction.dir_name()
    }

    /// Names of the members.
    pub fn names(&self) -> Vec<String> {
        self.members.iter().map(NamedPoint::name).collect()
    }

    /// Whether several named points share it.
    pub fn is_shared(&self) -> bool {
        self.members.len() > 1
    }

    /// The `params.json` content.
    pub fn params(&self) -> PointParams {
        PointParams {
            schema_version: 1,
            mu_s: self.friction.mu_s,
            mu_r: self.friction.mu_r,
            mu_t: self.friction.mu_t,
            dir: self.dir_name(),
            names: self.names(),
            replica: 0,
            bed: None,
        }
    }
}

/// Content of a point's `params.json`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct PointParams {
    /// Layout version (1).
    pub schema_version: u32,
    /// μ_s.
    pub mu_s: Coef,
    /// μ_r.
    pub mu_r: Coef,
    /// μ_t.
    pub mu_t: Coef,
    /// The directory name (derived from the parameters).
    pub dir: String,
    /// Named points that share this run.
    pub names: Vec<String>,
    /// Replica index: 0 is the study's own run; replica r runs with seed
    /// + r (fresh walls and fill).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub replica: u32,
    /// Shared bed: the stage file the shear starts from, relative to the
    /// point directory (None: the point makes its own walls and fill).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bed: Option<String>,
}

fn is_zero(v: &u32) -> bool {
    *v == 0
}

/// Directory of the shared bed of a study (or replica) directory.
pub const BED_DIR: &str = "_bed";

/// The study directory of replica `r` (0: the study directory itself).
pub fn replica_dir(study_dir: &Path, r: u32) -> PathBuf {
    if r == 0 {
        study_dir.to_path_buf()
    } else {
        study_dir.join(format!("replica_{}", r + 1))
    }
}

impl PointParams {
    /// The parameters.
    pub fn friction(&self) -> Friction {
        Friction::new(self.mu_s, self.mu_r, self.mu_t)
    }

    /// Pretty JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("PointParams serialises") + "\n"
    }

    /// Parses JSON.
    pub fn from_json(s: &str) -> Result<Self, serde_json::Error> {
        serde_json::from_str(s)
    }

    /// Reads `dir/params.json`.
    pub fn read(dir: &Path) -> Result<Self, CampaignError> {
        let path = dir.join(PARAMS_FILE);
        let s = fs::read_to_string(&path).map_err(io_err(&path))?;
        Self::from_json(&s).map_err(|source| CampaignError::Json {
            path: path.display().to_string(),
            source,
        })
    }
}
