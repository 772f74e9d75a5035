//! The bubbles' part of a state file: the bubbles, the sites and the step
//! count, little-endian, so a resumed run continues bit for bit.

use nalgebra::Vector3;

use super::super::Bubbles;
use super::System;

impl System {
    /// The bubble state for a resume file.
    pub fn encode(&self) -> Vec<u8> {
        let mut b = Vec::new();
        let f = |b: &mut Vec<u8>, v: f64| b.extend_from_slice(&v.to_le_bytes());
        b.extend_from_slice(&self.steps.to_le_bytes());
        b.extend_from_slice(&self.bubbles.next_id.to_le_bytes());
        f(&mut b, self.bubbles.burst);
        for c in [self.bubbles.bursts, self.bubbles.merges, self.bubbles.splits] {
            b.extend_from_slice(&c.to_le_bytes());
        }
        b.extend_from_slice(&(self.bubbles.len() as u64).to_le_bytes());
        for i in 0..self.bubbles.len() {
            for c in self.bubbles.x[i].iter().chain(self.bubbles.v[i].iter()) {
                f(&mut b, *c);
            }
            f(&mut b, self.bubbles.gas[i]);
            f(&mut b, self.bubbles.age[i]);
            b.extend_from_slice(&self.bubbles.id[i].to_le_bytes());
            b.push(self.bubbles.dry[i] as u8);
        }
        b.extend_from_slice(&(self.sites.x.len() as u64).to_le_bytes());
        for k in 0..self.sites.x.len() {
            f(&mut b, self.sites.held[k]);
            b.extend_from_slice(&self.sites.released[k].to_le_bytes());
        }
        b
    }

    /// Restore what `encode` wrote; `None` if it does not fit this scene.
    pub fn decode(&mut self, bytes: &[u8]) -> Option<()> {
        let mut r = Reader { b: bytes, at: 0 };
        self.steps = r.u64()?;
        let mut bb = Bubbles { next_id: r.u32()?, burst: r.f64()?, ..Default::default() };
        bb.bursts = r.u64()?;
        bb.merges = r.u64()?;
        bb.splits = r.u64()?;
        let n = r.u64()? as usize;
        for _ in 0..n {
            let x = Vector3::new(r.f64()?, r.f64()?, r.f64()?);
            let v = Vector3::new(r.f64()?, r.f64()?, r.f64()?);
            bb.x.push(x);
            bb.v.push(v);
            bb.gas.push(r.f64()?);
            bb.age.push(r.f64()?);
            bb.id.push(r.u32()?);
            bb.dry.push(r.u8()? != 0);
        }
        let ns = r.u64()? as usize;
        if ns != self.sites.x.len() {
            return None;
        }
        for k in 0..ns {
            self.sites.held[k] = r.f64()?;
            self.sites.released[k] = r.u32()?;
        }
        if r.at != bytes.len() {
            return None;
        }
        self.bubbles = bb;
        Some(())
    }
}

struct Reader<'a> {
    b: &'a [u8],
    at: usize,
}

impl Reader<'_> {
    fn take<const N: usize>(&mut self) -> Option<[u8; N]> {
        let s = self.b.get(self.at..self.at + N)?;
        self.at += N;
        s.try_into().ok()
    }
    fn u8(&mut self) -> Option<u8> {
        self.take::<1>().map(|b| b[0])
    }
    fn u32(&mut self) -> Option<u32> {
        self.take::<4>().map(u32::from_le_bytes)
    }
    fn u64(&mut self) -> Option<u64> {
        self.take::<8>().map(u64::from_le_bytes)
    }
    fn f64(&mut self) -> Option<f64> {
        self.take::<8>().map(f64::from_le_bytes)
    }
}
