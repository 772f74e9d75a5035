//! Full-precision solver state per frame, `<out>/state/state.<frame:04>.bin`,
//! for bit-exact resume. Little-endian binary, written by hand because it is
//! a private, versioned dump of f64 arrays that no general format fits
//! better:
//!
//! ```text
//! magic "FROTHST1" | u32 version | 64 bytes scene hash (hex) | u32 frame
//! f64 time | u64 step | f64 last dt | u64 removed | u64 n | u32 nf
//! n x 3 f64 positions | n x 3 f64 velocities | n u32 ids | n u8 fluids
//! n x nf f64 mass fractions (nf = 0 when the scene does not mix)
//! u64 ng | ng f64 dissolved gas (ng = 0 without bubbles, else n)
//! u64 ne | ne bytes of the bubble system's own state (`bubbles::system`)
//! 32 bytes SHA-256 of everything before
//! ```
//! The checksum turns a truncated or altered file into a clear error.

use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};

const MAGIC: &[u8; 8] = b"FROTHST1";
const VERSION: u32 = 3;

#[derive(Debug, Clone, PartialEq)]
pub struct State {
    pub scene_hash: String,
    pub frame: u32,
    pub time: f64,
    pub step: u64,
    pub last_dt: f64,
    pub removed: u64,
    pub x: Vec<[f64; 3]>,
    pub v: Vec<[f64; 3]>,
    pub id: Vec<u32>,
    pub fluid: Vec<u8>,
    /// Mass fractions, `nf` per particle.
    pub nf: u32,
    pub c: Vec<f64>,
    /// Dissolved gas per particle (empty without bubbles).
    pub gas: Vec<f64>,
    /// The bubble system's state (empty without bubbles).
    pub extra: Vec<u8>,
}

#[derive(Debug, thiserror::Error)]
pub enum StateError {
    #[error("{path}: {source}")]
    Io { path: PathBuf, source: std::io::Error },
    #[error("{path}: not a froth state file or damaged: {reason}")]
    Format { path: PathBuf, reason: String },
}

pub fn encode(s: &State) -> Vec<u8> {
    let n = s.x.len();
    let mut b = Vec::with_capacity(128 + n * 53);
    b.extend_from_slice(MAGIC);
    b.extend_from_slice(&VERSION.to_le_bytes());
    let mut hash = [b'0'; 64];
    for (d, c) in hash.iter_mut().zip(s.scene_hash.bytes()) {
        *d = c;
    }
    b.extend_from_slice(&hash);
    b.extend_from_slice(&s.frame.to_le_bytes());
    b.extend_from_slice(&s.time.to_le_bytes());
    b.extend_from_slice(&s.step.to_le_bytes());
    b.extend_from_slice(&s.last_dt.to_le_bytes());
    b.extend_from_slice(&s.removed.to_le_bytes());
    b.extend_from_slice(&(n as u64).to_le_bytes());
    b.extend_from_slice(&s.nf.to_le_bytes());
    for arr in [&s.x, &s.v] {
        for p in arr.iter() {
            for c in p {
                b.extend_from_slice(&c.to_le_bytes());
            }
        }
    }
    for i in &s.id {
        b.extend_from_slice(&i.to_le_bytes());
    }
    b.extend_from_slice(&s.fluid);
    for c in &s.c {
        b.extend_from_slice(&c.to_le_bytes());
    }
    b.extend_from_slice(&(s.gas.len() as u64).to_le_bytes());
    for g in &s.gas {
        b.extend_from_slice(&g.to_le_bytes());
    }
    b.extend_from_slice(&(s.extra.len() as u64).to_le_bytes());
    b.extend_from_slice(&s.extra);
    let digest = Sha256::digest(&b);
    b.extend_from_slice(&digest);
    b
}

pub fn write(path: &Path, s: &State) -> Result<(), StateError> {
    super::atomic::write_atomic(path, &encode(s)).map_err(|source| StateError::Io { path: path.into(), source })
}

struct Cursor<'a> {
    b: &'a [u8],
    at: usize,
}

impl Cursor<'_> {
    fn take<const N: usize>(&mut self) -> [u8; N] {
        let mut out = [0u8; N];
        out.copy_from_slice(&self.b[self.at..self.at + N]);
        self.at += N;
        out
    }
    fn f64(&mut self) -> f64 {
        f64::from_le_bytes(self.take())
    }
    fn u64(&mut self) -> u64 {
        u64::from_le_bytes(self.take())
    }
    fn u32(&mut self) -> u32 {
        u32::from_le_bytes(self.take())
    }
}

const HEADER: usize = 8 + 4 + 64 + 4 + 8 + 8 + 8 + 8 + 8 + 4;

pub fn decode(path: &Path, b: &[u8]) -> Result<State, StateError> {
    let bad = |reason: String| StateError::Format { path: path.into(), reason };
    if b.len() < HEADER + 32 || &b[..8] != MAGIC {
        return Err(bad(format!("{} bytes, no froth state header", b.len())));
    }
    let (body, sum) = b.split_at(b.len() - 32);
    let mut c = Cursor { b: body, at: 8 };
    let version = c.u32();
    if version != VERSION {
        return Err(bad(format!("version {version}, this froth reads {VERSION}")));
    }
    let hash: [u8; 64] = c.take();
    let frame = c.u32();
    let time = c.f64();
    let step = c.u64();
    let last_dt = c.f64();
    let removed = c.u64();
    let n = c.u64();
    let nf = c.u32();
    let truncated = |want: u128| {
        bad(format!("truncated: {n} particles need {want} bytes before the checksum, found {}", body.len()))
    };
    let base = (n as u128) * (53 + 8 * nf as u128) + HEADER as u128;
    let len = body.len() as u128;
    if len < base + 16 {
        return Err(truncated(base + 16));
    }
    let at_u64 = |at: u128| u64::from_le_bytes(body[at as usize..at as usize + 8].try_into().expect("8 bytes")) as u128;
    let ng = at_u64(base);
    if ng != 0 && ng != n as u128 {
        return Err(bad(format!("{ng} gas values for {n} particles")));
    }
    let after_gas = base + 8 + 8 * ng;
    if len < after_gas + 8 {
        return Err(truncated(after_gas + 8));
    }
    let ne = at_u64(after_gas);
    if len != after_gas + 8 + ne {
        return Err(truncated(after_gas + 8 + ne));
    }
    if Sha256::digest(body).as_slice() != sum {
        return Err(bad("checksum mismatch (the file was altered or cut)".into()));
    }
    let n = n as usize;
    let vec3 = |c: &mut Cursor| -> Vec<[f64; 3]> { (0..n).map(|_| [c.f64(), c.f64(), c.f64()]).collect() };
    let x = vec3(&mut c);
    let v = vec3(&mut c);
    let id = (0..n).map(|_| c.u32()).collect();
    let fluid = body[c.at..c.at + n].to_vec();
    c.at += n;
    let fr = (0..n * nf as usize).map(|_| c.f64()).collect();
    let ng = c.u64() as usize;
    let gas = (0..ng).map(|_| c.f64()).collect();
    let ne = c.u64() as usize;
    let extra = body[c.at..c.at + ne].to_vec();
    Ok(State {
        scene_hash: String::from_utf8_lossy(&hash).into_owned(),
        frame,
        time,
        step,
        last_dt,
        removed,
        x,
        v,
        id,
        fluid,
        nf,
        c: fr,
        gas,
        extra,
    })
}

pub fn read(path: &Path) -> Result<State, StateError> {
    let b = std::fs::read(path).map_err(|source| StateError::Io { path: path.into(), source })?;
    decode(path, &b)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> State {
        State {
            scene_hash: "ab".repeat(32),
            frame: 3,
            time: 0.08,
            step: 123,
            last_dt: 1e-4,
            removed: 2,
            x: vec![[1.0, 2.0, 3.0], [0.1, f64::MIN_POSITIVE, -0.0]],
            v: vec![[0.5, 0.25, 0.125], [9.0, 8.0, 7.0]],
            id: vec![7, 9],
            fluid: vec![0, 1],
            nf: 2,
            c: vec![0.25, 0.75, 1.0, 0.0],
            gas: vec![0.15, 0.1],
            extra: vec![1, 2, 3],
        }
    }

    #[test]
    fn round_trip_is_exact() {
        let s = sample();
        let b = encode(&s);
        assert_eq!(decode(Path::new("t"), &b).unwrap(), s);
    }

    #[test]
    fn truncation_and_corruption_are_errors() {
        let b = encode(&sample());
        for cut in [0, 5, 50, HEADER, b.len() - 33, b.len() - 1] {
            let e = decode(Path::new("s.bin"), &b[..cut]).unwrap_err().to_string();
            assert!(e.starts_with("s.bin:"), "{e}");
        }
        let mut c = b.clone();
        c[HEADER + 3] ^= 1;
        assert!(decode(Path::new("s.bin"), &c).unwrap_err().to_string().contains("checksum"));
    }
}
