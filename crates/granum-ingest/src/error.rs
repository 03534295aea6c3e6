//! The one error type of the crate: every input error says where it is (file,
//! frame, line, column) and what was expected there.

use std::fmt;
use std::path::{Path, PathBuf};

/// Which frame an error belongs to, in the file's own terms.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FrameKey {
    /// A LAMMPS/LIGGGHTS frame, keyed by its `ITEM: TIMESTEP`.
    Timestep(u64),
    /// A MercuryDPM frame, keyed by the time in its header line.
    Time(f64),
    /// A frame known only by its position in the input (0-based).
    Index(usize),
}

impl fmt::Display for FrameKey {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FrameKey::Timestep(t) => write!(f, "frame at timestep {t}"),
            FrameKey::Time(t) => write!(f, "frame at time {t}"),
            FrameKey::Index(i) => write!(f, "frame {i}"),
        }
    }
}

/// An input error with its location.
///
/// Rendered as, e.g.,
/// `dump.contacts, frame at timestep 2000, line 14: column 'c_pl[4]' missing;
/// expected the x force on the first atom (mapping key contacts.fx)`.
/// Every part but the problem itself is optional: an error in the mapping
/// file has no frame, an I/O error may have no line. The parts are the
/// fields of [`ErrorInfo`], reachable through `Deref` (`err.line`).
#[derive(Debug)]
pub struct IngestError(Box<ErrorInfo>);

/// The parts of an [`IngestError`].
#[derive(Debug)]
pub struct ErrorInfo {
    /// The file the error is in.
    pub file: Option<PathBuf>,
    /// The frame the error is in.
    pub frame: Option<FrameKey>,
    /// The 1-based line number in `file`.
    pub line: Option<u64>,
    /// The column (its name in the file's header, or a description for
    /// formats without names).
    pub column: Option<String>,
    /// What is wrong.
    pub problem: String,
    /// What was expected instead, with the mapping key that controls it.
    pub expected: Option<String>,
    /// The underlying I/O error, if any.
    pub io: Option<std::io::Error>,
}

impl std::ops::Deref for IngestError {
    type Target = ErrorInfo;
    fn deref(&self) -> &ErrorInfo {
        &self.0
    }
}

impl IngestError {
    /// An error with only a problem statement; add the location with the
    /// builder methods.
    pub fn new(problem: impl Into<String>) -> Self {
        IngestError(Box::new(ErrorInfo {
            file: None,
            frame: None,
            line: None,
            column: None,
            problem: problem.into(),
            expected: None,
            io: None,
        }))
    }

    /// An I/O error on `file`.
    pub fn io(file: &Path, err: std::io::Error) -> Self {
        let mut e = IngestError::new(format!("cannot read: {err}"));
        e.0.file = Some(file.to_path_buf());
        e.0.io = Some(err);
        e
    }

    /// Sets the file.
    pub fn in_file(mut self, file: &Path) -> Self {
        self.0.file = Some(file.to_path_buf());
        self
    }

    /// Sets the frame.
    pub fn in_frame(mut self, frame: FrameKey) -> Self {
        self.0.frame = Some(frame);
        self
    }

    /// Sets the frame if none is set yet.
    pub fn or_frame(mut self, frame: Option<FrameKey>) -> Self {
        if self.0.frame.is_none() {
            self.0.frame = frame;
        }
        self
    }

    /// Sets the line.
    pub fn at_line(mut self, line: u64) -> Self {
        self.0.line = Some(line);
        self
    }

    /// Sets the column.
    pub fn in_column(mut self, column: impl Into<String>) -> Self {
        self.0.column = Some(column.into());
        self
    }

    /// Sets what was expected.
    pub fn expected(mut self, expected: impl Into<String>) -> Self {
        self.0.expected = Some(expected.into());
        self
    }
}

impl fmt::Display for IngestError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut parts: Vec<String> = Vec::new();
        if let Some(file) = &self.file {
            parts.push(file.display().to_string());
        }
        if let Some(frame) = &self.frame {
            parts.push(frame.to_string());
        }
        if let Some(line) = self.line {
            parts.push(format!("line {line}"));
        }
        if !parts.is_empty() {
            write!(f, "{}: ", parts.join(", "))?;
        }
        if let Some(col) = &self.column {
            write!(f, "column '{col}' ")?;
        }
        write!(f, "{}", self.problem)?;
        if let Some(exp) = &self.expected {
            write!(f, "; expected {exp}")?;
        }
        Ok(())
    }
}

impl std::error::Error for IngestError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        self.io
            .as_ref()
            .map(|e| e as &(dyn std::error::Error + 'static))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn renders_every_part_in_order() {
        let e = IngestError::new("missing")
            .in_file(Path::new("dump.contacts"))
            .in_frame(FrameKey::Timestep(2000))
            .at_line(14)
            .in_column("c_pl[4]")
            .expected("the x force on the first atom (mapping key contacts.fx)");
        assert_eq!(
            e.to_string(),
            "dump.contacts, frame at timestep 2000, line 14: column 'c_pl[4]' missing; \
             expected the x force on the first atom (mapping key contacts.fx)"
        );
        assert_eq!(IngestError::new("boom").to_string(), "boom");
    }
}
