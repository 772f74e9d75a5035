//! POV-Ray 3.7 `df3` density files: a dense voxel grid POV-Ray reads as a
//! `density_file` pattern (froth's dye media, `volume::media`).
//!
//! The format: a 6-byte header of three big-endian `u16` sizes (x, y, z),
//! then the voxels with x fastest, then y, then z, each a big-endian
//! unsigned integer of 1, 2 or 4 bytes. Nothing in the file says the
//! width: POV-Ray infers it from the file size, `(len - 6) / (x y z)`, and
//! reads a value `n` as `n / max`, in 0..1. froth writes 16-bit voxels,
//! twice the 8-bit size (a 256^3 grid is 32 MB, the most froth writes):
//! a dye's density scales an absorption of hundreds per metre, so across 5
//! cm of ink one 8-bit step (1/255) changes the light let through by 7%, a
//! visible band in a smooth gradient, where a 16-bit step changes it by
//! 0.03%. Each axis holds at most 65535 voxels. The file has no room for
//! metadata; the include that uses it carries froth's version, the frame
//! and the settings hash.
//!
//! Written by hand: no maintained crate writes df3, and the format is a
//! header and a byte array.

use std::fmt;
use std::path::{Path, PathBuf};

/// The largest size of an axis (the header's `u16`).
pub const MAX_SIZE: usize = u16::MAX as usize;
/// Header bytes.
pub const HEADER: usize = 6;

/// A dense grid of values in 0..1, x fastest, then y, then z.
#[derive(Debug, Clone, PartialEq)]
pub struct Df3 {
    pub size: [usize; 3],
    pub values: Vec<f32>,
}

/// A df3 file as read: its sizes, bytes per voxel and the integers stored.
#[derive(Debug, Clone, PartialEq)]
pub struct Df3File {
    pub size: [usize; 3],
    /// 1, 2 or 4.
    pub width: usize,
    pub raw: Vec<u32>,
}

impl Df3File {
    /// The value of voxel `(i, j, k)` as POV-Ray reads it: `n / max`.
    pub fn value(&self, i: usize, j: usize, k: usize) -> f64 {
        let [sx, sy, _] = self.size;
        let max = match self.width {
            1 => u8::MAX as f64,
            2 => u16::MAX as f64,
            _ => u32::MAX as f64,
        };
        self.raw[(k * sy + j) * sx + i] as f64 / max
    }
}

/// What is wrong with a df3 file.
#[derive(Debug)]
pub enum Df3ErrorKind {
    Io(std::io::Error),
    /// An axis of `n` voxels: zero, or over [`MAX_SIZE`].
    Size {
        axis: char,
        n: usize,
    },
    /// Values that do not fill the sizes.
    Values {
        expected: usize,
        got: usize,
    },
    /// A file whose length is no whole number of 1, 2 or 4-byte voxels.
    Length {
        size: [usize; 3],
        len: usize,
    },
}

impl fmt::Display for Df3ErrorKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Df3ErrorKind::Io(e) => write!(f, "{e}"),
            Df3ErrorKind::Size { axis, n } => {
                write!(f, "{n} voxels along {axis}; a df3 axis holds 1 to {MAX_SIZE}")
            }
            Df3ErrorKind::Values { expected, got } => write!(f, "{got} values for {expected} voxels"),
            Df3ErrorKind::Length { size, len } => write!(
                f,
                "{len} bytes is no df3 of {} x {} x {} voxels (6 + 1, 2 or 4 bytes a voxel)",
                size[0], size[1], size[2]
            ),
        }
    }
}

/// Error of reading or writing a df3 file: the file, then what is wrong.
#[derive(Debug)]
pub struct Df3Error {
    pub path: PathBuf,
    pub kind: Df3ErrorKind,
}

impl fmt::Display for Df3Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.path.display(), self.kind)
    }
}

impl std::error::Error for Df3Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match &self.kind {
            Df3ErrorKind::Io(e) => Some(e),
            _ => None,
        }
    }
}

fn check_size(size: [usize; 3]) -> Result<usize, Df3ErrorKind> {
    for (n, axis) in size.iter().zip(['x', 'y', 'z']) {
        if *n == 0 || *n > MAX_SIZE {
            return Err(Df3ErrorKind::Size { axis, n: *n });
        }
    }
    Ok(size.iter().product())
}

/// The file's bytes, 16 bits a voxel: `round(v * 65535)` of each value
/// clamped to 0..1 (NaN as 0).
pub fn encode(d: &Df3) -> Result<Vec<u8>, Df3ErrorKind> {
    let n = check_size(d.size)?;
    if d.values.len() != n {
        return Err(Df3ErrorKind::Values { expected: n, got: d.values.len() });
    }
    let mut out = Vec::with_capacity(HEADER + 2 * n);
    for s in d.size {
        out.extend_from_slice(&(s as u16).to_be_bytes());
    }
    for &v in &d.values {
        let v = if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) };
        out.extend_from_slice(&((v as f64 * u16::MAX as f64).round() as u16).to_be_bytes());
    }
    Ok(out)
}

/// Write `d` to `path` atomically (`formats::atomic`); a grid of a bad
/// size is refused before any file is made.
pub fn write_file(path: &Path, d: &Df3) -> Result<(), Df3Error> {
    let err = |kind| Df3Error { path: path.to_path_buf(), kind };
    let bytes = encode(d).map_err(err)?;
    crate::formats::atomic::write_atomic(path, &bytes).map_err(|e| err(Df3ErrorKind::Io(e)))
}

/// Parse a df3 file's bytes, as POV-Ray does: the width from the length.
pub fn decode(bytes: &[u8]) -> Result<Df3File, Df3ErrorKind> {
    if bytes.len() < HEADER {
        return Err(Df3ErrorKind::Length { size: [0; 3], len: bytes.len() });
    }
    let s = |a: usize| u16::from_be_bytes([bytes[2 * a], bytes[2 * a + 1]]) as usize;
    let size = [s(0), s(1), s(2)];
    let n = check_size(size)?;
    let body = bytes.len() - HEADER;
    let width = [1, 2, 4].into_iter().find(|w| body == w * n).ok_or(Df3ErrorKind::Length { size, len: bytes.len() })?;
    let raw = bytes[HEADER..]
        .chunks_exact(width)
        .map(|c| match width {
            1 => c[0] as u32,
            2 => u16::from_be_bytes([c[0], c[1]]) as u32,
            _ => u32::from_be_bytes([c[0], c[1], c[2], c[3]]),
        })
        .collect();
    Ok(Df3File { size, width, raw })
}

/// Read the df3 file at `path`.
pub fn read_file(path: &Path) -> Result<Df3File, Df3Error> {
    let err = |kind| Df3Error { path: path.to_path_buf(), kind };
    let bytes = std::fs::read(path).map_err(|e| err(Df3ErrorKind::Io(e)))?;
    decode(&bytes).map_err(err)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_is_big_endian_sizes_then_x_fastest_16_bit_voxels() {
        let d = Df3 { size: [2, 1, 2], values: vec![0.0, 1.0, 0.5, 2.0] };
        let b = encode(&d).unwrap();
        assert_eq!(&b[..6], &[0, 2, 0, 1, 0, 2]);
        assert_eq!(&b[6..], &[0, 0, 0xff, 0xff, 0x80, 0x00, 0xff, 0xff]);
        let r = decode(&b).unwrap();
        assert_eq!((r.size, r.width), ([2, 1, 2], 2));
        assert_eq!(r.raw, [0, 65535, 32768, 65535]);
    }

    #[test]
    fn widths_come_from_the_length() {
        let mut b = vec![0, 1, 0, 1, 0, 2, 7, 9];
        assert_eq!(decode(&b).unwrap().width, 1);
        b.extend([0, 0]);
        assert_eq!(decode(&b).unwrap().raw, [7 * 256 + 9, 0]);
        b.push(1);
        assert!(matches!(decode(&b), Err(Df3ErrorKind::Length { .. })));
    }
}
