//! Exact friction coefficients and the friction triple of a parameter point,
//! with their text forms (values like `0.5`, directory names like
//! `ms0.5_mr0_mt10`) and their JSON form.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Deserializer, Serialize, Serializer};

use super::error::CampaignError;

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
