//! Squared Smith iteration for the stable continuous Lyapunov equation `AᵀN + NA + R = 0`
//! (Smith 1968; Penzl 2000, "A cyclic low-rank Smith method"): a Cayley transform turns it into
//! the Stein equation `N = A_dᵀ N A_d + R_d`, whose series is summed by doubling. It needs no
//! Schur form, only one LU factorization and matrix products, so a Newton–Kleinman step costs a
//! few n×n GEMMs per doubling.

use crate::dense::{Dm, block, gemm, lu_factor, row_layout, solve_rows, transpose_into};

/// Reusable buffers of [`smith`].
#[derive(Clone, Debug)]
pub(crate) struct SmithWork {
    lu: Dm,
    piv: Vec<usize>,
    p: Dm,
    p2: Dm,
    w: Dm,
    tmp: Dm,
    /// An explicit transpose, so that every product has a column-major left factor.
    pt: Dm,
    /// Augmented rows `[A − γI | I]` for [`solve_rows`] ([`row_layout`]).
    aug: Vec<f64>,
}

impl SmithWork {
    /// Placeholders only (empty matrices and rows, the pivots for order `n`): the owner lends
    /// the n×n buffers and the rows in through [`SmithWork::shared`] before [`smith`] runs.
    pub fn borrowing(n: usize) -> Self {
        Self {
            lu: Dm::zeros(0, 0),
            piv: vec![0; n],
            p: Dm::zeros(0, 0),
            p2: Dm::zeros(0, 0),
            w: Dm::zeros(0, 0),
            tmp: Dm::zeros(0, 0),
            pt: Dm::zeros(0, 0),
            aug: Vec::new(),
        }
    }

    /// The six n×n matrices and the augmented rows (`row_layout(n, n)`; [`smith`] writes every
    /// entry of them, padding included, before reading it).
    pub fn shared(&mut self) -> ([&mut Dm; 6], &mut Vec<f64>) {
        (
            [
                &mut self.lu,
                &mut self.p,
                &mut self.p2,
                &mut self.w,
                &mut self.tmp,
                &mut self.pt,
            ],
            &mut self.aug,
        )
    }
}

/// Solves `AᵀN + NA + R = 0` in place (`r` becomes `N`) for stable `A` and symmetric `R`.
/// Cayley parameter `γ = |det A|^{1/n}` (geometric mean of the eigenvalue moduli; `gamma` when
/// the caller knows it, e.g. from the doubling algorithm on the same closed loop),
/// `A_d = (A − γI)⁻¹(A + γI) = I + 2γ(A − γI)⁻¹`, `R_d = 2γ(A − γI)⁻ᵀR(A − γI)⁻¹`; then
/// `N₀ = R_d`, `P₀ = A_d`, `N_{j+1} = N_j + P_jᵀN_jP_j`, `P_{j+1} = P_j²` until the relative
/// increment is `≤ tol`, or (when `tail_abs > 0`) until it is `≤ 1e-3` and the predicted tail,
/// the next increment `≈ inc²/‖N‖₁` (quadratic convergence), is `≤ tail_abs` in absolute terms
/// (the caller's rounding level of the iterate that `N` corrects). The error after `j` steps is
/// `O(ρ(A_d)^{2^{j+1}})`, `ρ(A_d) < 1` iff `A` is stable. Returns the number of doublings, or `None` if `A` is singular, an iterate is not
/// finite, or no convergence within `max_iter` steps (e.g. `A` not stable).
pub(crate) fn smith(
    a: &Dm,
    r: &mut Dm,
    ws: &mut SmithWork,
    tol: f64,
    tail_abs: f64,
    max_iter: usize,
    gamma: Option<f64>,
) -> Option<usize> {
    let n = a.r;
    let gamma = match gamma.filter(|g| g.is_finite() && *g > 0.0) {
        Some(g) => g,
        None => {
            ws.lu.d.copy_from_slice(&a.d);
            if !lu_factor(&mut ws.lu, &mut ws.piv) {
                return None;
            }
            let logdet: f64 = (0..n).map(|k| ws.lu[(k, k)].abs().ln()).sum();
            let g = (logdet / n as f64).exp();
            if !(g.is_finite() && g > 0.0) {
                return None;
            }
            g
        }
    };
    // W = (A − γI)⁻¹ by rows: row i of [A − γI | I] is [(A − γI)ᵀ[.., i]; e_i], and the
    // solution rows leave Wᵀ below row n
    transpose_into(&mut ws.pt, a);
    let (off, ld) = row_layout(n, n);
    for i in 0..n {
        let c = &mut ws.aug[i * ld..(i + 1) * ld];
        c[..n].copy_from_slice(ws.pt.col(i));
        c[i] -= gamma;
        c[n..].fill(0.0);
        c[off + i] = 1.0;
    }
    solve_rows(&mut ws.aug, ld, n, off)?;
    ws.pt.copy_from_faer(block(&ws.aug, off, n, n, ld));
    transpose_into(&mut ws.w, &ws.pt);
    let tg = 2.0 * gamma;
    for (p, w) in ws.p.d.iter_mut().zip(&ws.w.d) {
        *p = tg * w;
    }
    for i in 0..n {
        ws.p[(i, i)] += 1.0;
    }
    // N₀ = 2γ·Wᵀ·R·W
    gemm(&mut ws.tmp, false, r.view(), ws.w.view(), 1.0);
    gemm(r, false, ws.pt.view(), ws.tmp.view(), tg);
    r.symmetrize();
    for j in 1..=max_iter {
        // N += Pᵀ·N·P
        gemm(&mut ws.tmp, false, r.view(), ws.p.view(), 1.0);
        transpose_into(&mut ws.pt, &ws.p);
        gemm(&mut ws.w, false, ws.pt.view(), ws.tmp.view(), 1.0);
        // N += increment, with ‖increment‖₁ and ‖N‖₁ in the same pass (column sums with four
        // partial sums each); the symmetrization after it moves N by rounding only
        let (mut inc, mut nn) = (0.0f64, 0.0f64);
        for (rc, wc) in r.d.chunks_exact_mut(n).zip(ws.w.d.chunks_exact(n)) {
            let (mut si, mut sn) = ([0.0f64; 4], [0.0f64; 4]);
            let (mut ti, mut tn) = (0.0f64, 0.0f64);
            let mut rq = rc.chunks_exact_mut(4);
            let mut wq = wc.chunks_exact(4);
            for (x, v) in (&mut rq).zip(&mut wq) {
                for l in 0..4 {
                    x[l] += v[l];
                    si[l] += v[l].abs();
                    sn[l] += x[l].abs();
                }
            }
            for (x, v) in rq.into_remainder().iter_mut().zip(wq.remainder()) {
                *x += v;
                ti += v.abs();
                tn += x.abs();
            }
            inc = inc.max((si[0] + si[1]) + (si[2] + si[3]) + ti);
            nn = nn.max((sn[0] + sn[1]) + (sn[2] + sn[3]) + tn);
        }
        r.symmetrize();
        if !(inc.is_finite() && nn.is_finite()) {
            return None;
        }
        if inc <= tol * nn || (inc <= 1e-3 * nn && inc * inc <= tail_abs * nn) {
            return Some(j);
        }
        // P ← P²
        gemm(&mut ws.p2, false, ws.p.view(), ws.p.view(), 1.0);
        std::mem::swap(&mut ws.p, &mut ws.p2);
    }
    None
}
