//! The error type of the study's names, values and files, and the helper that
//! turns a file system error into it with the path attached.

use std::io;
use std::path::Path;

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

pub(super) fn io_err(path: &Path) -> impl FnOnce(io::Error) -> CampaignError + '_ {
    move |source| CampaignError::Io {
        path: path.display().to_string(),
        source,
    }
}
