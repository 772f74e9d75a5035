//! Implicit contacts: backward Euler for the springs and dashpots of the
//! bubbles a step cannot resolve explicitly.
//!
//! A dry foam bubble weighs almost nothing (a 0.25 mm one with its films
//! 6.5e-9 kg), so its contact springs ring at thousands of radians per
//! second and an explicit step of an implicit liquid solver's length (1 ms)
//! throws it out of the glass. Scaling its mass keeps the step stable but
//! makes the whole bubble heavier: a clump flung by a splash then flies on
//! instead of being stopped by the air (measured: hundreds of dry bubbles
//! thrown above the stout's head). Backward Euler acts on relative motion
//! only, so a clump moves as freely as its bubbles do alone.
//!
//! For the pairs marked implicit, with `w = dt (c + dt k)` (a bond in
//! tension has no dashpot: `w = dt^2 k_c`), `n` the pair's normal and the
//! drag's linear coefficient `beta` frozen over the step, the new velocities
//! solve
//!
//! `(m~ + beta dt) v_i' + sum_j w n n^T (v_i' - v_j') = m~ v_i + dt (F_i + beta u_i)`
//!
//! with `F_i` every force at the current positions (the implicit springs'
//! `k overlap` included, the explicit pairs whole). `m~ = beta dt e / (1 - e)`,
//! `e = exp(-beta dt / m)`, makes a row without couplings the exact drag
//! relaxation of [`motion::relax`], so a bubble alone, or a clump moving as
//! one, moves as an explicit step would move it. A contact with a solid
//! couples to the solid's known velocity and adds to the diagonal only.
//!
//! The matrix is symmetric positive definite; it is solved by conjugate
//! gradients with the 3x3 diagonal blocks as preconditioner, summing in
//! fixed chunks so the result does not depend on the thread count.

use nalgebra::{Matrix3, Vector3};
use rayon::prelude::*;

use super::motion::{self, LiquidAt};
use crate::sph::hash::CHUNK;

/// Relative residual (in the preconditioned norm) the solve stops at by
/// default (`bubbles.contact_tolerance` sets another).
pub const TOLERANCE: f64 = 1e-8;
/// At most this many iterations per step.
pub const MAX_ITERATIONS: usize = 200;

/// One implicit coupling of a row: partner `j` (a row index), normal `n`,
/// weight `w` (kg: `dt` times the linearised force per unit normal speed).
#[derive(Debug, Clone, Copy)]
pub struct Coupling {
    pub j: u32,
    pub n: Vector3<f64>,
    pub w: f64,
}

/// The effective mass `m~` that makes backward Euler reproduce the exact
/// drag relaxation over `dt`, and the drag coefficient `beta`.
pub fn drag_mass(v: &Vector3<f64>, r: f64, m: f64, l: &LiquidAt, dt: f64) -> (f64, f64) {
    let beta = motion::drag_beta(r, (v - l.velocity).norm(), l);
    let x = beta * dt / m;
    if x.is_nan() || x <= 1e-12 {
        return (m, beta);
    }
    // beta dt e / (1 - e) = beta dt / expm1(x).
    (beta * dt / x.exp_m1(), beta)
}

/// A row of the system: its diagonal block and right-hand side, and its
/// couplings to other rows.
#[derive(Debug, Clone)]
pub struct Row {
    pub diagonal: Matrix3<f64>,
    pub rhs: Vector3<f64>,
    pub couplings: Vec<Coupling>,
}

/// Solve for the rows' new velocities, starting from `v`, to the relative
/// residual `tolerance`; returns the iterations taken.
pub fn solve(rows: &[Row], v: &mut [Vector3<f64>], tolerance: f64) -> usize {
    let n = rows.len();
    if n == 0 {
        return 0;
    }
    let inverse: Vec<Matrix3<f64>> = rows
        .par_iter()
        .map(|r| r.diagonal.try_inverse().unwrap_or_else(|| Matrix3::identity() / r.diagonal.trace().max(1e-300)))
        .collect();
    let a = Flat::new(rows);
    let mut ap = vec![Vector3::zeros(); n];
    a.apply(v, &mut ap);
    let mut r: Vec<Vector3<f64>> = rows.par_iter().zip(&ap).map(|(row, a)| row.rhs - a).collect();
    let mut z: Vec<Vector3<f64>> = inverse.par_iter().zip(&r).map(|(m, r)| m * r).collect();
    let b_norm = chunked_sum(n, |i| (inverse[i] * rows[i].rhs).dot(&rows[i].rhs));
    let mut rz = dot(&r, &z);
    let mut p = z.clone();
    let goal = tolerance * tolerance * b_norm;
    let mut k = 0;
    while k < MAX_ITERATIONS && rz > goal && rz > 0.0 {
        let pap = a.apply(&p, &mut ap);
        if pap.is_nan() || pap <= 0.0 {
            break;
        }
        let alpha = rz / pap;
        let rz_new = step(v, &mut r, &mut z, (&p, &ap), &inverse, alpha);
        let beta = rz_new / rz;
        rz = rz_new;
        p.par_iter_mut().zip(&z).for_each(|(pi, zi)| *pi = zi + *pi * beta);
        k += 1;
    }
    k
}

/// The matrix once more, flat: the diagonal blocks in one array and the
/// couplings of every row after each other (the partner, and the normal
/// with the weight), so each product streams through memory instead of
/// following a pointer to each row's own list (frame 40 of the ale,
/// 138,000 rows and 41 iterations a step: the product was 36% of the
/// bubble step, and this made the step 0.85x as long). The couplings'
/// normals and weights are read in single precision, half the memory a
/// product streams (0.87-0.96x the step again): the matrix stays exactly
/// symmetric (a pair's two copies round alike) and positive definite
/// (the rows' masses outweigh a rounding of a part in 1e7), and it moves
/// the solution by about that much, far below the solve's tolerance (the
/// head's bubbles after six steps: a median 3e-7 radii).
struct Flat {
    diagonal: Vec<Matrix3<f64>>,
    /// Row `i`'s couplings are `start[i]..start[i + 1]`.
    start: Vec<usize>,
    partner: Vec<u32>,
    /// The normal and the weight.
    coupling: Vec<[f32; 4]>,
}

impl Flat {
    fn new(rows: &[Row]) -> Flat {
        let diagonal: Vec<Matrix3<f64>> = rows.par_iter().map(|r| r.diagonal).collect();
        let mut start = Vec::with_capacity(rows.len() + 1);
        start.push(0usize);
        for r in rows {
            start.push(start[start.len() - 1] + r.couplings.len());
        }
        let partner: Vec<u32> = rows.par_iter().flat_map_iter(|r| r.couplings.iter().map(|c| c.j)).collect();
        let coupling: Vec<[f32; 4]> = rows
            .par_iter()
            .flat_map_iter(|r| r.couplings.iter().map(|c| [c.n.x as f32, c.n.y as f32, c.n.z as f32, c.w as f32]))
            .collect();
        Flat { diagonal, start, partner, coupling }
    }

    /// `A p` into `out`, and `p . A p` summed in the chunks of `dot`.
    fn apply(&self, p: &[Vector3<f64>], out: &mut [Vector3<f64>]) -> f64 {
        let Flat { diagonal, start, partner, coupling } = self;
        let parts: Vec<f64> = out
            .par_chunks_mut(CHUNK)
            .enumerate()
            .map(|(c, chunk)| {
                let mut sum = 0.0;
                for (k, o) in chunk.iter_mut().enumerate() {
                    let i = c * CHUNK + k;
                    let mut a = diagonal[i] * p[i];
                    let (from, to) = (start[i], start[i + 1]);
                    for (&j, nw) in partner[from..to].iter().zip(&coupling[from..to]) {
                        let nrm = Vector3::new(nw[0] as f64, nw[1] as f64, nw[2] as f64);
                        a -= nrm * (nw[3] as f64 * nrm.dot(&p[j as usize]));
                    }
                    *o = a;
                    sum += p[i].dot(&a);
                }
                sum
            })
            .collect();
        parts.iter().sum()
    }
}

/// One pass for `v += alpha p`, `r -= alpha A p`, `z = M^-1 r` and `r . z`
/// (summed in the chunks of `dot`), which it returns.
fn step(
    v: &mut [Vector3<f64>],
    r: &mut [Vector3<f64>],
    z: &mut [Vector3<f64>],
    (p, ap): (&[Vector3<f64>], &[Vector3<f64>]),
    inverse: &[Matrix3<f64>],
    alpha: f64,
) -> f64 {
    let parts: Vec<f64> = v
        .par_chunks_mut(CHUNK)
        .zip(r.par_chunks_mut(CHUNK))
        .zip(z.par_chunks_mut(CHUNK))
        .zip(p.par_chunks(CHUNK).zip(ap.par_chunks(CHUNK)).zip(inverse.par_chunks(CHUNK)))
        .map(|(((vc, rc), zc), ((pc, ac), mc))| {
            let mut sum = 0.0;
            for k in 0..vc.len() {
                vc[k] += pc[k] * alpha;
                rc[k] -= ac[k] * alpha;
                zc[k] = mc[k] * rc[k];
                sum += rc[k].dot(&zc[k]);
            }
            sum
        })
        .collect();
    parts.iter().sum()
}

/// `sum a_i . b_i`, in fixed chunks combined in order.
fn dot(a: &[Vector3<f64>], b: &[Vector3<f64>]) -> f64 {
    chunked_sum(a.len(), |i| a[i].dot(&b[i]))
}

/// `sum_i f(i)` over `0..n`, in fixed chunks combined in order (the same
/// sum whatever the thread count).
fn chunked_sum(n: usize, f: impl Fn(usize) -> f64 + Sync) -> f64 {
    let parts: Vec<f64> =
        (0..n.div_ceil(CHUNK)).into_par_iter().map(|c| (c * CHUNK..((c + 1) * CHUNK).min(n)).map(&f).sum()).collect();
    parts.iter().sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A chain of `n` rows coupled in turn, and its dense solution.
    fn chain(n: usize) -> (Vec<Row>, nalgebra::DVector<f64>) {
        let mut rows: Vec<Row> = (0..n)
            .map(|i| Row {
                diagonal: Matrix3::identity() * (1e-8 * (1.0 + i as f64 * 0.1)),
                rhs: Vector3::new(1e-9 * i as f64, -2e-9, 1e-9 * (i % 3) as f64),
                couplings: Vec::new(),
            })
            .collect();
        for i in 0..n - 1 {
            let d = Vector3::new(1.0, 0.2 * i as f64, -0.3).normalize();
            let w = 3e-7;
            for (a, b, s) in [(i, i + 1, 1.0), (i + 1, i, -1.0)] {
                rows[a].diagonal += d * d.transpose() * w;
                rows[a].couplings.push(Coupling { j: b as u32, n: d * s, w });
            }
        }
        let mut a = nalgebra::DMatrix::<f64>::zeros(3 * n, 3 * n);
        let mut b = nalgebra::DVector::<f64>::zeros(3 * n);
        for (i, row) in rows.iter().enumerate() {
            a.fixed_view_mut::<3, 3>(3 * i, 3 * i).copy_from(&row.diagonal);
            b.fixed_rows_mut::<3>(3 * i).copy_from(&row.rhs);
            for c in &row.couplings {
                let j = c.j as usize;
                let block = c.n * c.n.transpose() * c.w;
                let old = a.fixed_view::<3, 3>(3 * i, 3 * j).into_owned();
                a.fixed_view_mut::<3, 3>(3 * i, 3 * j).copy_from(&(old - block));
            }
        }
        let exact = a.lu().solve(&b).expect("regular");
        (rows, exact)
    }

    /// The solve of a chain matches a dense solve.
    #[test]
    fn conjugate_gradients_solve_a_coupled_chain() {
        let n = 40;
        let (rows, exact) = chain(n);
        let mut v = vec![Vector3::zeros(); n];
        let k = solve(&rows, &mut v, TOLERANCE);
        let scale = exact.amax();
        for i in 0..n {
            for d in 0..3 {
                assert!(
                    (v[i][d] - exact[3 * i + d]).abs() < 1e-6 * scale,
                    "row {i}: {} against {}",
                    v[i][d],
                    exact[3 * i + d]
                );
            }
        }
        assert!(k > 1 && k < MAX_ITERATIONS, "{k} iterations");
    }

    /// A looser tolerance stops sooner, and its velocities err by about
    /// the tolerance (times the chain's condition, a few here).
    #[test]
    fn a_looser_tolerance_stops_sooner_and_errs_by_about_it() {
        let n = 40;
        let (rows, exact) = chain(n);
        let err = |v: &[Vector3<f64>]| {
            (0..n)
                .flat_map(|i| (0..3).map(move |d| (i, d)))
                .map(|(i, d)| (v[i][d] - exact[3 * i + d]).abs())
                .fold(0.0, f64::max)
                / exact.amax()
        };
        let (mut tight, mut loose) = (vec![Vector3::zeros(); n], vec![Vector3::zeros(); n]);
        let (kt, kl) = (solve(&rows, &mut tight, TOLERANCE), solve(&rows, &mut loose, 1e-3));
        eprintln!("1e-8: {kt} iterations, error {:.2e}; 1e-3: {kl} iterations, error {:.2e}", err(&tight), err(&loose));
        assert!(kl < kt, "{kl} against {kt} iterations");
        assert!(err(&loose) < 1e-2, "error {}", err(&loose));
        assert!(err(&loose) > err(&tight), "{} against {}", err(&loose), err(&tight));
    }

    /// A lone row is the exact drag relaxation.
    #[test]
    fn a_row_without_couplings_is_the_exact_drag_relaxation() {
        let l = LiquidAt { velocity: Vector3::new(0.0, 0.01, 0.0), density: 998.2, viscosity: 1e-3 };
        let (r, m, dt) = (0.3e-3, motion::effective_mass(0.3e-3, 1.8, 998.2), 1e-3);
        let v = Vector3::new(0.02, -0.01, 0.0);
        let f = Vector3::new(0.0, 1e-6, 0.0);
        let (mt, beta) = drag_mass(&v, r, m, &l, dt);
        let row = Row {
            diagonal: Matrix3::identity() * (mt + beta * dt),
            rhs: v * mt + (f + l.velocity * beta) * dt,
            couplings: Vec::new(),
        };
        let mut got = vec![v];
        solve(&[row], &mut got, TOLERANCE);
        let exact = motion::relax(v, r, m, f, &l, dt);
        assert!((got[0] - exact).norm() < 1e-9 * exact.norm(), "{} against {}", got[0], exact);
    }
}
