//! The solver's neighbour lists: Verlet lists a skin wider than the
//! support, rebuilt whole when a particle has moved past the drift limit
//! or refreshed in part (docs/design/neighbour-lists.md), the
//! boundary -> fluid transpose, and the Morton order particles are kept in.

use super::Solver;
use crate::sph::hash::{SpatialHash, CHUNK};
use nalgebra::Vector3;
use rayon::prelude::*;
use std::time::Instant;

// The Verlet skin is the scene's, whose periodic-domain check needs it.
pub use crate::scene::SOLVER_SKIN as SKIN;

/// The search radius of tight lists, in supports: a part in a million
/// past the support, so a pair the kernel still weighs where its `q =
/// r / h` rounds below the support while `r^2` does not is listed as in a
/// skinned list.
pub(super) const TIGHT: f64 = 1.0 + 1e-6;

/// Interleave the low 21 bits of three integers (Morton code).
fn morton(c: [u64; 3]) -> u64 {
    fn spread(mut v: u64) -> u64 {
        v &= 0x1f_ffff;
        v = (v | v << 32) & 0x1f00000000ffff;
        v = (v | v << 16) & 0x1f0000ff0000ff;
        v = (v | v << 8) & 0x100f00f00f00f00f;
        v = (v | v << 4) & 0x10c30c30c30c30c3;
        v = (v | v << 2) & 0x1249249249249249;
        v
    }
    spread(c[0]) | spread(c[1]) << 1 | spread(c[2]) << 2
}

impl Solver {
    /// Sort particles along a Morton curve of kernel-sized cells (ties by
    /// id), for cache locality. Called only at frame boundaries.
    pub fn reorder(&mut self) {
        let n = self.p.len();
        if n == 0 {
            return;
        }
        let inv = 1.0 / self.kernel.s;
        let mut lo = [f64::INFINITY; 3];
        for x in &self.p.x {
            for a in 0..3 {
                lo[a] = lo[a].min(x[a]);
            }
        }
        let mut keys: Vec<(u64, u32, u32)> = (0..n)
            .map(|i| {
                let x = &self.p.x[i];
                let c = [0, 1, 2].map(|a| (((x[a] - lo[a]) * inv).floor().clamp(0.0, 2_097_151.0)) as u64);
                (morton(c), self.p.id[i], i as u32)
            })
            .collect();
        keys.sort_unstable();
        let order: Vec<u32> = keys.iter().map(|k| k.2).collect();
        self.p.permute(&order);
        self.lists_valid = false;
    }

    /// The transpose of the fluid -> boundary lists: for each boundary
    /// particle with fluid in reach, its fluid neighbours in index order.
    fn build_reverse_boundary_lists(&mut self) {
        let nb = self.boundary.len();
        self.bcount.clear();
        self.bcount.resize(nb + 1, 0);
        for i in 0..self.p.len() {
            for &b in self.bnbr.of(i) {
                self.bcount[b as usize + 1] += 1;
            }
        }
        self.bactive.clear();
        for b in 0..nb {
            if self.bcount[b + 1] > 0 {
                self.bactive.push(b as u32);
            }
            self.bcount[b + 1] += self.bcount[b];
        }
        self.brev.resize(self.bcount[nb] as usize, 0);
        self.bcursor.clone_from(&self.bcount);
        for i in 0..self.p.len() {
            for &b in self.bnbr.of(i) {
                let c = &mut self.bcursor[b as usize];
                self.brev[*c as usize] = i as u32;
                *c += 1;
            }
        }
        self.no_wall_pressure.resize(nb, 0.0);
    }

    /// How far a particle may move from its anchor before lists are made
    /// again: half the skin when all lists are built at once (each of a
    /// pair then moved at most half, together at most the skin), a quarter
    /// when they are refreshed in part (`Solver::refresh_lists`).
    pub fn drift_limit(&self) -> f64 {
        if self.scheme.refreshes_lists_in_part() {
            0.25 * self.skin
        } else {
            0.5 * self.skin
        }
    }

    /// Rebuild the neighbour lists if they are invalid or a particle moved
    /// past the drift limit since its anchor.
    ///
    /// With DFSPH, fluid lists that did not last (a refresh found a whole
    /// rebuild due) are built again tight, without the skin, for as long
    /// as many particles keep moving past the drift limit in a step: a
    /// pour's stream does, and lists a skin wide then cost 1.15^3 = 1.5
    /// times the pairs to find, sort and read, only to be rebuilt at the
    /// next step. A tight list is the skinned list without the pairs
    /// beyond the support (the same ascending order), which every sum
    /// skips, so the results are the same. Each frame starts with
    /// invalid lists (the particles are reordered), so a resumed run makes
    /// the same choices.
    pub fn update_lists(&mut self) {
        // DFSPH's step moves the stream past the drift limit every step, so
        // its lists are refreshed in part, in ascending index; WCSPH's ten
        // times shorter step keeps its lists for several steps, and they
        // keep the order (and the outputs) they always had.
        let partial = self.scheme.refreshes_lists_in_part();
        let t0 = Instant::now();
        let valid = self.lists_valid && self.anchor.len() <= self.p.len();
        let keep = valid && if self.tight { self.unmoved() } else { self.refresh_lists(partial) };
        if !keep {
            let tight = partial && valid && (!self.tight || self.many_fast());
            if tight {
                self.tight_grid.build(&self.p.x);
                self.nbr.build(&self.tight_grid, &self.p.x);
            } else {
                self.grid.build(&self.p.x);
                self.nbr.build(&self.grid, &self.p.x);
            }
            self.bnbr.build(&self.bgrid, &self.p.x);
            self.build_reverse_boundary_lists();
            self.anchor.clone_from(&self.p.x);
            self.lists_valid = true;
            self.tight = tight;
            self.rebuilds += 1;
            self.tight_rebuilds += tight as u64;
        }
        self.timing.lists += t0.elapsed();
    }

    /// Tight lists are valid: no particle came or moved since they were
    /// built.
    fn unmoved(&self) -> bool {
        let (x, anchor) = (&self.p.x, &self.anchor);
        anchor.len() == x.len() && (0..x.len()).into_par_iter().all(|i| x[i] == anchor[i])
    }

    /// Whether listed particle `i` has moved past the drift limit since
    /// its anchor (it is fast, [`Solver::refresh_lists`]).
    #[inline]
    fn drifted(&self, i: usize) -> bool {
        let d = self.drift_limit();
        self.forces.domain.delta(&self.p.x[i], &self.anchor[i]).norm_squared() > d * d
    }

    /// Too many fast particles (moved past the drift limit, or new) out of
    /// `n` for a refresh in part: more than an eighth.
    fn too_many_fast(fast: usize, n: usize) -> bool {
        fast * 8 > n
    }

    /// More particles are fast than a refresh in part takes.
    fn many_fast(&self) -> bool {
        let (n, listed) = (self.p.len(), self.anchor.len());
        let fast = (0..listed).into_par_iter().filter(|&i| self.drifted(i)).count();
        Self::too_many_fast(fast + n - listed, n)
    }

    /// A fluid or wall pair within the support that the lists miss, found
    /// through fresh hashes of the current positions (for tests). `None`
    /// when the lists are complete or not built.
    #[doc(hidden)]
    pub fn missing_pair(&self) -> Option<(usize, usize, bool)> {
        if !self.lists_valid {
            return None;
        }
        let (dom, x) = (self.forces.domain, &self.p.x);
        let mut fluid = SpatialHash::with_domain(self.kernel.s, dom);
        fluid.build(x);
        let mut walls = SpatialHash::with_domain(self.kernel.s, dom);
        walls.build(&self.boundary.x);
        (0..x.len()).into_par_iter().find_map_first(|i| {
            let mut miss = None;
            fluid.for_each_near(&x[i], |j, _| {
                if miss.is_none() && !self.nbr.of(i).contains(&(j as u32)) {
                    miss = Some((i, j, false));
                }
            });
            walls.for_each_near(&x[i], |b, _| {
                if miss.is_none() && !self.bnbr.of(i).contains(&(b as u32)) {
                    miss = Some((i, b, true));
                }
            });
            miss
        })
    }

    /// Valid lists brought up to date in part, if that is worth it. A
    /// particle is fast when it has moved more than the drift limit `d =
    /// skin / 4` from its anchor, or was just emitted. The lists of the
    /// fast particles are made again, with those of every particle within
    /// `s + 3 d` of one, by whole chunks, and only the fast particles'
    /// anchors move. In a pour the stream and the splash move a skin a step
    /// while the glass's liquid barely moves, and a full rebuild every step
    /// cost more than the pressure solve. Returns false when a full rebuild
    /// is due (any particle fast without `partial`; many fast particles,
    /// most chunks touched, or a periodic domain).
    ///
    /// Why every pair within `s` stays listed. Take particle `i`, its list
    /// made at time `T` (holding all within `s + skin` then), and a
    /// partner `j`. An anchor moves only when its particle's list is made,
    /// so `i`'s anchor is at least as old as `T`, and `i` moved at most `2
    /// d` since `T` (it was within `d` of the anchor then and is now). If
    /// `j`'s anchor is older than `T` too, `j` also moved at most `2 d`: the
    /// two closed in by at most `4 d = skin`. If `j`'s anchor moved after
    /// `T`, at time `A`, `j` was fast then and `i`'s list was not made, so
    /// `i` was more than `s + 3 d` away; since `A`, `j` moved at most `d` and
    /// `i` at most `2 d`, so they are still `s` apart. (With half the skin
    /// for `d`, or with every remade list moving its anchor, a partner that
    /// drifts back and forth, or on and on, while its neighbours' lists are
    /// remade could close in by more than the skin: the tests
    /// `a_partner_drifting_past_a_remade_list_stays_listed` and
    /// `a_partner_drifting_on_through_remade_lists_is_listed`.)
    fn refresh_lists(&mut self, partial: bool) -> bool {
        let n = self.p.len();
        let listed = self.anchor.len();
        let d = self.drift_limit();
        let dom = self.forces.domain;
        if !partial {
            return listed == n && !(0..listed).into_par_iter().any(|i| self.drifted(i));
        }
        let mut fast: Vec<usize> = (0..listed).into_par_iter().filter(|&i| self.drifted(i)).collect();
        fast.extend(listed..n);
        if fast.is_empty() {
            return true;
        }
        if dom.periodic || Self::too_many_fast(fast.len(), n) {
            return false;
        }
        self.grid.build(&self.p.x);
        let nchunks = n.div_ceil(CHUNK);
        let reach = self.kernel.s + 3.0 * d;
        let (grid, x) = (&self.grid, &self.p.x);
        let touched: Vec<Vec<usize>> = fast
            .par_iter()
            .map(|&i| {
                let mut near = vec![i / CHUNK];
                grid.for_each_in_ball(&x[i], reach, |j, _| near.push(j / CHUNK));
                near.sort_unstable();
                near.dedup();
                near
            })
            .collect();
        let mut redo = vec![false; nchunks];
        for c in touched.iter().flatten() {
            redo[*c] = true;
        }
        let count = redo.iter().filter(|r| **r).count();
        if count * 2 > nchunks {
            return false;
        }
        self.nbr.rebuild(&self.grid, &self.p.x, Some(&redo));
        self.bnbr.rebuild(&self.bgrid, &self.p.x, Some(&redo));
        self.build_reverse_boundary_lists();
        self.anchor.resize(n, Vector3::zeros());
        for &i in &fast {
            self.anchor[i] = self.p.x[i];
        }
        self.partial_rebuilds += 1;
        true
    }
}
