//! NumPy `.npz` archives (write and read).
//!
//! **NPZ.** A zip archive of `.npy` files, as `numpy.savez` writes it: every
//! entry is *stored* (no compression), named `<array>.npy`, and holds an NPY
//! version 1.0 file:
//!
//! ```text
//! "\x93NUMPY" 0x01 0x00 <u16 LE header length>
//! "{'descr': '<f8', 'fortran_order': False, 'shape': (50, 50), }" + spaces + "\n"
//! <data, little-endian f64, C order>
//! ```
//!
//! with the header padded so that the data starts at a multiple of 64 bytes.
//! An optional `metadata` entry holds a JSON string as a 0-d `<U{n}` array
//! (UTF-32LE code points), which `numpy.load(path)["metadata"].item()` returns
//! as a Python `str`. The zip container is the minimal PKZIP subset: local file
//! headers, a central directory and the end record, CRC-32 (IEEE 802.3,
//! reflected polynomial 0xEDB88320) per entry, fixed timestamp 1980-01-01 so
//! that equal contents give equal files; no zip64 (each entry and the archive
//! must stay below 4 GiB, at most 65 535 entries).
//!
//! The reader accepts what this writer produces and what `numpy.savez` writes
//! for numeric arrays: stored entries, NPY 1.0/2.0/3.0 headers, C order,
//! little-endian `f8`, `f4`, `i8`, `i4`, `u1` (converted to f64), and `<U`/`|u1`
//! strings for `metadata`. Compressed entries (`savez_compressed`) are refused
//! with an error.

use std::path::Path;

/// Errors of the NPZ functions.
#[derive(Debug, thiserror::Error)]
pub enum NpzError {
    /// Reading or writing the file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// The input arrays are inconsistent.
    #[error("invalid input: {0}")]
    Invalid(String),
    /// The file is not an archive this reader understands.
    #[error("unsupported or corrupt npz: {0}")]
    Format(String),
}

fn bad(msg: impl Into<String>) -> NpzError {
    NpzError::Format(msg.into())
}

// ---------------------------------------------------------------------------
// NPY
// ---------------------------------------------------------------------------

fn npy_header(descr: &str, shape: &[usize]) -> Vec<u8> {
    let shape_s = match shape.len() {
        0 => "()".to_string(),
        1 => format!("({},)", shape[0]),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(|n| n.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    };
    let mut dict = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape_s}, }}");
    // magic (6) + version (2) + length (2) + dict + '\n' must be a multiple of 64.
    let total = 10 + dict.len() + 1;
    let pad = (64 - total % 64) % 64;
    dict.extend(std::iter::repeat_n(' ', pad));
    dict.push('\n');
    let mut out = Vec::with_capacity(10 + dict.len());
    out.extend_from_slice(b"\x93NUMPY\x01\x00");
    out.extend_from_slice(&(dict.len() as u16).to_le_bytes());
    out.extend_from_slice(dict.as_bytes());
    out
}

/// An NPY 1.0 file of a little-endian f64 array of `shape` (C order).
pub fn npy_f64(shape: &[usize], data: &[f64]) -> Result<Vec<u8>, NpzError> {
    let n: usize = shape.iter().product();
    if n != data.len() {
        return Err(NpzError::Invalid(format!(
            "shape {shape:?} holds {n} values, got {}",
            data.len()
        )));
    }
    let mut out = npy_header("<f8", shape);
    out.reserve(8 * data.len());
    for x in data {
        out.extend_from_slice(&x.to_le_bytes());
    }
    Ok(out)
}

/// An NPY 1.0 file of a 0-d unicode string (`<U{n}`, UTF-32LE).
pub fn npy_str(s: &str) -> Vec<u8> {
    let mut chars: Vec<char> = s.chars().collect();
    if chars.is_empty() {
        chars.push('\0');
    }
    let mut out = npy_header(&format!("<U{}", chars.len()), &[]);
    for c in chars {
        out.extend_from_slice(&(c as u32).to_le_bytes());
    }
    out
}

/// A parsed NPY array: its dtype, shape and raw data bytes.
struct NpyView<'a> {
    descr: String,
    shape: Vec<usize>,
    data: &'a [u8],
}

fn dict_value<'h>(header: &'h str, key: &str) -> Option<&'h str> {
    let k = format!("'{key}'");
    let i = header.find(&k)? + k.len();
    let rest = header[i..].trim_start().strip_prefix(':')?.trim_start();
    if let Some(r) = rest.strip_prefix('\'') {
        return r.find('\'').map(|j| &r[..j]);
    }
    if rest.starts_with('(') {
        return rest.find(')').map(|j| &rest[..=j]);
    }
    let end = rest.find([',', '}']).unwrap_or(rest.len());
    Some(rest[..end].trim())
}

fn parse_npy(b: &[u8]) -> Result<NpyView<'_>, NpzError> {
    if b.len() < 10 || &b[..6] != b"\x93NUMPY" {
        return Err(bad("missing NPY magic"));
    }
    let (hlen, start) = match b[6] {
        1 => (u16::from_le_bytes([b[8], b[9]]) as usize, 10),
        2 | 3 => {
            if b.len() < 12 {
                return Err(bad("truncated NPY header"));
            }
            (u32::from_le_bytes([b[8], b[9], b[10], b[11]]) as usize, 12)
        }
        v => return Err(bad(format!("NPY version {v} not supported"))),
    };
    let end = start + hlen;
    if b.len() < end {
        return Err(bad("truncated NPY header"));
    }
    let header = std::str::from_utf8(&b[start..end]).map_err(|_| bad("NPY header is not text"))?;
    let descr = dict_value(header, "descr")
        .ok_or_else(|| bad("NPY header without descr"))?
        .to_string();
    let fortran = dict_value(header, "fortran_order")
        .ok_or_else(|| bad("NPY header without fortran_order"))?;
    if fortran != "False" {
        return Err(bad("Fortran-ordered arrays are not supported"));
    }
    let shape_s = dict_value(header, "shape").ok_or_else(|| bad("NPY header without shape"))?;
    let inner = shape_s.trim_start_matches('(').trim_end_matches(')');
    let shape = inner
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| {
            s.parse::<usize>()
                .map_err(|_| bad(format!("bad shape {shape_s}")))
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(NpyView {
        descr,
        shape,
        data: &b[end..],
    })
}

fn npy_to_f64(v: &NpyView) -> Result<Vec<f64>, NpzError> {
    let n: usize = v.shape.iter().product();
    let (size, conv): (usize, fn(&[u8]) -> f64) = match v.descr.as_str() {
        "<f8" => (8, |c| f64::from_le_bytes(c.try_into().unwrap())),
        "<f4" => (4, |c| f32::from_le_bytes(c.try_into().unwrap()) as f64),
        "<i8" => (8, |c| i64::from_le_bytes(c.try_into().unwrap()) as f64),
        "<i4" => (4, |c| i32::from_le_bytes(c.try_into().unwrap()) as f64),
        "|u1" => (1, |c| c[0] as f64),
        d => return Err(bad(format!("dtype {d} not supported"))),
    };
    if v.data.len() < n * size {
        return Err(bad("NPY data shorter than its shape"));
    }
    Ok(v.data[..n * size].chunks_exact(size).map(conv).collect())
}

fn npy_to_string(v: &NpyView) -> Result<String, NpzError> {
    if let Some(n) = v.descr.strip_prefix("<U") {
        let n: usize = n
            .parse()
            .map_err(|_| bad(format!("bad dtype {}", v.descr)))?;
        let count: usize = v.shape.iter().product::<usize>() * n;
        if v.data.len() < 4 * count {
            return Err(bad("NPY string data too short"));
        }
        let s: String = v.data[..4 * count]
            .chunks_exact(4)
            .map(|c| {
                char::from_u32(u32::from_le_bytes(c.try_into().unwrap())).unwrap_or('\u{FFFD}')
            })
            .collect();
        Ok(s.trim_end_matches('\0').to_string())
    } else if v.descr == "|u1" {
        let n: usize = v.shape.iter().product();
        String::from_utf8(v.data[..n.min(v.data.len())].to_vec())
            .map_err(|_| bad("metadata is not UTF-8"))
    } else {
        Err(bad(format!("metadata dtype {} not supported", v.descr)))
    }
}

// ---------------------------------------------------------------------------
// ZIP (stored)
// ---------------------------------------------------------------------------

const DOS_DATE_1980_01_01: u16 = (1 << 5) | 1;

/// A minimal writer of stored (uncompressed) zip archives into memory.
#[derive(Debug, Default)]
pub struct ZipBuilder {
    out: Vec<u8>,
    central: Vec<u8>,
    count: usize,
}

impl ZipBuilder {
    /// An empty archive.
    pub fn new() -> Self {
        Self::default()
    }

    /// Append one stored entry.
    pub fn add(&mut self, name: &str, data: &[u8]) -> Result<(), NpzError> {
        if self.out.len() as u64 + data.len() as u64 + 1024 > u32::MAX as u64
            || name.len() > u16::MAX as usize
        {
            return Err(NpzError::Invalid(
                "archive too large for zip without zip64".into(),
            ));
        }
        if self.count >= u16::MAX as usize {
            return Err(NpzError::Invalid("too many zip entries".into()));
        }
        let crc = crc32fast::hash(data);
        let offset = self.out.len() as u32;
        let size = data.len() as u32;
        let nm = name.as_bytes();
        let o = &mut self.out;
        o.extend_from_slice(&0x0403_4b50u32.to_le_bytes());
        o.extend_from_slice(&20u16.to_le_bytes()); // version needed
        o.extend_from_slice(&0u16.to_le_bytes()); // flags
        o.extend_from_slice(&0u16.to_le_bytes()); // stored
        o.extend_from_slice(&0u16.to_le_bytes()); // time
        o.extend_from_slice(&DOS_DATE_1980_01_01.to_le_bytes());
        o.extend_from_slice(&crc.to_le_bytes());
        o.extend_from_slice(&size.to_le_bytes());
        o.extend_from_slice(&size.to_le_bytes());
        o.extend_from_slice(&(nm.len() as u16).to_le_bytes());
        o.extend_from_slice(&0u16.to_le_bytes()); // extra
        o.extend_from_slice(nm);
        o.extend_from_slice(data);
        let c = &mut self.central;
        c.extend_from_slice(&0x0201_4b50u32.to_le_bytes());
        c.extend_from_slice(&20u16.to_le_bytes()); // made by
        c.extend_from_slice(&20u16.to_le_bytes()); // needed
        c.extend_from_slice(&0u16.to_le_bytes());
        c.extend_from_slice(&0u16.to_le_bytes());
        c.extend_from_slice(&0u16.to_le_bytes());
        c.extend_from_slice(&DOS_DATE_1980_01_01.to_le_bytes());
        c.extend_from_slice(&crc.to_le_bytes());
        c.extend_from_slice(&size.to_le_bytes());
        c.extend_from_slice(&size.to_le_bytes());
        c.extend_from_slice(&(nm.len() as u16).to_le_bytes());
        c.extend_from_slice(&0u16.to_le_bytes()); // extra
        c.extend_from_slice(&0u16.to_le_bytes()); // comment
        c.extend_from_slice(&0u16.to_le_bytes()); // disk
        c.extend_from_slice(&0u16.to_le_bytes()); // internal attributes
        c.extend_from_slice(&0u32.to_le_bytes()); // external attributes
        c.extend_from_slice(&offset.to_le_bytes());
        c.extend_from_slice(nm);
        self.count += 1;
        Ok(())
    }

    /// The finished archive.
    pub fn finish(mut self) -> Vec<u8> {
        let cd_offset = self.out.len() as u32;
        let cd_size = self.central.len() as u32;
        self.out.extend_from_slice(&self.central);
        let o = &mut self.out;
        o.extend_from_slice(&0x0605_4b50u32.to_le_bytes());
        o.extend_from_slice(&0u16.to_le_bytes());
        o.extend_from_slice(&0u16.to_le_bytes());
        o.extend_from_slice(&(self.count as u16).to_le_bytes());
        o.extend_from_slice(&(self.count as u16).to_le_bytes());
        o.extend_from_slice(&cd_size.to_le_bytes());
        o.extend_from_slice(&cd_offset.to_le_bytes());
        o.extend_from_slice(&0u16.to_le_bytes());
        self.out
    }
}

fn u16_at(b: &[u8], i: usize) -> Result<u16, NpzError> {
    b.get(i..i + 2)
        .map(|s| u16::from_le_bytes([s[0], s[1]]))
        .ok_or_else(|| bad("truncated zip"))
}
fn u32_at(b: &[u8], i: usize) -> Result<u32, NpzError> {
    b.get(i..i + 4)
        .map(|s| u32::from_le_bytes([s[0], s[1], s[2], s[3]]))
        .ok_or_else(|| bad("truncated zip"))
}

/// The entries (name, data) of a zip archive of stored entries, in central
/// directory order; CRCs are checked.
pub fn zip_entries(b: &[u8]) -> Result<Vec<(String, &[u8])>, NpzError> {
    // End of central directory: the last signature within the final 64 KiB.
    let lo = b.len().saturating_sub(22 + 65_535);
    let eocd = (lo..=b.len().saturating_sub(22))
        .rev()
        .find(|&i| b[i..i + 4] == 0x0605_4b50u32.to_le_bytes())
        .ok_or_else(|| bad("no end of central directory"))?;
    let count = u16_at(b, eocd + 10)? as usize;
    let mut p = u32_at(b, eocd + 16)? as usize;
    let mut out = Vec::with_capacity(count);
    for _ in 0..count {
        if u32_at(b, p)? != 0x0201_4b50 {
            return Err(bad("bad central directory entry"));
        }
        let method = u16_at(b, p + 10)?;
        let crc = u32_at(b, p + 16)?;
        let csize = u32_at(b, p + 20)? as usize;
        let usize_ = u32_at(b, p + 24)? as usize;
        let nlen = u16_at(b, p + 28)? as usize;
        let xlen = u16_at(b, p + 30)? as usize;
        let clen = u16_at(b, p + 32)? as usize;
        let local = u32_at(b, p + 42)? as usize;
        let name_bytes = b
            .get(p + 46..p + 46 + nlen)
            .ok_or_else(|| bad("truncated zip"))?;
        let name = String::from_utf8_lossy(name_bytes).into_owned();
        if method != 0 || csize != usize_ {
            return Err(bad(format!(
                "entry {name} is compressed (method {method}); only stored entries are read"
            )));
        }
        if u32_at(b, local)? != 0x0403_4b50 {
            return Err(bad(format!("bad local header for {name}")));
        }
        let lnlen = u16_at(b, local + 26)? as usize;
        let lxlen = u16_at(b, local + 28)? as usize;
        let start = local + 30 + lnlen + lxlen;
        let data = b
            .get(start..start + csize)
            .ok_or_else(|| bad(format!("truncated data of {name}")))?;
        if crc32fast::hash(data) != crc {
            return Err(bad(format!("CRC mismatch in {name}")));
        }
        out.push((name, data));
        p += 46 + nlen + xlen + clen;
    }
    Ok(out)
}

// ---------------------------------------------------------------------------
// NPZ
// ---------------------------------------------------------------------------

/// One array to write: entry name (without `.npy`), C-order shape, values.
#[derive(Clone, Copy, Debug)]
pub struct NpyArray<'a> {
    /// Entry name.
    pub name: &'a str,
    /// Shape (C order, last index fastest).
    pub shape: &'a [usize],
    /// Values.
    pub data: &'a [f64],
}

/// The bytes of an `.npz` archive holding `arrays` and, if given, a
/// `metadata` entry with the JSON string.
pub fn npz_bytes(arrays: &[NpyArray], metadata_json: Option<&str>) -> Result<Vec<u8>, NpzError> {
    let mut z = ZipBuilder::new();
    let mut names = std::collections::HashSet::new();
    for a in arrays {
        if a.name.is_empty() || a.name == "metadata" || !names.insert(a.name) {
            return Err(NpzError::Invalid(format!(
                "array name {:?} is empty, reserved or repeated",
                a.name
            )));
        }
        z.add(&format!("{}.npy", a.name), &npy_f64(a.shape, a.data)?)?;
    }
    if let Some(m) = metadata_json {
        z.add("metadata.npy", &npy_str(m))?;
    }
    Ok(z.finish())
}

/// One array read from an archive.
#[derive(Clone, Debug, PartialEq)]
pub struct NpzArray {
    /// Entry name without `.npy`.
    pub name: String,
    /// Shape.
    pub shape: Vec<usize>,
    /// Values, converted to f64.
    pub data: Vec<f64>,
}

/// The contents of an `.npz` archive.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct NpzFile {
    /// Numeric arrays, in archive order.
    pub arrays: Vec<NpzArray>,
    /// The `metadata` string, if present.
    pub metadata: Option<String>,
}

impl NpzFile {
    /// The array called `name`.
    pub fn get(&self, name: &str) -> Option<&NpzArray> {
        self.arrays.iter().find(|a| a.name == name)
    }
}

/// Parse `.npz` bytes.
pub fn parse_npz(bytes: &[u8]) -> Result<NpzFile, NpzError> {
    let mut f = NpzFile::default();
    for (name, data) in zip_entries(bytes)? {
        let stem = name.strip_suffix(".npy").unwrap_or(&name).to_string();
        let v = parse_npy(data).map_err(|e| bad(format!("{name}: {e}")))?;
        if stem == "metadata" {
            f.metadata = Some(npy_to_string(&v)?);
        } else {
            let values = npy_to_f64(&v).map_err(|e| bad(format!("{name}: {e}")))?;
            f.arrays.push(NpzArray {
                name: stem,
                shape: v.shape.clone(),
                data: values,
            });
        }
    }
    Ok(f)
}

/// Read an `.npz` archive.
pub fn read_npz(path: &Path) -> Result<NpzFile, NpzError> {
    let bytes = std::fs::read(path).map_err(|source| NpzError::Io {
        path: path.display().to_string(),
        source,
    })?;
    parse_npz(&bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc32_is_the_zip_crc() {
        // IEEE 802.3 CRC-32, as zip, gzip and PNG use it: the check values
        assert_eq!(crc32fast::hash(b""), 0);
        assert_eq!(crc32fast::hash(b"123456789"), 0xCBF4_3926);
        assert_eq!(
            crc32fast::hash(b"The quick brown fox jumps over the lazy dog"),
            0x414F_A339
        );
    }

    #[test]
    fn npy_layout() {
        let b = npy_f64(&[2, 3], &[1.0, 2.0, 3.0, 4.0, 5.0, 6.5]).unwrap();
        assert_eq!(&b[..8], b"\x93NUMPY\x01\x00");
        let hlen = u16::from_le_bytes([b[8], b[9]]) as usize;
        assert_eq!((10 + hlen) % 64, 0);
        let h = std::str::from_utf8(&b[10..10 + hlen]).unwrap();
        assert!(h.starts_with("{'descr': '<f8', 'fortran_order': False, 'shape': (2, 3), }"));
        assert!(h.ends_with('\n'));
        assert_eq!(b.len(), 10 + hlen + 48);
        assert_eq!(&b[b.len() - 8..], &6.5f64.to_le_bytes());
        let one = npy_f64(&[4], &[0.0; 4]).unwrap();
        assert!(std::str::from_utf8(&one[10..74])
            .unwrap()
            .contains("'shape': (4,)"));
        let s = npy_str("ab");
        let sl = 10 + u16::from_le_bytes([s[8], s[9]]) as usize;
        assert_eq!(sl % 64, 0);
        assert!(std::str::from_utf8(&s[10..sl])
            .unwrap()
            .contains("'descr': '<U2'"));
        assert!(std::str::from_utf8(&s[10..sl])
            .unwrap()
            .contains("'shape': ()"));
        assert_eq!(&s[sl..], &[b'a', 0, 0, 0, b'b', 0, 0, 0]);
        assert!(npy_f64(&[2, 2], &[1.0]).is_err());
    }

    #[test]
    fn zip_layout() {
        let mut z = ZipBuilder::new();
        z.add("a.npy", b"hello").unwrap();
        let b = z.finish();
        // local header (30) + name (5) + data (5) + central (46 + 5) + end (22)
        assert_eq!(b.len(), 30 + 5 + 5 + 46 + 5 + 22);
        assert_eq!(&b[..4], &[0x50, 0x4b, 0x03, 0x04]);
        assert_eq!(
            u32::from_le_bytes(b[14..18].try_into().unwrap()),
            0x3610_A686 // CRC-32 of "hello"
        );
        assert_eq!(&b[30..35], b"a.npy");
        assert_eq!(&b[35..40], b"hello");
        assert_eq!(&b[40..44], &[0x50, 0x4b, 0x01, 0x02]);
        let end = b.len() - 22;
        assert_eq!(&b[end..end + 4], &[0x50, 0x4b, 0x05, 0x06]);
        assert_eq!(
            u32::from_le_bytes(b[end + 16..end + 20].try_into().unwrap()),
            40
        );
        let e = zip_entries(&b).unwrap();
        assert_eq!(e, vec![("a.npy".to_string(), &b"hello"[..])]);
        // A flipped data byte is caught by the CRC.
        let mut c = b.clone();
        c[36] ^= 1;
        assert!(zip_entries(&c).is_err());
    }

    #[test]
    fn npz_round_trip() {
        let x = [0.5, 1.5, 2.5];
        let f: Vec<f64> = (0..12).map(|i| i as f64 * 0.1 - 0.3).collect();
        let meta = r#"{"kernel": "gaussian", "width": 1.0, "note": "ünïcode ✓"}"#;
        let arrays = [
            NpyArray {
                name: "x",
                shape: &[3],
                data: &x,
            },
            NpyArray {
                name: "field",
                shape: &[3, 2, 2],
                data: &f,
            },
            NpyArray {
                name: "scalar",
                shape: &[],
                data: &[f64::NAN],
            },
        ];
        let b = npz_bytes(&arrays, Some(meta)).unwrap();
        let r = parse_npz(&b).unwrap();
        assert_eq!(r.metadata.as_deref(), Some(meta));
        assert_eq!(r.get("x").unwrap().data, x);
        assert_eq!(r.get("field").unwrap().shape, vec![3, 2, 2]);
        assert_eq!(r.get("field").unwrap().data, f);
        assert!(r.get("scalar").unwrap().data[0].is_nan());
        assert!(r.get("scalar").unwrap().shape.is_empty());
        // Same contents, same bytes.
        assert_eq!(b, npz_bytes(&arrays, Some(meta)).unwrap());
        // Reserved and repeated names are refused.
        assert!(npz_bytes(
            &[NpyArray {
                name: "metadata",
                shape: &[1],
                data: &[1.0]
            }],
            None
        )
        .is_err());
        assert!(npz_bytes(&[arrays[0], arrays[0]], None).is_err());
    }

    #[test]
    fn npz_file_round_trip_and_numpy() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("fields.npz");
        let x: Vec<f64> = (0..50).map(|i| -14.7 + 0.6 * i as f64).collect();
        let v: Vec<f64> = (0..50 * 4 * 3).map(|i| (i as f64).sin()).collect();
        let arrays = [
            NpyArray {
                name: "x",
                shape: &[50],
                data: &x,
            },
            NpyArray {
                name: "velocity",
                shape: &[50, 4, 3],
                data: &v,
            },
        ];
        let meta = r#"{"kernel": "gaussian", "n_samples": 301}"#;
        std::fs::write(&path, npz_bytes(&arrays, Some(meta)).unwrap()).unwrap();
        let r = read_npz(&path).unwrap();
        assert_eq!(r.get("velocity").unwrap().data, v);
        assert_eq!(r.metadata.as_deref(), Some(meta));
        // numpy, where it is installed.
        let have_numpy = std::process::Command::new("python3")
            .args(["-c", "import numpy"])
            .output()
            .map(|o| o.status.success())
            .unwrap_or(false);
        if !have_numpy {
            println!("skipped: python3 with numpy is not available, numpy.load not checked");
            return;
        }
        let script = format!(
            "import numpy as np, json, sys\n\
             f = np.load(sys.argv[1])\n\
             assert sorted(f.files) == ['metadata', 'velocity', 'x'], f.files\n\
             v = f['velocity']\n\
             assert v.shape == (50, 4, 3) and v.dtype == np.float64\n\
             assert abs(v[3, 2, 1] - np.sin(3 * 12 + 2 * 3 + 1)) < 1e-15\n\
             assert abs(f['x'][49] - {}) < 1e-15\n\
             m = json.loads(f['metadata'].item())\n\
             assert m['n_samples'] == 301 and m['kernel'] == 'gaussian'\n\
             np.savez(sys.argv[2], a=np.arange(6.0).reshape(2, 3), b=np.array([1, 2], dtype=np.int64))\n",
            x[49]
        );
        let back = dir.path().join("numpy.npz");
        let out = std::process::Command::new("python3")
            .arg("-c")
            .arg(&script)
            .arg(&path)
            .arg(&back)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "numpy failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        // And a numpy-written archive reads back.
        let r = read_npz(&back).unwrap();
        assert_eq!(r.get("a").unwrap().shape, vec![2, 3]);
        assert_eq!(r.get("a").unwrap().data, vec![0.0, 1.0, 2.0, 3.0, 4.0, 5.0]);
        assert_eq!(r.get("b").unwrap().data, vec![1.0, 2.0]);
    }
}
