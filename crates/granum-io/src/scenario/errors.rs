//! The error types of scenario reading and how they print: `file:line:col: key:
//! message`, then the offending line with a caret under the value.

use std::fmt;

use super::schema::Preset;

/// One located problem in a scenario.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Diagnostic {
    /// 1-based line, 0 when unknown (a scenario built in code).
    pub line: usize,
    /// 1-based column (in characters), 0 when unknown.
    pub column: usize,
    /// Dotted key path (`contact.k_n`), empty when the problem has no key.
    pub key: String,
    /// What is wrong and what was expected.
    pub message: String,
    /// The offending source line, the caret's 0-based column and width.
    pub snippet: Option<(String, usize, usize)>,
}

/// Why a scenario could not be read.
#[derive(Debug)]
pub enum ScenarioError {
    /// The file could not be read.
    Io {
        /// The file.
        file: String,
        /// The cause.
        source: std::io::Error,
    },
    /// The text is not a valid scenario; every diagnostic is located.
    Invalid {
        /// The file (or a label such as `<preset smoke>`).
        file: String,
        /// All problems found, in document order.
        diagnostics: Vec<Diagnostic>,
    },
    /// No preset has this name.
    UnknownPreset {
        /// The name asked for.
        name: String,
    },
}

impl ScenarioError {
    /// The diagnostics (empty for I/O and preset errors).
    pub fn diagnostics(&self) -> &[Diagnostic] {
        match self {
            ScenarioError::Invalid { diagnostics, .. } => diagnostics,
            _ => &[],
        }
    }
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ScenarioError::Io { file, source } => {
                write!(f, "{file}: cannot read the scenario file: {source}")
            }
            ScenarioError::UnknownPreset { name } => {
                let names: Vec<_> = Preset::ALL.iter().map(|p| p.name()).collect();
                write!(
                    f,
                    "unknown preset `{name}`, expected one of: {}",
                    names.join(", ")
                )
            }
            ScenarioError::Invalid { file, diagnostics } => {
                for (i, d) in diagnostics.iter().enumerate() {
                    if i > 0 {
                        writeln!(f)?;
                    }
                    write!(f, "{file}:")?;
                    if d.line > 0 {
                        write!(f, "{}:{}:", d.line, d.column)?;
                    }
                    if !d.key.is_empty() {
                        write!(f, " {}:", d.key)?;
                    }
                    write!(f, " {}", d.message)?;
                    if let Some((text, col, width)) = &d.snippet {
                        let num = d.line.to_string();
                        let pad = " ".repeat(num.len());
                        write!(
                            f,
                            "\n{pad} |\n{num} | {text}\n{pad} | {}{}",
                            " ".repeat(*col),
                            "^".repeat((*width).max(1))
                        )?;
                    }
                }
                Ok(())
            }
        }
    }
}

impl std::error::Error for ScenarioError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            ScenarioError::Io { source, .. } => Some(source),
            _ => None,
        }
    }
}
