//! The particles' state, structure of arrays: what the solver steps, the
//! bubbles read, and a state file holds.

use nalgebra::Vector3;

/// Structure-of-arrays particle storage.
#[derive(Debug, Default, Clone)]
pub struct Particles {
    pub x: Vec<Vector3<f64>>,
    pub v: Vec<Vector3<f64>>,
    pub id: Vec<u32>,
    pub fluid: Vec<u8>,
    /// Mass fractions, `nf` per particle (empty when the scene does not mix).
    pub c: Vec<f64>,
    pub nf: usize,
    /// Dissolved gas per particle, as a volume fraction of free gas (empty
    /// when the scene has no `[bubbles]`); `bubbles::System` evolves it.
    pub gas: Vec<f64>,
}

impl Particles {
    pub fn len(&self) -> usize {
        self.x.len()
    }
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }
    /// Reorder to `order` (`order[k]` is the particle that goes to `k`).
    pub fn permute(&mut self, order: &[u32]) {
        fn apply<T: Copy>(v: &mut Vec<T>, order: &[u32]) {
            let n: Vec<T> = order.iter().map(|&i| v[i as usize]).collect();
            *v = n;
        }
        apply(&mut self.x, order);
        apply(&mut self.v, order);
        apply(&mut self.id, order);
        apply(&mut self.fluid, order);
        if !self.gas.is_empty() {
            apply(&mut self.gas, order);
        }
        if self.nf > 0 {
            let nf = self.nf;
            let c: Vec<f64> =
                order.iter().flat_map(|&i| self.c[i as usize * nf..(i as usize + 1) * nf].to_vec()).collect();
            self.c = c;
        }
    }
    /// Keep the particles whose `keep` is true, in order.
    pub fn retain(&mut self, keep: &[bool]) {
        fn apply<T: Copy>(v: &mut Vec<T>, keep: &[bool]) {
            let mut k = keep.iter();
            v.retain(|_| *k.next().unwrap_or(&true));
        }
        apply(&mut self.x, keep);
        apply(&mut self.v, keep);
        apply(&mut self.id, keep);
        apply(&mut self.fluid, keep);
        if !self.gas.is_empty() {
            apply(&mut self.gas, keep);
        }
        if self.nf > 0 {
            let nf = self.nf;
            let c: Vec<f64> = self.c.chunks(nf).zip(keep).filter(|(_, k)| **k).flat_map(|(c, _)| c.to_vec()).collect();
            self.c = c;
        }
    }
}
