//! The parameter study as data: Table 1 of docs/study.md (docs/physics.md §3.7), presets, the
//! expansion into named and distinct parameter points, point directories with their
//! `params.json`, resume logic and the results table `study.csv`.
//!
//! | campaign | mu_s   | mu_r   | mu_t        |
//! |----------|--------|--------|-------------|
//! | A        | [0, 1] | 0      | 0           |
//! | B        | 0.5    | [0, 1] | 0           |
//! | C        | 0.5    | 0      | [0, 1]      |
//! | D        | 0.5    | [0, 1] | 10          |
//! | E        | 0.5    | 10     | [0, 1]      |
//! | F        | 0.5    | [0, 1] | mu_t = mu_r |
//!
//! Coefficients are exact decimals ([`Coef`], integer thousandths), so `0.3` from a
//! campaign range and `0.3` read back from a directory name or `params.json` are the
//! same point; no f64 arithmetic decides identity. A named point is `A_0.5` (campaign
//! letter, value without trailing zeros); a distinct point is a friction triple
//! ([`Friction`]) shared by all names that map to it (A_0.5 = B_0 = C_0 = F_0) and run
//! once, in the directory `ms0.5_mr0_mt0`.

use std::collections::HashMap;
use std::fmt;
use std::fs;
use std::io;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::analysis::Metrics;

/// File with a point's parameters.
pub const PARAMS_FILE: &str = "params.json";
/// File with a point's analysis products.
pub const METRICS_FILE: &str = "metrics.json";
/// Marker written last, when the point's products are complete.
pub const DONE_MARKER: &str = "done";
/// The results table.
pub const STUDY_CSV: &str = "study.csv";

/// Errors of names, values and files of the study.
#[derive(Debug, thiserror::Error)]
pub enum CampaignError {
    /// A coefficient string is not an exact decimal with at most 3 decimals.
    #[error("`{0}` is not a friction coefficient (a non-negative decimal with at most 3 decimals, e.g. 0.5 or 10)")]
    Coef(String),
    /// A run name is not `<campaign>_<value>`.
    #[error("`{0}` is not a run name like `A_0.5`")]
    Name(String),
    /// A directory name is not `ms.._mr.._mt..`.
    #[error("`{0}` is not a point directory name like `ms0.5_mr0_mt10`")]
    DirName(String),
    /// A preset name is unknown.
    #[error("unknown preset `{0}` (expected smoke, quick or paper)")]
    Preset(String),
    /// A selected point or campaign is not in the plan.
    #[error("{what} is not in the {plan} plan (it has {offered})")]
    NotInPlan {
        /// The point or campaign asked for.
        what: String,
        /// The plan's label.
        plan: String,
        /// What the plan has.
        offered: String,
    },
    /// The CSV table is malformed.
    #[error("{path}: line {line}: {msg}")]
    Csv {
        /// File (or `<string>`).
        path: String,
        /// 1-based line.
        line: usize,
        /// What is wrong.
        msg: String,
    },
    /// JSON (de)serialisation failed.
    #[error("{path}: {source}")]
    Json {
        /// File.
        path: String,
        /// Cause.
        source: serde_json::Error,
    },
    /// File system error.
    #[error("{path}: {source}")]
    Io {
        /// File or directory.
        path: String,
        /// Cause.
        source: io::Error,
    },
}

fn io_err(path: &Path) -> impl FnOnce(io::Error) -> CampaignError + '_ {
    move |source| CampaignError::Io {
        path: path.display().to_string(),
        source,
    }
}

/// A friction coefficient as an exact decimal: an integer number of thousandths.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
pub struct Coef(u32);

impl Coef {
    /// 0.
    pub const ZERO: Coef = Coef(0);

    /// From thousandths: `Coef::from_thousandths(500)` is 0.5.
    pub const fn from_thousandths(t: u32) -> Self {
        Coef(t)
    }

    /// From tenths: `Coef::from_tenths(5)` is 0.5.
    pub const fn from_tenths(t: u32) -> Self {
        Coef(t * 100)
    }

    /// From an integer.
    pub const fn from_int(v: u32) -> Self {
        Coef(v * 1000)
    }

    /// The value in thousandths.
    pub const fn thousandths(self) -> u32 {
        self.0
    }

    /// The nearest f64 (0.1 gives the f64 literal 0.1).
    pub fn as_f64(self) -> f64 {
        self.0 as f64 / 1000.0
    }

    /// The coefficient equal to `v` to within 1e-9 of a thousandth, if any.
    pub fn from_f64(v: f64) -> Option<Self> {
        let t = v * 1000.0;
        let r = t.round();
        ((t - r).abs() <= 1e-6 && (0.0..=u32::MAX as f64).contains(&r)).then_some(Coef(r as u32))
    }
}

impl fmt::Display for Coef {
    /// Decimal without trailing zeros: 0, 0.5, 1, 10, 0.25.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (int, frac) = (self.0 / 1000, self.0 % 1000);
        if frac == 0 {
            return write!(f, "{int}");
        }
        let digits = format!("{frac:03}");
        write!(f, "{int}.{}", digits.trim_end_matches('0'))
    }
}

impl FromStr for Coef {
    type Err = CampaignError;

    /// Exact decimal parse: `0.5`, `10`, `0.25`, `1.000` (no exponent, no sign).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let bad = || CampaignError::Coef(s.to_string());
        let (int, frac) = match s.split_once('.') {
            Some((i, f)) => (i, f),
            None => (s, ""),
        };
        if int.is_empty() || !int.bytes().all(|b| b.is_ascii_digit()) {
            return Err(bad());
        }
        if !frac.bytes().all(|b| b.is_ascii_digit()) || (s.contains('.') && frac.is_empty()) {
            return Err(bad());
        }
        let (kept, rest) = frac.split_at(frac.len().min(3));
        if rest.bytes().any(|b| b != b'0') {
            return Err(bad());
        }
        let int: u64 = int.parse().map_err(|_| bad())?;
        let mut f: u64 = 0;
        for (i, b) in kept.bytes().enumerate() {
            f += u64::from(b - b'0') * 10u64.pow(2 - i as u32);
        }
        let t = int
            .checked_mul(1000)
            .and_then(|v| v.checked_add(f))
            .ok_or_else(bad)?;
        u32::try_from(t).map(Coef).map_err(|_| bad())
    }
}

impl Serialize for Coef {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_f64(self.as_f64())
    }
}

impl<'de> Deserialize<'de> for Coef {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Raw {
            Num(f64),
            Str(String),
        }
        match Raw::deserialize(d)? {
            Raw::Num(v) => Coef::from_f64(v).ok_or_else(|| {
                serde::de::Error::custom(format!("{v} is not a non-negative multiple of 0.001"))
            }),
            Raw::Str(s) => s.parse().map_err(serde::de::Error::custom),
        }
    }
}

/// The three contact resistances of a parameter point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct Friction {
    /// Sliding friction μ_s.
    pub mu_s: Coef,
    /// Rolling resistance μ_r.
    pub mu_r: Coef,
    /// Torsion resistance μ_t.
    pub mu_t: Coef,
}

impl Friction {
    /// A friction triple.
    pub const fn new(mu_s: Coef, mu_r: Coef, mu_t: Coef) -> Self {
        Self { mu_s, mu_r, mu_t }
    }

    /// The directory name, e.g. `ms0.5_mr0_mt10`.
    pub fn dir_name(&self) -> String {
        format!("ms{}_mr{}_mt{}", self.mu_s, self.mu_r, self.mu_t)
    }

    /// Parses a directory name made by [`Friction::dir_name`].
    pub fn from_dir_name(s: &str) -> Result<Self, CampaignError> {
        let bad = || CampaignError::DirName(s.to_string());
        let mut it = s.split('_');
        let mut next = |prefix: &str| -> Result<Coef, CampaignError> {
            it.next()
                .and_then(|p| p.strip_prefix(prefix))
                .ok_or_else(bad)?
                .parse()
                .map_err(|_| bad())
        };
        let f = Friction::new(next("ms")?, next("mr")?, next("mt")?);
        if it.next().is_some() {
            return Err(bad());
        }
        Ok(f)
    }
}

impl fmt::Display for Friction {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "mu_s = {}, mu_r = {}, mu_t = {}",
            self.mu_s, self.mu_r, self.mu_t
        )
    }
}

/// A campaign of Table 1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Campaign {
    /// μ_s varies; μ_r = μ_t = 0.
    A,
    /// μ_r varies; μ_s = 0.5, μ_t = 0.
    B,
    /// μ_t varies; μ_s = 0.5, μ_r = 0.
    C,
    /// μ_r varies; μ_s = 0.5, μ_t = 10.
    D,
    /// μ_t varies; μ_s = 0.5, μ_r = 10.
    E,
    /// μ_r = μ_t varies; μ_s = 0.5.
    F,
}

impl Campaign {
    /// All six, in order.
    pub const ALL: [Campaign; 6] = [
        Campaign::A,
        Campaign::B,
        Campaign::C,
        Campaign::D,
        Campaign::E,
        Campaign::F,
    ];

    /// The letter.
    pub fn letter(self) -> char {
        match self {
            Campaign::A => 'A',
            Campaign::B => 'B',
            Campaign::C => 'C',
            Campaign::D => 'D',
            Campaign::E => 'E',
            Campaign::F => 'F',
        }
    }

    /// From the letter (upper case).
    pub fn from_letter(c: char) -> Option<Self> {
        Campaign::ALL.into_iter().find(|k| k.letter() == c)
    }

    /// Position in [`Campaign::ALL`] (0 for A), e.g. for a colour per campaign.
    pub fn index(self) -> usize {
        self as usize
    }

    /// The parameter point for the varied value `v` (Table 1).
    pub fn friction(self, v: Coef) -> Friction {
        let half = Coef::from_tenths(5);
        let ten = Coef::from_int(10);
        let z = Coef::ZERO;
        match self {
            Campaign::A => Friction::new(v, z, z),
            Campaign::B => Friction::new(half, v, z),
            Campaign::C => Friction::new(half, z, v),
            Campaign::D => Friction::new(half, v, ten),
            Campaign::E => Friction::new(half, ten, v),
            Campaign::F => Friction::new(half, v, v),
        }
    }

    /// The varied resistance, for axis labels (`mu_s`, `mu_r`, `mu_t`, `mu_r = mu_t`).
    pub fn varied(self) -> &'static str {
        match self {
            Campaign::A => "mu_s",
            Campaign::B | Campaign::D => "mu_r",
            Campaign::C | Campaign::E => "mu_t",
            Campaign::F => "mu_r = mu_t",
        }
    }

    /// The fixed resistances, in words.
    pub fn fixed(self) -> &'static str {
        match self {
            Campaign::A => "mu_r = 0, mu_t = 0",
            Campaign::B => "mu_s = 0.5, mu_t = 0",
            Campaign::C => "mu_s = 0.5, mu_r = 0",
            Campaign::D => "mu_s = 0.5, mu_t = 10",
            Campaign::E => "mu_s = 0.5, mu_r = 10",
            Campaign::F => "mu_s = 0.5",
        }
    }
}

impl fmt::Display for Campaign {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.letter())
    }
}

/// How many values per campaign.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Preset {
    /// 4 points: A_0, A_1, B_1, C_1.
    Smoke,
    /// 0, 0.5, 1 in every campaign: 18 named, 15 distinct.
    Quick,
    /// 0, 0.1, …, 1 in every campaign: 66 named, 63 distinct.
    Paper,
}

impl Preset {
    /// All presets.
    pub const ALL: [Preset; 3] = [Preset::Smoke, Preset::Quick, Preset::Paper];

    /// The name (`smoke`, `quick`, `paper`).
    pub fn name(self) -> &'static str {
        match self {
            Preset::Smoke => "smoke",
            Preset::Quick => "quick",
            Preset::Paper => "paper",
        }
    }

    /// The cell preset of this study preset (the same name).
    pub fn cell(self) -> granum_io::scenario::Preset {
        use granum_io::scenario::Preset as Cell;
        match self {
            Preset::Smoke => Cell::Smoke,
            Preset::Quick => Cell::Quick,
            Preset::Paper => Cell::Paper,
        }
    }

    /// The study preset of a cell preset (the same name).
    pub fn of_cell(cell: granum_io::scenario::Preset) -> Self {
        use granum_io::scenario::Preset as Cell;
        match cell {
            Cell::Smoke => Preset::Smoke,
            Cell::Quick => Preset::Quick,
            Cell::Paper => Preset::Paper,
        }
    }

    /// The varied values of `c` in this preset, ascending.
    pub fn values(self, c: Campaign) -> Vec<Coef> {
        match self {
            Preset::Paper => (0..=10).map(Coef::from_tenths).collect(),
            Preset::Quick => [0, 5, 10].into_iter().map(Coef::from_tenths).collect(),
            Preset::Smoke => match c {
                Campaign::A => vec![Coef::ZERO, Coef::from_int(1)],
                Campaign::B | Campaign::C => vec![Coef::from_int(1)],
                _ => vec![],
            },
        }
    }
}

impl FromStr for Preset {
    type Err = CampaignError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Preset::ALL
            .into_iter()
            .find(|p| p.name() == s)
            .ok_or_else(|| CampaignError::Preset(s.to_string()))
    }
}

impl fmt::Display for Preset {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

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
    /// x of the interior peak.
    pub x_skew_peak: Option<f64>,
    /// 1 when the interior peak lies inside the band edges, 0 when not.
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
    /// Start of the steady state (of the averaging window).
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
const NUM_COLUMNS: [NumColumn; 26] = [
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
    ("wall_time_s", |r| r.wall_time_s, |r| &mut r.wall_time_s),
];

/// Column names of `study.csv`.
pub fn study_csv_header() -> Vec<&'static str> {
    let mut h = vec!["name", "campaign", "value", "mu_s", "mu_r", "mu_t"];
    h.extend(NUM_COLUMNS.iter().map(|c| c.0));
    h.push("steady_by");
    h
}

impl StudyRow {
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
            wall_time_s: m.and_then(|m| m.wall_time_s),
        }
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
            let sd = |get: fn(&StudyRow) -> Option<f64>| -> Option<f64> {
                let v: Vec<f64> = done.iter().filter_map(|r| get(r)).collect();
                crate::analysis::mean_std_err(&v).and_then(|(_, s, _)| s)
            };
            row.replicas = Some(k);
            row.s_replica_sd = sd(|r| r.s_over_d);
            row.peak_replica_sd = sd(|r| r.skew_max);
            row.skew_peak_in_band = row
                .skew_peak_in_band
                .map(|v| if v >= 0.5 { 1.0 } else { 0.0 });
            row.steady_by = done
                .iter()
                .map(|r| r.steady_by.as_str())
                .collect::<Vec<_>>()
                .join(" | ");
            row
        })
        .collect()
}

fn fmt_opt(v: Option<f64>) -> String {
    v.filter(|x| x.is_finite())
        .map(|x| format!("{x}"))
        .unwrap_or_default()
}

/// The table as CSV text (header plus one line per row; empty cells for missing
/// values; floats in shortest round-trip form).
pub fn rows_to_csv(rows: &[StudyRow]) -> String {
    let mut s = study_csv_header().join(",");
    s.push('\n');
    for r in rows {
        let mut cells = vec![
            r.name.clone(),
            r.campaign.to_string(),
            r.value.to_string(),
            r.mu_s.to_string(),
            r.mu_r.to_string(),
            r.mu_t.to_string(),
        ];
        cells.extend(NUM_COLUMNS.iter().map(|c| fmt_opt(c.1(r))));
        cells.push(r.steady_by.clone());
        s.push_str(&cells.join(","));
        s.push('\n');
    }
    s
}

/// Parses CSV text made by [`rows_to_csv`]; `origin` names the source in errors.
pub fn rows_from_csv(text: &str, origin: &str) -> Result<Vec<StudyRow>, CampaignError> {
    let err = |line: usize, msg: String| CampaignError::Csv {
        path: origin.to_string(),
        line,
        msg,
    };
    let header_want = study_csv_header();
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let (_, header) = lines.next().ok_or_else(|| err(1, "empty file".into()))?;
    let cols: Vec<&str> = header.trim().split(',').collect();
    if cols != header_want {
        return Err(err(
            1,
            format!("header must be `{}`", header_want.join(",")),
        ));
    }
    let mut rows = Vec::new();
    for (i, line) in lines {
        let ln = i + 1;
        let c: Vec<&str> = line.trim_end_matches('\r').split(',').collect();
        if c.len() != header_want.len() {
            return Err(err(
                ln,
                format!("{} cells, expected {}", c.len(), header_want.len()),
            ));
        }
        let coef = |k: usize| -> Result<Coef, CampaignError> {
            c[k].parse()
                .map_err(|e: CampaignError| err(ln, format!("{}: {e}", header_want[k])))
        };
        let num = |k: usize| -> Result<Option<f64>, CampaignError> {
            if c[k].is_empty() {
                return Ok(None);
            }
            c[k].parse::<f64>()
                .map(Some)
                .map_err(|e| err(ln, format!("{}: `{}`: {e}", header_want[k], c[k])))
        };
        let mut letters = c[1].chars();
        let campaign = match (letters.next(), letters.next()) {
            (Some(l), None) => Campaign::from_letter(l),
            _ => None,
        }
        .ok_or_else(|| err(ln, format!("campaign `{}` is not A-F", c[1])))?;
        let mut row = StudyRow {
            name: c[0].to_string(),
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
            steady_by: c[6 + NUM_COLUMNS.len()].to_string(),
            removed_from_walls: None,
            replicas: None,
            s_replica_sd: None,
            peak_replica_sd: None,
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
