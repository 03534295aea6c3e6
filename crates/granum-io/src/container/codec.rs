//! A tiny little-endian encoder and decoder for container payloads: fixed-width
//! values, length-prefixed slices and strings, 4-byte section tags.

/// Builds a payload: fixed-width little-endian values, length-prefixed (u64)
/// slices and strings, 4-byte section tags. `f64`s are stored by their bits, so
/// they round-trip exactly (NaN payloads and −0.0 included).
#[derive(Debug, Default, Clone)]
pub struct Encoder {
    buf: Vec<u8>,
}

impl Encoder {
    /// An empty payload.
    pub fn new() -> Self {
        Self::default()
    }

    /// An empty payload with room for `n` bytes.
    pub fn with_capacity(n: usize) -> Self {
        Self {
            buf: Vec::with_capacity(n),
        }
    }

    /// Bytes written so far.
    pub fn len(&self) -> usize {
        self.buf.len()
    }

    /// True when nothing was written.
    pub fn is_empty(&self) -> bool {
        self.buf.is_empty()
    }

    /// The bytes written so far.
    pub fn as_bytes(&self) -> &[u8] {
        &self.buf
    }

    /// The finished payload.
    pub fn into_bytes(self) -> Vec<u8> {
        self.buf
    }

    /// A 4-byte section marker, checked by [`Decoder::expect_tag`].
    pub fn put_tag(&mut self, tag: &[u8; 4]) {
        self.buf.extend_from_slice(tag);
    }

    /// One byte.
    pub fn put_u8(&mut self, v: u8) {
        self.buf.push(v);
    }

    /// A bool as one byte, 0 or 1.
    pub fn put_bool(&mut self, v: bool) {
        self.buf.push(u8::from(v));
    }

    /// A u32.
    pub fn put_u32(&mut self, v: u32) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// A u64.
    pub fn put_u64(&mut self, v: u64) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// A usize, stored as u64.
    pub fn put_usize(&mut self, v: usize) {
        self.put_u64(v as u64);
    }

    /// An i64.
    pub fn put_i64(&mut self, v: i64) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// An f64, by its bits.
    pub fn put_f64(&mut self, v: f64) {
        self.put_u64(v.to_bits());
    }

    /// A length-prefixed byte string.
    pub fn put_bytes(&mut self, v: &[u8]) {
        self.put_usize(v.len());
        self.buf.extend_from_slice(v);
    }

    /// A length-prefixed UTF-8 string.
    pub fn put_str(&mut self, v: &str) {
        self.put_bytes(v.as_bytes());
    }

    /// A length-prefixed slice of f64.
    pub fn put_f64_slice(&mut self, v: &[f64]) {
        self.put_usize(v.len());
        self.buf.reserve(8 * v.len());
        for x in v {
            self.buf.extend_from_slice(&x.to_bits().to_le_bytes());
        }
    }

    /// A length-prefixed slice of 3-vectors (the prefix counts vectors).
    pub fn put_vec3_slice(&mut self, v: &[[f64; 3]]) {
        self.put_usize(v.len());
        self.buf.reserve(24 * v.len());
        for x in v.iter().flatten() {
            self.buf.extend_from_slice(&x.to_bits().to_le_bytes());
        }
    }

    /// A length-prefixed slice of u64.
    pub fn put_u64_slice(&mut self, v: &[u64]) {
        self.put_usize(v.len());
        self.buf.reserve(8 * v.len());
        for x in v {
            self.buf.extend_from_slice(&x.to_le_bytes());
        }
    }

    /// A length-prefixed slice of u32.
    pub fn put_u32_slice(&mut self, v: &[u32]) {
        self.put_usize(v.len());
        self.buf.reserve(4 * v.len());
        for x in v {
            self.buf.extend_from_slice(&x.to_le_bytes());
        }
    }
}

/// Why a payload did not decode; `at` is the byte offset in the payload.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum DecodeError {
    /// The payload ends before the value.
    #[error("the data ends early at byte {at}: {what} needs {needed} bytes, {available} left")]
    Underrun {
        /// Offset of the value.
        at: usize,
        /// What was being read.
        what: &'static str,
        /// Bytes needed.
        needed: u64,
        /// Bytes left.
        available: usize,
    },
    /// A string is not UTF-8.
    #[error("the string at byte {at} is not valid UTF-8")]
    InvalidUtf8 {
        /// Offset of the string.
        at: usize,
    },
    /// A bool byte is neither 0 nor 1.
    #[error("the bool at byte {at} is {value}, expected 0 or 1")]
    InvalidBool {
        /// Offset.
        at: usize,
        /// The byte.
        value: u8,
    },
    /// A section tag is not the expected one.
    #[error("section tag at byte {at} is {found:?}, expected {expected:?}")]
    BadTag {
        /// Offset.
        at: usize,
        /// Tag found (lossy text).
        found: String,
        /// Tag expected.
        expected: String,
    },
    /// A length does not fit this machine's usize.
    #[error("the length {value} at byte {at} does not fit in memory")]
    TooLarge {
        /// Offset.
        at: usize,
        /// The length.
        value: u64,
    },
    /// Bytes are left after the last value.
    #[error("{remaining} unread bytes after byte {at}")]
    Trailing {
        /// Offset of the first unread byte.
        at: usize,
        /// Bytes left.
        remaining: usize,
    },
}

/// Reads a payload written by [`Encoder`]; every getter fails cleanly on underrun
/// and checks slice lengths against the bytes left before allocating.
#[derive(Debug, Clone)]
pub struct Decoder<'a> {
    buf: &'a [u8],
    pos: usize,
}

impl<'a> Decoder<'a> {
    /// Starts at the first byte.
    pub fn new(buf: &'a [u8]) -> Self {
        Self { buf, pos: 0 }
    }

    /// Offset of the next byte to read.
    pub fn position(&self) -> usize {
        self.pos
    }

    /// Bytes left.
    pub fn remaining(&self) -> usize {
        self.buf.len() - self.pos
    }

    /// Succeeds only if every byte was read.
    pub fn finish(&self) -> Result<(), DecodeError> {
        if self.remaining() == 0 {
            Ok(())
        } else {
            Err(DecodeError::Trailing {
                at: self.pos,
                remaining: self.remaining(),
            })
        }
    }

    fn take(&mut self, n: u64, what: &'static str) -> Result<&'a [u8], DecodeError> {
        let available = self.remaining();
        if n > available as u64 {
            return Err(DecodeError::Underrun {
                at: self.pos,
                what,
                needed: n,
                available,
            });
        }
        let n = n as usize;
        let s = &self.buf[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }

    fn array<const N: usize>(&mut self, what: &'static str) -> Result<[u8; N], DecodeError> {
        let s = self.take(N as u64, what)?;
        let mut a = [0u8; N];
        a.copy_from_slice(s);
        Ok(a)
    }

    /// Checks a 4-byte section marker.
    pub fn expect_tag(&mut self, tag: &[u8; 4]) -> Result<(), DecodeError> {
        let at = self.pos;
        let found: [u8; 4] = self.array("a section tag")?;
        if &found == tag {
            Ok(())
        } else {
            Err(DecodeError::BadTag {
                at,
                found: String::from_utf8_lossy(&found).into_owned(),
                expected: String::from_utf8_lossy(tag).into_owned(),
            })
        }
    }

    /// One byte.
    pub fn get_u8(&mut self) -> Result<u8, DecodeError> {
        Ok(self.array::<1>("a u8")?[0])
    }

    /// A bool (0 or 1).
    pub fn get_bool(&mut self) -> Result<bool, DecodeError> {
        let at = self.pos;
        match self.array::<1>("a bool")?[0] {
            0 => Ok(false),
            1 => Ok(true),
            value => Err(DecodeError::InvalidBool { at, value }),
        }
    }

    /// A u32.
    pub fn get_u32(&mut self) -> Result<u32, DecodeError> {
        Ok(u32::from_le_bytes(self.array("a u32")?))
    }

    /// A u64.
    pub fn get_u64(&mut self) -> Result<u64, DecodeError> {
        Ok(u64::from_le_bytes(self.array("a u64")?))
    }

    /// A usize (stored as u64).
    pub fn get_usize(&mut self) -> Result<usize, DecodeError> {
        let at = self.pos;
        let v = self.get_u64()?;
        usize::try_from(v).map_err(|_| DecodeError::TooLarge { at, value: v })
    }

    /// An i64.
    pub fn get_i64(&mut self) -> Result<i64, DecodeError> {
        Ok(i64::from_le_bytes(self.array("an i64")?))
    }

    /// An f64.
    pub fn get_f64(&mut self) -> Result<f64, DecodeError> {
        Ok(f64::from_bits(u64::from_le_bytes(self.array("an f64")?)))
    }

    /// Reads a length prefix and takes `len · elem` bytes.
    fn take_slice(
        &mut self,
        elem: u64,
        what: &'static str,
    ) -> Result<(usize, &'a [u8]), DecodeError> {
        let at = self.pos;
        let len = self.get_u64()?;
        let bytes = len
            .checked_mul(elem)
            .ok_or(DecodeError::TooLarge { at, value: len })?;
        let s = self.take(bytes, what)?;
        Ok((len as usize, s))
    }

    /// A length-prefixed byte string.
    pub fn get_bytes(&mut self) -> Result<&'a [u8], DecodeError> {
        Ok(self.take_slice(1, "a byte string")?.1)
    }

    /// A length-prefixed UTF-8 string.
    pub fn get_str(&mut self) -> Result<&'a str, DecodeError> {
        let at = self.pos;
        let b = self.get_bytes()?;
        std::str::from_utf8(b).map_err(|_| DecodeError::InvalidUtf8 { at })
    }

    /// A length-prefixed slice of f64.
    pub fn get_f64_vec(&mut self) -> Result<Vec<f64>, DecodeError> {
        let (_, s) = self.take_slice(8, "an f64 slice")?;
        Ok(s.chunks_exact(8)
            .map(|c| f64::from_bits(u64::from_le_bytes(c.try_into().unwrap_or([0; 8]))))
            .collect())
    }

    /// A length-prefixed slice of 3-vectors.
    pub fn get_vec3_vec(&mut self) -> Result<Vec<[f64; 3]>, DecodeError> {
        let (_, s) = self.take_slice(24, "a 3-vector slice")?;
        let f = |c: &[u8]| f64::from_bits(u64::from_le_bytes(c.try_into().unwrap_or([0; 8])));
        Ok(s.chunks_exact(24)
            .map(|c| [f(&c[0..8]), f(&c[8..16]), f(&c[16..24])])
            .collect())
    }

    /// A length-prefixed slice of u64.
    pub fn get_u64_vec(&mut self) -> Result<Vec<u64>, DecodeError> {
        let (_, s) = self.take_slice(8, "a u64 slice")?;
        Ok(s.chunks_exact(8)
            .map(|c| u64::from_le_bytes(c.try_into().unwrap_or([0; 8])))
            .collect())
    }

    /// A length-prefixed slice of u32.
    pub fn get_u32_vec(&mut self) -> Result<Vec<u32>, DecodeError> {
        let (_, s) = self.take_slice(4, "a u32 slice")?;
        Ok(s.chunks_exact(4)
            .map(|c| u32::from_le_bytes(c.try_into().unwrap_or([0; 4])))
            .collect())
    }
}
