//! Verlet contact lists for the bubbles (Verlet 1967; the standard
//! molecular-dynamics skin method).
//!
//! Each bubble keeps the bubbles that were within `reach + skin` of it
//! when the lists were built and near enough to touch within the skin
//! (`d < r_i + r_j + gap + skin`, `gap` the farthest two bubbles act apart:
//! a dry bond's stretch), in ascending index order. While no bubble has
//! moved and grown by half the skin since, every pair closer than `reach`
//! that can act is in the lists, so a step reads a short list instead of
//! searching the hash's buckets: in sparse bubbles most lists are empty, in
//! dense foam a list holds the few bubbles around it (the reach is set by
//! the largest radii, so most pairs within it are too small to touch: in
//! the ale's head 65 partners a bubble within the reach, about 20 that can
//! touch). A bubble that drifts further is listed again on its own (as a
//! bubble a rule moved, below), so a few fast bubbles at a long step cost
//! their own searches instead of a rebuild of every list (in the stout's
//! head at DFSPH's 1 ms step, rebuilds were a third of the run).
//!
//! The results never depend on when the lists were built: a step keeps the
//! pairs closer than `reach` (the same set whatever the list) and sums them
//! in ascending index (the same order). A resumed run, which builds fresh
//! lists, therefore gives the same bytes as one that did not stop.
//!
//! Bubbles added since a build (nucleation, splitting) are inserted
//! through a hash of the current positions, and so are bubbles a rule
//! moved at once (a merged or a split bubble jumps by a fraction of its
//! radius); removed ones are dropped and the indices renumbered, which keeps
//! every list ascending. The lists stay symmetric: `j` is in `i`'s list
//! exactly when `i` is in `j`'s.

use nalgebra::Vector3;
use rayon::prelude::*;

use crate::sph::hash::{NearBuckets, SpatialHash};

/// The skin, in contact reaches: larger lists that last longer.
pub const SKIN: f64 = 0.3;
/// The skin of lists built again before a whole step was out (a pour's
/// rising bubbles drift past half of any skin each step): the lists hold
/// the pairs a step reads and few more.
pub const TIGHT_SKIN: f64 = 0.1;

/// Above this many bubbles added since the build (and a tenth of the
/// bubbles), a rebuild is cheaper than inserting them one by one.
const MAX_INSERT: usize = 4096;
/// Partners a bubble has on average in lists long enough for the fine
/// hash (see [`Pairs::build`]).
const DENSE_LISTS: usize = 8;

/// The lists and what they were built for.
#[derive(Debug, Default, Clone)]
pub struct Pairs {
    /// Per bubble, its partners in ascending index.
    near: Vec<Vec<u32>>,
    /// Where each bubble was when it entered the lists, and its radius.
    x_ref: Vec<Vector3<f64>>,
    r_ref: Vec<f64>,
    /// Listed bubbles a rule moved, to list again (ascending).
    moved: Vec<u32>,
    /// The contact reach the lists were built for (they hold the pairs
    /// within `reach (1 + skin)` that can touch within the skin).
    reach: f64,
    /// The hash the lists are built with (support `reach (1 + SKIN)`).
    hash: SpatialHash,
    /// Builds so far (a diagnostic).
    pub builds: u64,
    /// The skin of the lists (`SKIN`, or `TIGHT_SKIN`), in reaches.
    skin: f64,
    /// Checks ([`Pairs::stale`]) since the build; a step makes two.
    checks: u32,
}

impl Pairs {
    /// Bubbles the lists cover (the first `len` of the set).
    pub fn len(&self) -> usize {
        self.near.len()
    }

    /// The contact reach the lists were built for.
    pub fn reach(&self) -> f64 {
        self.reach
    }

    pub fn is_empty(&self) -> bool {
        self.near.is_empty()
    }

    /// Forget the lists (after the bubbles were reordered).
    pub fn clear(&mut self) {
        self.near.clear();
        self.x_ref.clear();
        self.r_ref.clear();
        self.moved.clear();
    }

    /// Note that a rule moved listed bubble `i` by more than the motion
    /// does: [`Pairs::refresh`] lists it again.
    pub fn mark_moved(&mut self, i: usize) {
        if i < self.near.len() {
            if let Err(at) = self.moved.binary_search(&(i as u32)) {
                self.moved.insert(at, i as u32);
            }
        }
    }

    /// Whether bubbles at `x` wait for [`Pairs::refresh`] (added or moved
    /// since the build).
    pub fn pending(&self, x: &[Vector3<f64>]) -> bool {
        self.near.len() < x.len() || !self.moved.is_empty()
    }

    /// The partners of bubble `i` listed (see the module text).
    pub fn of(&self, i: usize) -> &[u32] {
        &self.near[i]
    }

    /// Bring the lists up to `x`, radii `r` and this `reach`: returns
    /// whether they must be rebuilt (the reach changed, bubbles went
    /// missing, or too many were added or moved to insert). Otherwise each
    /// listed bubble that has drifted and grown by half the skin or more
    /// since it entered is marked to be listed again ([`Pairs::refresh`]),
    /// so one fast bubble costs its own search, not a rebuild of every list.
    pub fn stale(&mut self, x: &[Vector3<f64>], r: &[f64], reach: f64) -> bool {
        let listed = self.near.len();
        if reach != self.reach || listed == 0 || listed > x.len() {
            return true;
        }
        self.checks += 1;
        let half = 0.5 * self.skin * reach;
        let drifted: Vec<u32> = x[..listed]
            .par_iter()
            .zip(self.x_ref.par_iter())
            .zip(r.par_iter().zip(self.r_ref.par_iter()))
            .enumerate()
            .filter(|(_, ((a, b), (ra, rb)))| (*a - *b).norm() + (*ra - *rb).max(0.0) >= half)
            .map(|(i, _)| i as u32)
            .collect();
        for i in drifted {
            self.mark_moved(i as usize);
        }
        let added = x.len() - listed + self.moved.len();
        added > MAX_INSERT.max(x.len() / 10)
    }

    /// Build the lists for bubbles at `x` of radii `r` acting up to `gap`
    /// apart; `sparse` picks the hash's kind as for the contact hash.
    pub fn build(&mut self, x: &[Vector3<f64>], r: &[f64], gap: f64, reach: f64, sparse: bool) {
        // Lists that did not last a step (two checks) gain nothing from a
        // wide skin but longer lists to read: the next are tight. Which
        // skin never changes a result (the module text).
        self.skin = if self.builds > 0 && self.checks <= 2 { TIGHT_SKIN } else { SKIN };
        self.checks = 0;
        let support = reach * (1.0 + self.skin);
        // Bubbles whose last lists were long (a head: 31 to 65 partners
        // each in the ale's pour) are listed through the fine hash, whose
        // queries read about 2.5 times the ball's volume in candidates
        // against the sparse hash's 15, without a branch per candidate: the
        // same lists, since each is sorted. Frame 47 of the ale (217,635
        // bubbles, 65 partners each) built in 220 ms against 440.
        let listed: usize = self.near.iter().map(Vec::len).sum();
        let dense = !sparse || listed >= DENSE_LISTS * self.near.len().max(1);
        if dense {
            self.hash.reshape_fine(support);
        } else {
            self.hash.reshape(support, true);
        }
        self.hash.build(x);
        self.reach = reach;
        let hash = &self.hash;
        let margin = gap + self.skin * reach;
        // Near enough to touch within the skin.
        let may_touch = |i: usize, j: usize| (x[i] - x[j]).norm_squared() < (r[i] + r[j] + margin).powi(2);
        self.near = (0..x.len())
            .into_par_iter()
            .map_init(NearBuckets::default, |near, i| {
                let mut list = Vec::new();
                if dense {
                    hash.append_near(&x[i], near, &mut list);
                    list.retain(|&j| j as usize != i && may_touch(i, j as usize));
                } else {
                    hash.for_each_near(&x[i], |j, _| {
                        if j != i && may_touch(i, j) {
                            list.push(j as u32);
                        }
                    });
                }
                list.sort_unstable();
                list
            })
            .collect();
        self.x_ref.clear();
        self.x_ref.extend_from_slice(x);
        self.r_ref.clear();
        self.r_ref.extend_from_slice(&r[..x.len()]);
        self.moved.clear();
        self.builds += 1;
    }

    /// List the moved bubbles again and insert the ones past the listed,
    /// `now` a hash of the current positions `x` (any support), `r` the
    /// radii. A bubble entering the lists takes every bubble now within
    /// the reach and one and a half skins, which holds all within `reach +
    /// skin` of where they entered (more than a build lists: a list may
    /// hold pairs that cannot touch, never miss one that can).
    pub fn refresh(&mut self, x: &[Vector3<f64>], r: &[f64], now: &SpatialHash) {
        let radius = self.reach * (1.0 + 1.5 * self.skin);
        let listed = self.near.len();
        for i in std::mem::take(&mut self.moved) {
            let i = i as usize;
            for j in std::mem::take(&mut self.near[i]) {
                let l = &mut self.near[j as usize];
                if let Ok(at) = l.binary_search(&(i as u32)) {
                    l.remove(at);
                }
            }
            let mut list = Vec::new();
            now.for_each_in_ball(&x[i], radius, |j, _| {
                if j != i && j < listed {
                    list.push(j as u32);
                }
            });
            list.sort_unstable();
            for &j in &list {
                let l = &mut self.near[j as usize];
                if let Err(at) = l.binary_search(&(i as u32)) {
                    l.insert(at, i as u32);
                }
            }
            self.near[i] = list;
            self.x_ref[i] = x[i];
            self.r_ref[i] = r[i];
        }
        for (k, xk) in x.iter().enumerate().skip(listed) {
            let mut list = Vec::new();
            now.for_each_in_ball(xk, radius, |j, _| {
                if j < k {
                    list.push(j as u32);
                }
            });
            list.sort_unstable();
            // Every entry of an earlier bubble's list is below `k`, so the
            // push keeps it ascending.
            for &j in &list {
                self.near[j as usize].push(k as u32);
            }
            self.near.push(list);
            self.x_ref.push(*xk);
            self.r_ref.push(r[k]);
        }
    }

    /// Drop the bubbles whose `alive` is false and renumber the rest (the
    /// order kept, so the lists stay ascending).
    pub fn retain(&mut self, alive: &[bool]) {
        if alive.len() != self.near.len() {
            self.clear();
            return;
        }
        self.moved.retain(|&i| alive[i as usize]);
        let mut index = vec![u32::MAX; alive.len()];
        let mut k = 0u32;
        for (i, &a) in alive.iter().enumerate() {
            if a {
                index[i] = k;
                k += 1;
            }
        }
        let near = std::mem::take(&mut self.near);
        self.near = near
            .into_par_iter()
            .zip(alive.par_iter())
            .filter(|(_, &a)| a)
            .map(|(list, _)| {
                list.into_iter().filter_map(|j| Some(index[j as usize]).filter(|&n| n != u32::MAX)).collect()
            })
            .collect();
        for m in &mut self.moved {
            *m = index[*m as usize];
        }
        let mut i = 0;
        self.x_ref.retain(|_| {
            i += 1;
            alive[i - 1]
        });
        let mut i = 0;
        self.r_ref.retain(|_| {
            i += 1;
            alive[i - 1]
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn points(n: usize, side: f64, seed: u32) -> Vec<Vector3<f64>> {
        (0..n as u32)
            .map(|k| {
                let u = |p| crate::geometry::uniform(seed as u64, k, 0, p);
                Vector3::new(side * u(1), side * u(2), side * u(3))
            })
            .collect()
    }

    /// Every pair closer than `reach`, brute force, per bubble ascending.
    fn brute(x: &[Vector3<f64>], reach: f64) -> Vec<Vec<u32>> {
        (0..x.len())
            .map(|i| {
                (0..x.len())
                    .filter(|&j| j != i && (x[i] - x[j]).norm_squared() < reach * reach)
                    .map(|j| j as u32)
                    .collect()
            })
            .collect()
    }

    /// Radii of half the reach: every pair within `reach` may touch, so
    /// the lists are those of the reach alone.
    fn even(x: &[Vector3<f64>], reach: f64) -> Vec<f64> {
        vec![0.5 * reach; x.len()]
    }

    fn within(p: &Pairs, x: &[Vector3<f64>], reach: f64) -> Vec<Vec<u32>> {
        (0..x.len())
            .map(|i| {
                p.of(i).iter().copied().filter(|&j| (x[i] - x[j as usize]).norm_squared() < reach * reach).collect()
            })
            .collect()
    }

    /// A head's dense bubbles, listed again after long lists (the fine
    /// hash) and after short ones (the sparse hash): the same lists, each
    /// exactly the pairs within the lists' radius, ascending.
    #[test]
    fn dense_bubbles_get_the_same_lists_through_the_fine_hash() {
        let reach = 0.05;
        // About 60 partners each within `reach (1 + SKIN)`.
        let x = points(4000, 0.35, 4);
        let support = reach * (1.0 + SKIN);
        let expect = brute(&x, support);
        let mean = expect.iter().map(Vec::len).sum::<usize>() as f64 / x.len() as f64;
        assert!(mean > 2.0 * DENSE_LISTS as f64, "{mean} partners");
        let mut p = Pairs::default();
        p.build(&x, &even(&x, reach), 0.0, reach, true);
        let first = p.near.clone();
        assert!(!p.hash.is_fine(), "no lists yet: the sparse hash");
        // Lists that lasted a step keep the wide skin.
        for _ in 0..3 {
            assert!(!p.stale(&x, &even(&x, reach), reach));
        }
        p.build(&x, &even(&x, reach), 0.0, reach, true);
        assert!(p.hash.is_fine(), "long lists: the fine hash");
        assert_eq!(p.near, first);
        assert_eq!(p.near, expect, "the pairs within the lists' radius");
        // Built again at once, they are tight: only the pairs within
        // `reach (1 + TIGHT_SKIN)`, and after moves below half of that
        // skin still every pair within the reach.
        p.build(&x, &even(&x, reach), 0.0, reach, true);
        assert_eq!(p.near, brute(&x, reach * (1.0 + TIGHT_SKIN)));
        let mut y = x.clone();
        for (k, yi) in y.iter_mut().enumerate() {
            let u = |q| crate::geometry::uniform(6, k as u32, 1, q) - 0.5;
            *yi += Vector3::new(u(1), u(2), u(3)).normalize() * (0.49 * TIGHT_SKIN * reach);
        }
        assert!(!p.stale(&y, &even(&y, reach), reach));
        assert_eq!(within(&p, &y, reach), brute(&y, reach));
        y[0].x += TIGHT_SKIN * reach;
        assert!(!p.stale(&y, &even(&y, reach), reach) && p.pending(&y), "one bubble past half the tight skin");
    }

    /// Every pair that can act (`d < r_i + r_j + gap`) is listed.
    fn acting_listed(p: &Pairs, x: &[Vector3<f64>], r: &[f64], gap: f64) -> bool {
        (0..x.len()).all(|i| {
            (0..x.len()).all(|j| {
                j == i || (x[i] - x[j]).norm() >= r[i] + r[j] + gap || p.of(i).binary_search(&(j as u32)).is_ok()
            })
        })
    }

    /// Bubbles of mixed radii: a list holds only the partners near enough
    /// to touch within the skin (fewer than the reach holds), and after
    /// moves and growth below half the skin every pair that can act is
    /// still listed; a bubble grown by half the skin is listed again.
    #[test]
    fn sized_lists_hold_the_pairs_that_can_touch_through_moves_and_growth() {
        let (reach, gap) = (0.05, 0.004);
        let mut x = points(3000, 0.35, 7);
        let mut r: Vec<f64> =
            (0..x.len()).map(|k| (reach - gap) * (0.2 + 0.2 * crate::geometry::uniform(8, k as u32, 0, 1))).collect();
        let mut p = Pairs::default();
        p.build(&x, &r, gap, reach, true);
        let skin = SKIN * reach;
        let expect: Vec<Vec<u32>> = (0..x.len())
            .map(|i| {
                let touch = |j: &usize| *j != i && (x[i] - x[*j]).norm_squared() < (r[i] + r[*j] + gap + skin).powi(2);
                (0..x.len()).filter(touch).map(|j| j as u32).collect()
            })
            .collect();
        assert_eq!(p.near, expect);
        let sized: usize = p.near.iter().map(Vec::len).sum();
        let reached: usize = brute(&x, reach * (1.0 + SKIN)).iter().map(Vec::len).sum();
        assert!(sized > 0 && 3 * sized < 2 * reached, "{sized} against {reached} listed");
        // Move each by 0.3 of the skin and grow it by 0.19.
        for (k, (xi, ri)) in x.iter_mut().zip(r.iter_mut()).enumerate() {
            let u = |q| crate::geometry::uniform(5, k as u32, 1, q) - 0.5;
            *xi += Vector3::new(u(1), u(2), u(3)).normalize() * (0.3 * skin);
            *ri += 0.19 * skin;
        }
        assert!(!p.stale(&x, &r, reach) && !p.pending(&x));
        assert!(acting_listed(&p, &x, &r, gap));
        // One grows by half the skin more: listed again.
        r[17] += 0.5 * skin;
        assert!(!p.stale(&x, &r, reach) && p.pending(&x));
        let mut now = SpatialHash::new(reach);
        now.build(&x);
        p.refresh(&x, &r, &now);
        assert!(!p.pending(&x) && acting_listed(&p, &x, &r, gap));
    }

    /// After moves below half the skin, insertions and removals, the lists
    /// still hold exactly the pairs a brute-force search finds, ascending.
    #[test]
    fn lists_stay_complete_through_moves_insertions_and_removals() {
        let reach = 0.05;
        for sparse in [false, true] {
            let mut x = points(600, 0.5, 3);
            let mut p = Pairs::default();
            p.build(&x, &even(&x, reach), 0.0, reach, sparse);
            assert_eq!(within(&p, &x, reach), brute(&x, reach));
            // Move every point by just under half the skin.
            let step = 0.49 * SKIN * reach;
            for (k, xi) in x.iter_mut().enumerate() {
                let u = |q| crate::geometry::uniform(5, k as u32, 1, q) - 0.5;
                let d = Vector3::new(u(1), u(2), u(3));
                *xi += d.normalize() * step;
            }
            assert!(!p.stale(&x, &even(&x, reach), reach));
            // Add 50 points, some on top of old ones.
            let mut extra = points(50, 0.5, 9);
            extra[0] = x[7] + Vector3::new(0.01, 0.0, 0.0);
            x.extend(extra);
            // Jump two listed points (as a merge or a split does).
            x[10] += Vector3::new(0.02, 0.0, 0.0);
            x[11] = x[10] + Vector3::new(0.0, 0.003, 0.0);
            p.mark_moved(11);
            p.mark_moved(10);
            assert!(!p.stale(&x, &even(&x, reach), reach) && p.pending(&x));
            let mut now = SpatialHash::new(reach);
            now.build(&x);
            p.refresh(&x, &even(&x, reach), &now);
            assert!(!p.pending(&x));
            assert_eq!(within(&p, &x, reach), brute(&x, reach));
            for l in 0..x.len() {
                assert!(p.of(l).windows(2).all(|w| w[0] < w[1]));
            }
            // Remove every third.
            let alive: Vec<bool> = (0..x.len()).map(|i| i % 3 != 1).collect();
            p.retain(&alive);
            let mut i = 0;
            x.retain(|_| {
                i += 1;
                alive[i - 1]
            });
            assert_eq!(within(&p, &x, reach), brute(&x, reach));
            // A move past half the skin lists that bubble again.
            x[4].x += SKIN * reach;
            assert!(!p.stale(&x, &even(&x, reach), reach) && p.pending(&x));
            let mut now = SpatialHash::new(reach);
            now.build(&x);
            p.refresh(&x, &even(&x, reach), &now);
            assert_eq!(within(&p, &x, reach), brute(&x, reach));
            // Half of them past it: each is listed again, the lists stay
            // complete.
            for xi in x.iter_mut().step_by(2) {
                xi.y += SKIN * reach;
            }
            assert!(!p.stale(&x, &even(&x, reach), reach) && p.pending(&x));
            now.build(&x);
            p.refresh(&x, &even(&x, reach), &now);
            assert_eq!(within(&p, &x, reach), brute(&x, reach));
            // Another reach rebuilds.
            assert!(p.stale(&x, &even(&x, reach), 2.0 * reach));
        }
    }
}
