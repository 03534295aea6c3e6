//! Reading a scenario: size limit, UTF-8, TOML syntax, typed deserialisation, then
//! validation, every problem located in the source text.

use std::path::Path;

use super::errors::{Diagnostic, ScenarioError};
use super::limits::MAX_SCENARIO_BYTES;
use super::locate::{key_span, line_col, locate, serde_diagnostic};
use super::schema::Scenario;

impl Scenario {
    /// Reads and validates a scenario file.
    pub fn from_file(path: &Path) -> Result<Scenario, ScenarioError> {
        let file = path.display().to_string();
        let io = |source| ScenarioError::Io {
            file: file.clone(),
            source,
        };
        let meta = std::fs::metadata(path).map_err(io)?;
        if meta.len() > MAX_SCENARIO_BYTES as u64 {
            return Err(too_large(&file, meta.len()));
        }
        let bytes = std::fs::read(path).map_err(io)?;
        Scenario::from_toml_slice(&bytes, &file)
    }

    /// Parses and validates scenario bytes; `file` names them in errors.
    pub fn from_toml_slice(bytes: &[u8], file: &str) -> Result<Scenario, ScenarioError> {
        if bytes.len() > MAX_SCENARIO_BYTES {
            return Err(too_large(file, bytes.len() as u64));
        }
        match std::str::from_utf8(bytes) {
            Ok(text) => Scenario::from_toml_str(text, file),
            Err(e) => {
                let at = e.valid_up_to();
                // The valid prefix is UTF-8, so locating inside it is safe.
                let prefix = std::str::from_utf8(&bytes[..at]).unwrap_or("");
                let (line, column) = line_col(prefix, at);
                Err(ScenarioError::Invalid {
                    file: file.to_string(),
                    diagnostics: vec![Diagnostic {
                        line,
                        column,
                        key: String::new(),
                        message: format!(
                            "the file is not valid UTF-8 (bad byte 0x{:02x} at offset {at}); \
                             expected a UTF-8 TOML text",
                            bytes[at]
                        ),
                        snippet: None,
                    }],
                })
            }
        }
    }

    /// Parses and validates a scenario text; `file` names it in errors.
    pub fn from_toml_str(text: &str, file: &str) -> Result<Scenario, ScenarioError> {
        if text.len() > MAX_SCENARIO_BYTES {
            return Err(too_large(file, text.len() as u64));
        }
        let invalid = |diagnostics| ScenarioError::Invalid {
            file: file.to_string(),
            diagnostics,
        };
        let doc = match toml::de::DeTable::parse(text) {
            Ok(doc) => doc,
            Err(e) => {
                let span = e.span().unwrap_or(0..0);
                let raw = e.message().trim_end().replace(", expected nothing", "");
                let message = format!("{raw}; the file is not valid TOML");
                return Err(invalid(vec![locate(text, span, String::new(), message)]));
            }
        };
        let scenario: Scenario = match toml::from_str(text) {
            Ok(s) => s,
            Err(e) => return Err(invalid(vec![serde_diagnostic(text, doc.get_ref(), &e)])),
        };
        let issues = scenario.check();
        if issues.is_empty() {
            return Ok(scenario);
        }
        let mut diagnostics: Vec<Diagnostic> = issues
            .into_iter()
            .map(|issue| {
                let (span, from_default) = key_span(doc.get_ref(), issue.key);
                let message = if from_default {
                    format!(
                        "{} (this value is the default; the key is not in the file)",
                        issue.message
                    )
                } else {
                    issue.message
                };
                locate(text, span, issue.key.to_string(), message)
            })
            .collect();
        diagnostics.sort_by_key(|d| (d.line, d.column));
        Err(invalid(diagnostics))
    }
}

fn too_large(file: &str, len: u64) -> ScenarioError {
    ScenarioError::Invalid {
        file: file.to_string(),
        diagnostics: vec![Diagnostic {
            line: 0,
            column: 0,
            key: String::new(),
            message: format!(
                "the file has {len} bytes; expected a scenario of at most {MAX_SCENARIO_BYTES} bytes"
            ),
            snippet: None,
        }],
    }
}
