//! The six campaigns of Table 1 (which resistance varies, which are fixed)
//! and the presets that say which values each campaign runs.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use super::coef::{Coef, Friction};
use super::error::CampaignError;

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
    /// A_0, A_0.5, A_1, B_0, B_1, C_0, C_1: 7 named, 5 distinct (B_0 = C_0 = A_0.5),
    /// so that every finding (a)-(e) has the points its rule compares.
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
                Campaign::A => vec![Coef::ZERO, Coef::from_tenths(5), Coef::from_int(1)],
                Campaign::B | Campaign::C => vec![Coef::ZERO, Coef::from_int(1)],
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
