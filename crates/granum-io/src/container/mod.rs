//! A checksummed, versioned container for every binary file granum writes
//! (checkpoints, stored samples, accumulators), and an atomic file writer.
//!
//! # Layout (all integers little-endian)
//!
//! | bytes  | field |
//! |--------|-------|
//! | 0..8   | magic `\x89GRANUM\n` (the high byte and the newline catch text-mode mangling) |
//! | 8..12  | container format, u32, currently [`FORMAT`] |
//! | 12..28 | kind tag, ASCII, zero-padded to 16 bytes (`checkpoint`, `samples`, …) |
//! | 28..32 | payload version, u32 (the producer's own format version) |
//! | 32..40 | payload length in bytes, u64 |
//! | 40..48 | CRC-64/XZ of the payload |
//! | 48..56 | CRC-64/XZ of bytes 0..48 |
//! | 56..   | payload |
//!
//! CRC-64 detects every single-bit error and every burst of up to 64 bits, so any
//! single bit flip anywhere in the file is caught (the tests flip every bit of a small
//! file), and the header checksum makes a damaged length or kind impossible to
//! mistake for a valid one. A file that is shorter or longer than its header says is
//! refused as truncated or as having trailing bytes.
//!
//! # Writing atomically
//!
//! [`write_atomic`] writes to a temporary file in the target's directory, fsyncs it,
//! renames it over the target and fsyncs the directory: a crash at any point leaves
//! either the previous file or the new one under the final name, never a half-written
//! one. [`write_file_atomic`] does the same for any contents (VTU, PVD, CSV, JSON).
//!
//! # Example
//!
//! ```
//! use granum_io::container::{self, Decoder, Encoder};
//! let dir = tempfile::tempdir().unwrap();
//! let path = dir.path().join("state.ckpt");
//! let mut e = Encoder::new();
//! e.put_f64(4000.0);
//! e.put_f64_slice(&[1.0, 2.0]);
//! container::write_atomic(&path, "checkpoint", 3, &e.into_bytes()).unwrap();
//!
//! let payload = container::read(&path, "checkpoint", &[3]).unwrap();
//! let mut d = Decoder::new(&payload);
//! assert_eq!(d.get_f64().unwrap(), 4000.0);
//! assert_eq!(d.get_f64_vec().unwrap(), vec![1.0, 2.0]);
//! d.finish().unwrap();
//! ```

use std::fs::{self, File, OpenOptions};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

mod codec;

pub use codec::{DecodeError, Decoder, Encoder};

/// The first eight bytes of every container file.
pub const MAGIC: [u8; 8] = *b"\x89GRANUM\n";
/// The container layout version this code writes and reads.
pub const FORMAT: u32 = 1;
/// Size of the fixed header in bytes.
pub const HEADER_LEN: usize = 56;
/// Longest kind tag in bytes.
pub const MAX_KIND_LEN: usize = 16;

/// Why a container could not be written or read. Every variant that concerns a file
/// names it.
#[derive(Debug, thiserror::Error)]
pub enum ContainerError {
    /// An operating-system error.
    #[error("{}: cannot {op}: {source}", .path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What was being done (`read`, `create a temporary file`, `rename`, …).
        op: &'static str,
        /// The cause.
        source: io::Error,
    },
    /// The file does not start with the granum magic.
    #[error("{}: not a granum data file (the first bytes are not the granum magic)", .path.display())]
    NotContainer {
        /// The file.
        path: PathBuf,
    },
    /// The file is shorter than its header says.
    #[error("{}: truncated: the file has {actual} bytes, {expected} expected ({what})", .path.display())]
    Truncated {
        /// The file.
        path: PathBuf,
        /// Bytes the file should have.
        expected: u64,
        /// Bytes it has.
        actual: u64,
        /// Which part is cut off.
        what: &'static str,
    },
    /// The file is longer than its header says.
    #[error(
        "{}: {} unexpected bytes after the payload (the file has {actual} bytes, {expected} expected)",
        .path.display(), .actual - .expected
    )]
    TrailingBytes {
        /// The file.
        path: PathBuf,
        /// Bytes the file should have.
        expected: u64,
        /// Bytes it has.
        actual: u64,
    },
    /// The header's checksum does not match: the header is damaged.
    #[error(
        "{}: damaged header: header checksum {stored:016x} stored, {computed:016x} computed",
        .path.display()
    )]
    HeaderCorrupt {
        /// The file.
        path: PathBuf,
        /// Checksum in the file.
        stored: u64,
        /// Checksum of the header as read.
        computed: u64,
    },
    /// Written by a newer container layout.
    #[error(
        "{}: container format {found} is not supported (this granum reads format {FORMAT})",
        .path.display()
    )]
    UnsupportedFormat {
        /// The file.
        path: PathBuf,
        /// The format in the file.
        found: u32,
    },
    /// Holds another kind of data.
    #[error("{}: holds `{found}` data, expected `{expected}`", .path.display())]
    WrongKind {
        /// The file.
        path: PathBuf,
        /// Kind in the file.
        found: String,
        /// Kind asked for.
        expected: String,
    },
    /// A payload version this code cannot read.
    #[error(
        "{}: `{kind}` version {found} is not supported, expected version {}",
        .path.display(), versions_text(.supported)
    )]
    UnsupportedVersion {
        /// The file.
        path: PathBuf,
        /// Kind in the file.
        kind: String,
        /// Version in the file.
        found: u32,
        /// Versions the reader supports.
        supported: Vec<u32>,
    },
    /// The payload's checksum does not match: the data is damaged.
    #[error(
        "{}: damaged data: payload checksum {stored:016x} stored, {computed:016x} computed",
        .path.display()
    )]
    PayloadCorrupt {
        /// The file.
        path: PathBuf,
        /// Checksum in the header.
        stored: u64,
        /// Checksum of the payload as read.
        computed: u64,
    },
    /// The kind tag given to a writer is not valid.
    #[error("invalid kind tag {kind:?}: expected 1 to 16 ASCII letters, digits, '_' or '-'")]
    InvalidKind {
        /// The tag.
        kind: String,
    },
    /// The payload passed its checksum but does not decode (a producer bug or a
    /// version mix-up); produced by callers with [`ContainerError::decode`].
    #[error("{}: cannot decode the payload: {source}", .path.display())]
    Decode {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: DecodeError,
    },
}

fn versions_text(v: &[u32]) -> String {
    let parts: Vec<String> = v.iter().map(u32::to_string).collect();
    match parts.len() {
        0 => "(none)".to_string(),
        1 => parts[0].clone(),
        _ => format!("one of {}", parts.join(", ")),
    }
}

impl ContainerError {
    /// Wraps a payload decoding error with the file it came from.
    pub fn decode(path: &Path, source: DecodeError) -> Self {
        ContainerError::Decode {
            path: path.to_path_buf(),
            source,
        }
    }

    /// The file concerned, if any.
    pub fn path(&self) -> Option<&Path> {
        match self {
            ContainerError::InvalidKind { .. } => None,
            ContainerError::Io { path, .. }
            | ContainerError::NotContainer { path }
            | ContainerError::Truncated { path, .. }
            | ContainerError::TrailingBytes { path, .. }
            | ContainerError::HeaderCorrupt { path, .. }
            | ContainerError::UnsupportedFormat { path, .. }
            | ContainerError::WrongKind { path, .. }
            | ContainerError::UnsupportedVersion { path, .. }
            | ContainerError::PayloadCorrupt { path, .. }
            | ContainerError::Decode { path, .. } => Some(path),
        }
    }

    /// True when the file exists but its contents are damaged (truncated, bit
    /// flips, not a granum file, undecodable): a reader may fall back to an older
    /// copy. Version and kind mismatches are not damage.
    pub fn is_damaged(&self) -> bool {
        matches!(
            self,
            ContainerError::NotContainer { .. }
                | ContainerError::Truncated { .. }
                | ContainerError::TrailingBytes { .. }
                | ContainerError::HeaderCorrupt { .. }
                | ContainerError::PayloadCorrupt { .. }
                | ContainerError::Decode { .. }
        )
    }
}

// ---------------------------------------------------------------------------------
// CRC-64/XZ (ECMA-182 polynomial, reflected, init and xorout all ones), slicing by 8.

const CRC64_POLY: u64 = 0xC96C_5795_D787_0F42;

const CRC64_TABLES: [[u64; 256]; 8] = {
    let mut t = [[0u64; 256]; 8];
    let mut i = 0;
    while i < 256 {
        let mut crc = i as u64;
        let mut bit = 0;
        while bit < 8 {
            crc = if crc & 1 == 1 {
                (crc >> 1) ^ CRC64_POLY
            } else {
                crc >> 1
            };
            bit += 1;
        }
        t[0][i] = crc;
        i += 1;
    }
    let mut k = 1;
    while k < 8 {
        let mut i = 0;
        while i < 256 {
            let prev = t[k - 1][i];
            t[k][i] = (prev >> 8) ^ t[0][(prev & 0xff) as usize];
            i += 1;
        }
        k += 1;
    }
    t
};

/// CRC-64/XZ of `data` (check value: `crc64(b"123456789") == 0x995dc9bbdf1939fa`).
pub fn crc64(data: &[u8]) -> u64 {
    crc64_update(0, data)
}

/// Continues a CRC-64/XZ: `crc64_update(crc64(a), b) == crc64(a ++ b)`.
pub fn crc64_update(crc: u64, data: &[u8]) -> u64 {
    let t = &CRC64_TABLES;
    let mut crc = !crc;
    let mut chunks = data.chunks_exact(8);
    for c in &mut chunks {
        let v = crc ^ u64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]);
        crc = t[7][(v & 0xff) as usize]
            ^ t[6][((v >> 8) & 0xff) as usize]
            ^ t[5][((v >> 16) & 0xff) as usize]
            ^ t[4][((v >> 24) & 0xff) as usize]
            ^ t[3][((v >> 32) & 0xff) as usize]
            ^ t[2][((v >> 40) & 0xff) as usize]
            ^ t[1][((v >> 48) & 0xff) as usize]
            ^ t[0][(v >> 56) as usize];
    }
    for &b in chunks.remainder() {
        crc = t[0][((crc ^ u64::from(b)) & 0xff) as usize] ^ (crc >> 8);
    }
    !crc
}

// ---------------------------------------------------------------------------------
// Encoding and decoding whole container files.

fn check_kind(kind: &str) -> Result<(), ContainerError> {
    let ok = !kind.is_empty()
        && kind.len() <= MAX_KIND_LEN
        && kind
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-');
    if ok {
        Ok(())
    } else {
        Err(ContainerError::InvalidKind {
            kind: kind.to_string(),
        })
    }
}

/// The 56-byte header for a payload.
pub fn header(
    kind: &str,
    version: u32,
    payload: &[u8],
) -> Result<[u8; HEADER_LEN], ContainerError> {
    check_kind(kind)?;
    let mut h = [0u8; HEADER_LEN];
    h[0..8].copy_from_slice(&MAGIC);
    h[8..12].copy_from_slice(&FORMAT.to_le_bytes());
    h[12..12 + kind.len()].copy_from_slice(kind.as_bytes());
    h[28..32].copy_from_slice(&version.to_le_bytes());
    h[32..40].copy_from_slice(&(payload.len() as u64).to_le_bytes());
    h[40..48].copy_from_slice(&crc64(payload).to_le_bytes());
    let hc = crc64(&h[0..48]);
    h[48..56].copy_from_slice(&hc.to_le_bytes());
    Ok(h)
}

/// The whole file (header and payload) as bytes.
pub fn encode(kind: &str, version: u32, payload: &[u8]) -> Result<Vec<u8>, ContainerError> {
    let h = header(kind, version, payload)?;
    let mut out = Vec::with_capacity(HEADER_LEN + payload.len());
    out.extend_from_slice(&h);
    out.extend_from_slice(payload);
    Ok(out)
}

/// What a container's header says, after all checks passed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ContainerInfo {
    /// The kind tag.
    pub kind: String,
    /// The payload version.
    pub version: u32,
    /// The payload length in bytes.
    pub payload_len: u64,
}

fn u32_at(b: &[u8], i: usize) -> u32 {
    u32::from_le_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]])
}

fn u64_at(b: &[u8], i: usize) -> u64 {
    let mut a = [0u8; 8];
    a.copy_from_slice(&b[i..i + 8]);
    u64::from_le_bytes(a)
}

/// Checks a whole file's bytes and returns the header and the payload. `path` only
/// names the file in errors. Checks, in order: magic, header length, header checksum,
/// container format, kind, version, file length, payload checksum.
pub fn decode<'a>(
    path: &Path,
    bytes: &'a [u8],
    expected_kind: &str,
    supported_versions: &[u32],
) -> Result<(ContainerInfo, &'a [u8]), ContainerError> {
    let path_buf = || path.to_path_buf();
    let n = bytes.len();
    let magic_len = n.min(MAGIC.len());
    if bytes[..magic_len] != MAGIC[..magic_len] {
        return Err(ContainerError::NotContainer { path: path_buf() });
    }
    if n < HEADER_LEN {
        return Err(ContainerError::Truncated {
            path: path_buf(),
            expected: HEADER_LEN as u64,
            actual: n as u64,
            what: "the header is cut off",
        });
    }
    let stored = u64_at(bytes, 48);
    let computed = crc64(&bytes[0..48]);
    if stored != computed {
        return Err(ContainerError::HeaderCorrupt {
            path: path_buf(),
            stored,
            computed,
        });
    }
    let format = u32_at(bytes, 8);
    if format != FORMAT {
        return Err(ContainerError::UnsupportedFormat {
            path: path_buf(),
            found: format,
        });
    }
    let raw_kind = &bytes[12..28];
    let kind_len = raw_kind
        .iter()
        .position(|&b| b == 0)
        .unwrap_or(MAX_KIND_LEN);
    let kind = String::from_utf8_lossy(&raw_kind[..kind_len]).into_owned();
    if kind != expected_kind {
        return Err(ContainerError::WrongKind {
            path: path_buf(),
            found: kind,
            expected: expected_kind.to_string(),
        });
    }
    let version = u32_at(bytes, 28);
    if !supported_versions.contains(&version) {
        return Err(ContainerError::UnsupportedVersion {
            path: path_buf(),
            kind,
            found: version,
            supported: supported_versions.to_vec(),
        });
    }
    let payload_len = u64_at(bytes, 32);
    let expected = (HEADER_LEN as u64).saturating_add(payload_len);
    let actual = n as u64;
    if actual < expected {
        return Err(ContainerError::Truncated {
            path: path_buf(),
            expected,
            actual,
            what: "the payload is cut off",
        });
    }
    if actual > expected {
        return Err(ContainerError::TrailingBytes {
            path: path_buf(),
            expected,
            actual,
        });
    }
    let payload = &bytes[HEADER_LEN..];
    let stored = u64_at(bytes, 40);
    let computed = crc64(payload);
    if stored != computed {
        return Err(ContainerError::PayloadCorrupt {
            path: path_buf(),
            stored,
            computed,
        });
    }
    Ok((
        ContainerInfo {
            kind,
            version,
            payload_len,
        },
        payload,
    ))
}

/// Reads a container file and returns its payload after every check of [`decode`].
pub fn read(
    path: &Path,
    expected_kind: &str,
    supported_versions: &[u32],
) -> Result<Vec<u8>, ContainerError> {
    read_versioned(path, expected_kind, supported_versions).map(|(_, p)| p)
}

/// Like [`read`], also returning the payload version (for readers of several).
pub fn read_versioned(
    path: &Path,
    expected_kind: &str,
    supported_versions: &[u32],
) -> Result<(u32, Vec<u8>), ContainerError> {
    let mut bytes = fs::read(path).map_err(|source| ContainerError::Io {
        path: path.to_path_buf(),
        op: "read",
        source,
    })?;
    let (info, _) = decode(path, &bytes, expected_kind, supported_versions)?;
    bytes.drain(..HEADER_LEN);
    Ok((info.version, bytes))
}

/// Writes a container atomically (temporary file, fsync, rename, fsync of the
/// directory). On any error the previous file under `path`, if there was one, is
/// left as it was and the temporary file is removed.
pub fn write_atomic(
    path: &Path,
    kind: &str,
    version: u32,
    payload: &[u8],
) -> Result<(), ContainerError> {
    write_atomic_with(path, kind, version, payload, |w, bytes| w.write_all(bytes))
}

/// [`write_atomic`] with the byte writing done by `sink`, which receives the
/// temporary file's writer and one chunk (the header, then the payload); it must
/// write the chunk or fail. This is the fault-injection hook: a `sink` that writes
/// half and returns an error stands for a full disk.
pub fn write_atomic_with<F>(
    path: &Path,
    kind: &str,
    version: u32,
    payload: &[u8],
    mut sink: F,
) -> Result<(), ContainerError>
where
    F: FnMut(&mut dyn Write, &[u8]) -> io::Result<()>,
{
    let h = header(kind, version, payload)?;
    write_file_atomic(path, |w| {
        sink(w, &h)?;
        sink(w, payload)
    })
}

static TEMP_COUNTER: AtomicU64 = AtomicU64::new(0);

const TEMP_MARK: &str = ".tmp-granum-";

fn temp_path(path: &Path) -> Result<PathBuf, ContainerError> {
    let name = path.file_name().ok_or_else(|| ContainerError::Io {
        path: path.to_path_buf(),
        op: "write (the path has no file name)",
        source: io::Error::from(io::ErrorKind::InvalidInput),
    })?;
    let n = TEMP_COUNTER.fetch_add(1, Ordering::Relaxed);
    let tmp = format!(
        ".{}{TEMP_MARK}{}-{n}",
        name.to_string_lossy(),
        std::process::id()
    );
    Ok(path.with_file_name(tmp))
}

fn parent_dir(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// Writes any file atomically: `fill` writes the contents into a buffered writer on
/// a temporary file in the same directory, which is then flushed, fsynced and
/// renamed over `path`; the directory is fsynced last. On any error the temporary
/// file is removed and the previous `path` is untouched.
pub fn write_file_atomic<F>(path: &Path, fill: F) -> Result<(), ContainerError>
where
    F: FnOnce(&mut dyn Write) -> io::Result<()>,
{
    let tmp = temp_path(path)?;
    let io_err = |op: &'static str| {
        let p = path.to_path_buf();
        move |source| ContainerError::Io {
            path: p,
            op,
            source,
        }
    };
    let file = OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&tmp)
        .map_err(io_err("create a temporary file next to it"))?;
    let result = (|| {
        let mut w = BufWriter::with_capacity(1 << 16, file);
        fill(&mut w).map_err(io_err("write"))?;
        let file = w
            .into_inner()
            .map_err(|e| io_err("write")(e.into_error()))?;
        file.sync_all().map_err(io_err("fsync"))?;
        drop(file);
        fs::rename(&tmp, path).map_err(io_err("rename the temporary file over it"))
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
        return result;
    }
    // Make the rename durable. Some file systems refuse to fsync a directory; the
    // data is already in place then, so that is not an error.
    if let Ok(dir) = File::open(parent_dir(path)) {
        let _ = dir.sync_all();
    }
    Ok(())
}

/// Removes temporary files that a killed writer left next to `path`; returns how
/// many were removed.
pub fn remove_stale_temporaries(path: &Path) -> io::Result<usize> {
    let Some(name) = path.file_name() else {
        return Ok(0);
    };
    let prefix = format!(".{}{TEMP_MARK}", name.to_string_lossy());
    let mut removed = 0;
    for entry in fs::read_dir(parent_dir(path))? {
        let entry = entry?;
        if entry.file_name().to_string_lossy().starts_with(&prefix) {
            fs::remove_file(entry.path())?;
            removed += 1;
        }
    }
    Ok(removed)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc64_check_value() {
        assert_eq!(crc64(b"123456789"), 0x995d_c9bb_df19_39fa);
        assert_eq!(crc64(b""), 0);
        let data: Vec<u8> = (0..1000u32).map(|i| (i * 7 + 3) as u8).collect();
        for split in [0, 1, 7, 8, 9, 500, 1000] {
            assert_eq!(
                crc64_update(crc64(&data[..split]), &data[split..]),
                crc64(&data)
            );
        }
    }

    #[test]
    fn crc64_matches_bitwise_definition() {
        fn slow(data: &[u8]) -> u64 {
            let mut crc = !0u64;
            for &b in data {
                crc ^= u64::from(b);
                for _ in 0..8 {
                    crc = if crc & 1 == 1 {
                        (crc >> 1) ^ CRC64_POLY
                    } else {
                        crc >> 1
                    };
                }
            }
            !crc
        }
        let data: Vec<u8> = (0..257u32).map(|i| (i * 31 + 11) as u8).collect();
        for n in 0..data.len() {
            assert_eq!(crc64(&data[..n]), slow(&data[..n]));
        }
    }
}
