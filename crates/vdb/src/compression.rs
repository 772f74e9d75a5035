//! Value arrays, written and read: "code 6, all values" arrays, zlib
//! compressed or raw, and on reading also the ACTIVE_MASK codes 0-6.

use std::io::{self, Write};

use flate2::write::ZlibEncoder;
use flate2::{Compression, Decompress, FlushDecompress, Status};

use crate::reader::{Reader, VdbError};
use crate::tree::bit;
use crate::value::{get_value, neg, put_value, Value};
use crate::writer::{Out, WriteOptions};
use crate::{CODE_ALL_VALUES, FLAG_ACTIVE_MASK, FLAG_ZIP};

/// zlib level: 1, the fastest, measured (`cargo bench --bench vdb`) at a
/// fraction of level 6's time for files a little larger.
pub(crate) const ZIP_LEVEL: u32 = 1;

/// Writes "code 6, all values" value arrays, zlib-compressing one at a time
/// with a reused encoder and buffers.
pub(crate) struct ValueArrays {
    pub(crate) half: bool,
    pub(crate) raw: Vec<u8>,
    pub(crate) spare: Vec<u8>,
    pub(crate) zip: Option<ZlibEncoder<Vec<u8>>>,
}

impl ValueArrays {
    pub(crate) fn new(opts: &WriteOptions) -> Self {
        ValueArrays {
            half: opts.half,
            raw: Vec::new(),
            spare: Vec::new(),
            // zlib format, as OpenVDB reads it; the level is ours (ZIP_LEVEL).
            zip: opts.zip.then(|| ZlibEncoder::new(Vec::new(), Compression::new(ZIP_LEVEL))),
        }
    }

    pub(crate) fn write<T: Value, W: Write>(
        &mut self,
        out: &mut Out<W>,
        values: impl Iterator<Item = T>,
    ) -> io::Result<()> {
        out.u8(CODE_ALL_VALUES)?;
        self.raw.clear();
        values.for_each(|v| put_value(v, self.half, &mut self.raw));
        let Some(enc) = self.zip.as_mut() else {
            return out.bytes(&self.raw);
        };
        enc.write_all(&self.raw)?;
        let mut z = enc.reset(std::mem::take(&mut self.spare))?;
        // Not smaller: a negative length and the raw bytes, as OpenVDB does.
        if z.len() < self.raw.len() {
            out.i64(z.len() as i64)?;
            out.bytes(&z)?;
        } else {
            out.i64(-(self.raw.len() as i64))?;
            out.bytes(&self.raw)?;
        }
        z.clear();
        self.spare = z;
        Ok(())
    }
}

/// How one grid's value arrays are stored, and reused buffers.
pub(crate) struct ArrayReader<'n, T: Value> {
    pub(crate) grid: &'n str,
    pub(crate) flags: u32,
    pub(crate) half: bool,
    pub(crate) background: T,
    pub(crate) inflate: Decompress,
    pub(crate) inflated: Vec<u8>,
}

impl<T: Value> ArrayReader<'_, T> {
    /// Read one value array of `slots` values whose active mask is `mask`
    /// into `out` (resized to `slots`), or only step over it when `out` is
    /// `None` (internal nodes' tile values, which the reader does not keep: no
    /// inflating).
    pub(crate) fn read(
        &mut self,
        c: &mut Reader,
        slots: usize,
        mask: &[u64],
        out: Option<&mut Vec<T>>,
    ) -> Result<(), VdbError> {
        let grid = self.grid;
        let code = c.u8()?;
        if code > CODE_ALL_VALUES {
            return Err(VdbError::Corrupt(format!("grid `{grid}`: value array code {code} at offset {}", c.pos - 1)));
        }
        let a: T = if matches!(code, 2 | 4 | 5) { c.value()? } else { self.background };
        let b: T = if code == 5 { c.value()? } else { self.background };
        let selection = if matches!(code, 3..=5) { Some(c.words(slots / 64)?) } else { None };
        let masked = self.flags & FLAG_ACTIVE_MASK != 0 && code != CODE_ALL_VALUES;
        let n = if masked { mask.iter().map(|w| w.count_ones() as usize).sum() } else { slots };
        let size = if self.half { 2 } else { 4 } * T::COMPONENTS;
        let nbytes = n * size;
        let data: &[u8] = if self.half && n == 0 {
            // OpenVDB writes an empty half array as nothing at all.
            &[]
        } else if self.flags & FLAG_ZIP != 0 {
            let k = c.i64()?;
            if k <= 0 {
                if k.unsigned_abs() != nbytes as u64 {
                    return Err(VdbError::Corrupt(format!(
                        "grid `{grid}`: raw array of {} bytes where {nbytes} are expected",
                        k.unsigned_abs()
                    )));
                }
                c.take(nbytes)?
            } else {
                let at = c.pos;
                let z = c.take(usize::try_from(k).unwrap_or(usize::MAX))?;
                if out.is_none() {
                    return Ok(());
                }
                self.inflate.reset(true);
                self.inflated.clear();
                self.inflated.resize(nbytes, 0);
                let status = self.inflate.decompress(z, &mut self.inflated, FlushDecompress::Finish);
                match status {
                    Ok(Status::StreamEnd) if self.inflate.total_out() == nbytes as u64 => {}
                    _ => {
                        return Err(VdbError::Corrupt(format!(
                            "grid `{grid}`: zlib data at offset {at} does not inflate to {nbytes} bytes"
                        )))
                    }
                }
                &self.inflated
            }
        } else {
            c.take(nbytes)?
        };
        let Some(out) = out else { return Ok(()) };
        out.clear();
        let mut vals = data.chunks_exact(size).map(|b| get_value::<T>(b, self.half));
        if !masked {
            out.extend(vals);
            return Ok(());
        }
        let bg = self.background;
        for s in 0..slots {
            let v = if bit(mask, s) {
                // n counted exactly the set bits, so this never runs dry.
                vals.next().unwrap_or(bg)
            } else {
                let sel = selection.as_ref().is_some_and(|m| bit(m, s));
                match (code, sel) {
                    (0, _) | (3, true) | (4, true) => bg,
                    (1, _) | (3, false) => neg(bg),
                    (5, true) => b,
                    _ => a,
                }
            };
            out.push(v);
        }
        Ok(())
    }
}
