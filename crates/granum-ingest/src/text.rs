//! Line-by-line reading of one logical stream that may span several files
//! (`dump.*`, one frame per file), gzip-compressed or not, with line numbers
//! per file and a byte counter for progress.

use std::fs::File;
use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

use flate2::read::MultiGzDecoder;

use crate::error::IngestError;

/// Counts the bytes read from the underlying (possibly compressed) file.
struct Counting<R> {
    inner: R,
    count: Arc<AtomicU64>,
}

impl<R: Read> Read for Counting<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        self.count.fetch_add(n as u64, Ordering::Relaxed);
        Ok(n)
    }
}

const BUF: usize = 1 << 16;

/// A stream of lines over a list of files.
pub(crate) struct Lines {
    files: Vec<PathBuf>,
    next_file: usize,
    reader: Option<Box<dyn BufRead + Send>>,
    current: Option<PathBuf>,
    line_no: u64,
    buf: String,
    pushed_back: bool,
    eof: bool,
    bytes: Arc<AtomicU64>,
    total: u64,
}

impl Lines {
    /// Opens the first file; the byte total is the sum of the files' sizes
    /// on disk.
    pub fn open(files: Vec<PathBuf>) -> Result<Lines, IngestError> {
        if files.is_empty() {
            return Err(IngestError::new("no input file given"));
        }
        let mut total = 0;
        for f in &files {
            let meta = std::fs::metadata(f).map_err(|e| IngestError::io(f, e))?;
            total += meta.len();
        }
        let mut l = Lines {
            files,
            next_file: 0,
            reader: None,
            current: None,
            line_no: 0,
            buf: String::with_capacity(256),
            pushed_back: false,
            eof: false,
            bytes: Arc::new(AtomicU64::new(0)),
            total,
        };
        l.open_next()?;
        Ok(l)
    }

    fn open_next(&mut self) -> Result<bool, IngestError> {
        self.reader = None;
        if self.next_file >= self.files.len() {
            return Ok(false);
        }
        let path = self.files[self.next_file].clone();
        self.next_file += 1;
        let f = File::open(&path).map_err(|e| IngestError::io(&path, e))?;
        let counted = Counting {
            inner: f,
            count: self.bytes.clone(),
        };
        let gz = path
            .extension()
            .map(|e| e.eq_ignore_ascii_case("gz"))
            .unwrap_or(false);
        let reader: Box<dyn BufRead + Send> = if gz {
            Box::new(BufReader::with_capacity(
                BUF,
                MultiGzDecoder::new(BufReader::with_capacity(BUF, counted)),
            ))
        } else {
            Box::new(BufReader::with_capacity(BUF, counted))
        };
        self.reader = Some(reader);
        self.current = Some(path);
        self.line_no = 0;
        Ok(true)
    }

    /// Moves to the next line; `false` at the end of the last file. The
    /// line, without its line end, is then [`Lines::line`].
    pub fn advance(&mut self) -> Result<bool, IngestError> {
        if self.pushed_back {
            self.pushed_back = false;
            return Ok(true);
        }
        if self.eof {
            return Ok(false);
        }
        loop {
            let Some(r) = self.reader.as_mut() else {
                self.eof = true;
                self.buf.clear();
                return Ok(false);
            };
            self.buf.clear();
            let n = r.read_line(&mut self.buf).map_err(|e| {
                let path = self.current.clone().unwrap_or_default();
                let line = self.line_no + 1;
                IngestError::io(&path, e).at_line(line)
            })?;
            if n == 0 {
                if !self.open_next()? {
                    self.eof = true;
                    self.buf.clear();
                    return Ok(false);
                }
                continue;
            }
            self.line_no += 1;
            while self.buf.ends_with('\n') || self.buf.ends_with('\r') {
                self.buf.pop();
            }
            return Ok(true);
        }
    }

    /// The current line.
    pub fn line(&self) -> &str {
        &self.buf
    }

    /// Makes the next [`Lines::advance`] stay on the current line.
    pub fn push_back(&mut self) {
        self.pushed_back = true;
    }

    /// The file the current line is from.
    pub fn path(&self) -> &Path {
        self.current.as_deref().unwrap_or(Path::new(""))
    }

    /// The current line's 1-based number in its file.
    pub fn line_no(&self) -> u64 {
        self.line_no
    }

    /// Bytes read so far (of the files as stored, compressed or not).
    pub fn bytes_read(&self) -> u64 {
        self.bytes.load(Ordering::Relaxed)
    }

    /// Total bytes of all files.
    pub fn bytes_total(&self) -> u64 {
        self.total
    }

    /// Capacity of the line buffer.
    pub fn buffer_bytes(&self) -> usize {
        self.buf.capacity()
    }

    /// An error at the current line.
    pub fn err(&self, problem: impl Into<String>) -> IngestError {
        IngestError::new(problem)
            .in_file(self.path())
            .at_line(self.line_no)
    }
}

/// Splits a line into whitespace-separated tokens, reusing `spans`.
pub(crate) fn split_ws(line: &str, spans: &mut Vec<(u32, u32)>) {
    spans.clear();
    let b = line.as_bytes();
    let mut i = 0;
    while i < b.len() {
        while i < b.len() && b[i].is_ascii_whitespace() {
            i += 1;
        }
        let s = i;
        while i < b.len() && !b[i].is_ascii_whitespace() {
            i += 1;
        }
        if i > s {
            spans.push((s as u32, i as u32));
        }
    }
}

/// Splits a line at commas, trimming blanks around each field.
pub(crate) fn split_csv(line: &str, spans: &mut Vec<(u32, u32)>) {
    spans.clear();
    let b = line.as_bytes();
    let mut s = 0;
    for i in 0..=b.len() {
        if i == b.len() || b[i] == b',' {
            let mut a = s;
            let mut e = i;
            while a < e && b[a].is_ascii_whitespace() {
                a += 1;
            }
            while e > a && b[e - 1].is_ascii_whitespace() {
                e -= 1;
            }
            spans.push((a as u32, e as u32));
            s = i + 1;
        }
    }
}

/// The token `k` of `line`.
#[inline]
pub(crate) fn tok<'a>(line: &'a str, spans: &[(u32, u32)], k: usize) -> &'a str {
    let (a, b) = spans[k];
    &line[a as usize..b as usize]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitters() {
        let mut s = Vec::new();
        split_ws("  a bb\tccc  ", &mut s);
        let line = "  a bb\tccc  ";
        let t: Vec<&str> = (0..s.len()).map(|k| tok(line, &s, k)).collect();
        assert_eq!(t, ["a", "bb", "ccc"]);
        let line = "id, x ,y,,z";
        split_csv(line, &mut s);
        let t: Vec<&str> = (0..s.len()).map(|k| tok(line, &s, k)).collect();
        assert_eq!(t, ["id", "x", "y", "", "z"]);
    }

    #[test]
    fn lines_span_files_and_count_per_file() {
        let dir = tempfile::tempdir().unwrap();
        let a = dir.path().join("a");
        let b = dir.path().join("b.gz");
        std::fs::write(&a, "one\r\ntwo\n").unwrap();
        let mut enc = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
        std::io::Write::write_all(&mut enc, b"three\nfour").unwrap();
        std::fs::write(&b, enc.finish().unwrap()).unwrap();
        let mut l = Lines::open(vec![a.clone(), b.clone()]).unwrap();
        let next = |l: &mut Lines| l.advance().unwrap().then(|| l.line().to_string());
        assert_eq!(next(&mut l).as_deref(), Some("one"));
        assert_eq!(next(&mut l).as_deref(), Some("two"));
        assert_eq!((l.path(), l.line_no()), (a.as_path(), 2));
        assert_eq!(next(&mut l).as_deref(), Some("three"));
        l.push_back();
        assert_eq!(next(&mut l).as_deref(), Some("three"));
        assert_eq!((l.path(), l.line_no()), (b.as_path(), 1));
        assert_eq!(next(&mut l).as_deref(), Some("four"));
        assert_eq!(next(&mut l), None);
        assert_eq!(l.bytes_read(), l.bytes_total());
    }
}
