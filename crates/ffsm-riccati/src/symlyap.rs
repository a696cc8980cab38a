//! The prepared column systems of the symmetric Bartels–Stewart kernel `TᵀY + YT = F` on a
//! real Schur form `T` (Bartels & Stewart 1972; the symmetric variant of LAPACK `dtrsyl` /
//! SLICOT `SB03MY`): for n ≤ 32 the above-diagonal part of each column block is a product with
//! the inverse of its column system, prepared once per Schur form, on columns of a fixed padded
//! height so that every inner loop has a compile-time length. Used through
//! [`crate::LyapunovFactor::prepare_column_systems`] (the Taylor SDRE's many solves per Schur
//! form); larger orders use the substitution kernel `lyap_symmetric`.

use faer::linalg::solvers::DenseSolveCore;
use faer::{Mat, MatMut};

use crate::dense::{Dm, SmallLu, block_system, dot};
use crate::schur::block_size;

/// Largest order with prepared column systems (their storage grows as n³).
pub(crate) const COLUMN_SYSTEMS_MAX_N: usize = 32;

/// The padded column height for order `n` (8, 16 or 32), `None` above [`COLUMN_SYSTEMS_MAX_N`].
pub(crate) fn padded_height(n: usize) -> Option<usize> {
    [8, 16, COLUMN_SYSTEMS_MAX_N].into_iter().find(|&h| h >= n)
}

/// Column-block inverses of a standardized quasi-triangular `T`: `Y`'s columns are stored with a
/// fixed stride `h` ∈ {8, 16, 32} ≥ n, and column block (l₀, n_l) works on their first
/// [`block_height`]`(l₀)` rows.
#[derive(Clone, Debug)]
pub(crate) struct ColumnSystems {
    h: usize,
    /// Diagonal blocks as (start, size).
    blocks: Vec<(usize, usize)>,
    /// Per diagonal block: the inverse of its system `T_llᵀX + XT_ll` (row-major, stride 4; a
    /// 1×1 block: the reciprocal in entry 0).
    diag_inv: Vec<[f64; 16]>,
    /// Per column block (l₀, n_l): offset into `w` of the inverse W of the map
    /// Y ↦ T[:l₀, :l₀]ᵀ Y + Y T_ll on Y (l₀ × n_l), as n_l² blocks W_{q,q'} (h_b × l₀,
    /// h_b = [`block_height`]`(l₀)`, column-major, rows ≥ l₀ zero; q' outer):
    /// Y[:, q] = Σ_q' W_{q,q'} r_q'.
    woff: Vec<usize>,
    w: Vec<f64>,
}

/// Why [`ColumnSystems::new`] refused: the (block) position of a singular system.
pub(crate) type Singular = (usize, usize);

impl ColumnSystems {
    /// The column systems of `t` (order ≤ [`COLUMN_SYSTEMS_MAX_N`]), `smin` the singularity
    /// threshold of the diagonal-block systems. `Err((k, l))` when the system of block pair
    /// (k, l) is singular (`λ_k + λ_l ≈ 0`), `Ok(None)` above the order limit.
    pub(crate) fn new(t: &Dm, smin: f64) -> Result<Option<Self>, Singular> {
        let n = t.r;
        let Some(h) = padded_height(n) else {
            return Ok(None);
        };
        let mut blocks = Vec::with_capacity(n);
        let mut k = 0;
        while k < n {
            let nk = block_size(t, k);
            blocks.push((k, nk));
            k += nk;
        }
        let mut diag_inv = Vec::with_capacity(blocks.len());
        for &(l0, nl) in &blocks {
            let dim = nl * nl;
            let lu = SmallLu::factor(block_system(t, (l0, nl), t, (l0, nl), true), dim, smin)
                .ok_or((l0, l0))?;
            let mut inv = [0.0f64; 16];
            for c in 0..dim {
                let mut e = [0.0f64; 4];
                e[c] = 1.0;
                lu.solve(&mut e);
                for r in 0..dim {
                    inv[r * 4 + c] = e[r];
                }
            }
            diag_inv.push(inv);
        }
        let mut woff = Vec::with_capacity(blocks.len());
        let mut w = Vec::new();
        for &(l0, nl) in &blocks {
            woff.push(w.len());
            let m = l0 * nl;
            if m == 0 {
                continue;
            }
            // vec(Y) column-major: (TᵀY)[i, q] = Σ_r T[r, i] Y[r, q],
            // (Y T_ll)[i, q] = Σ_s Y[i, s] T[l₀+s, l₀+q]
            let mut op = Mat::<f64>::zeros(m, m);
            for q in 0..nl {
                for i in 0..l0 {
                    let row = i + l0 * q;
                    for r in 0..l0 {
                        op[(row, r + l0 * q)] += t[(r, i)];
                    }
                    for s in 0..nl {
                        op[(row, i + l0 * s)] += t[(l0 + s, l0 + q)];
                    }
                }
            }
            let inv = op.partial_piv_lu().inverse();
            let finite = (0..m).all(|j| (0..m).all(|i| inv[(i, j)].is_finite()));
            if !finite {
                return Err((0, l0));
            }
            let hb = block_height(l0);
            for qp in 0..nl {
                for q in 0..nl {
                    for j in 0..l0 {
                        w.extend((0..hb).map(|i| {
                            if i < l0 {
                                inv[(i + l0 * q, j + l0 * qp)]
                            } else {
                                0.0
                            }
                        }));
                    }
                }
            }
        }
        Ok(Some(Self {
            h,
            blocks,
            diag_inv,
            woff,
            w,
        }))
    }

    /// Solves `TᵀY + YT = F` for symmetric `F` (only its upper triangle is read), `f` becoming
    /// the full symmetric `Y`; `y` is scratch of length `h·n` ([`padded_height`]). Column blocks
    /// left to right: the rows above the diagonal block are `W (F[:l₀, l] − Y[:l₀, :l₀]
    /// T[:l₀, l])`, then the diagonal block comes from `F_ll − Z − Zᵀ`,
    /// `Z = T[:l₀, l]ᵀ Y[:l₀, l]`. `f` must have contiguous columns.
    pub(crate) fn solve(&self, t: &Dm, f: MatMut<'_, f64>, y: &mut [f64]) {
        match self.h {
            8 => self.solve_h::<8>(t, f, y),
            16 => self.solve_h::<16>(t, f, y),
            _ => self.solve_h::<32>(t, f, y),
        }
    }

    fn solve_h<const H: usize>(&self, t: &Dm, mut f: MatMut<'_, f64>, y: &mut [f64]) {
        let n = t.r;
        let ts = &t.d[..];
        let y = &mut y[..H * n];
        for (bl, &(l0, nl)) in self.blocks.iter().enumerate() {
            let fr = f.as_ref();
            if l0 > 0 {
                let w = &self.w[self.woff[bl]..];
                match block_height(l0) {
                    8 => column_block::<H, 8>(ts, n, l0, nl, w, fr, y),
                    16 => column_block::<H, 16>(ts, n, l0, nl, w, fr, y),
                    _ => column_block::<H, 32>(ts, n, l0, nl, w, fr, y),
                }
            }
            // T_llᵀ Y_ll + Y_ll T_ll = F_ll − Z − Zᵀ, Z = T[:l₀, l]ᵀ Y[:l₀, l]
            let mut z = [0.0f64; 4];
            for q in 0..nl {
                for p in 0..nl {
                    z[p + 2 * q] = dot(
                        &ts[(l0 + p) * n..(l0 + p) * n + l0],
                        &y[(l0 + q) * H..(l0 + q) * H + l0],
                    );
                }
            }
            let mut d = [0.0f64; 4];
            for q in 0..nl {
                for p in 0..nl {
                    let (a, b) = (l0 + p.min(q), l0 + p.max(q));
                    d[p + nl * q] = fr[(a, b)] - z[p + 2 * q] - z[q + 2 * p];
                }
            }
            apply_inverse(&self.diag_inv[bl], &mut d, nl * nl);
            // the upper triangle of Y_ll, mirrored: Y exactly symmetric
            for q in 0..nl {
                for p in 0..=q {
                    let v = d[p + nl * q];
                    y[(l0 + q) * H + l0 + p] = v;
                    y[(l0 + p) * H + l0 + q] = v;
                }
            }
        }
        for j in 0..n {
            let src = &y[j * H..j * H + n];
            match f.as_mut().col_mut(j).try_as_col_major_mut() {
                Some(c) => c.as_slice_mut().copy_from_slice(src),
                None => {
                    for (i, &v) in src.iter().enumerate() {
                        f[(i, j)] = v;
                    }
                }
            }
        }
    }
}

/// The height a column block with l₀ rows above its diagonal block works on: 8, 16 or 32.
fn block_height(l0: usize) -> usize {
    if l0 <= 8 {
        8
    } else if l0 <= 16 {
        16
    } else {
        32
    }
}

/// Rows 0..l₀ of column block (l₀, n_l) of Y (stride `H`, heights `HB` ≥ l₀):
/// Y[:l₀, l] = W (F[:l₀, l] − Y[:l₀, :l₀] T[:l₀, l]), mirrored into row block l.
#[inline(always)]
fn column_block<const H: usize, const HB: usize>(
    t: &[f64],
    n: usize,
    l0: usize,
    nl: usize,
    w: &[f64],
    f: faer::MatRef<'_, f64>,
    y: &mut [f64],
) {
    // r_q = F[:l₀, l₀+q] − Y[:l₀, :l₀] T[:l₀, l₀+q] (rows ≥ l₀ unused)
    let mut r = [[0.0f64; HB]; 2];
    for (q, rq) in r.iter_mut().enumerate().take(nl) {
        let lq = l0 + q;
        match f.col(lq).try_as_col_major() {
            Some(c) => rq[..l0].copy_from_slice(&c.as_slice()[..l0]),
            None => {
                for (i, x) in rq[..l0].iter_mut().enumerate() {
                    *x = f[(i, lq)];
                }
            }
        }
        for (j, &c) in t[lq * n..lq * n + l0].iter().enumerate() {
            axpy_fixed(rq, -c, &y[j * H..j * H + HB]);
        }
    }
    // Y[:l₀, l] = W r
    let blk = HB * l0;
    for q in 0..nl {
        let mut acc = [0.0f64; HB];
        for (qp, rq) in r.iter().enumerate().take(nl) {
            let wb = &w[(qp * nl + q) * blk..(qp * nl + q + 1) * blk];
            for (j, &rj) in rq[..l0].iter().enumerate() {
                axpy_fixed(&mut acc, rj, &wb[j * HB..(j + 1) * HB]);
            }
        }
        let lq = l0 + q;
        y[lq * H..lq * H + HB].copy_from_slice(&acc);
        for (i, &v) in acc[..l0].iter().enumerate() {
            y[i * H + lq] = v;
        }
    }
}

/// `y ← y + a·x` for columns of compile-time length (fully unrolled and vectorized); `x` has at
/// least `H` entries.
#[inline(always)]
fn axpy_fixed<const H: usize>(y: &mut [f64; H], a: f64, x: &[f64]) {
    for (yi, xi) in y.iter_mut().zip(&x[..H]) {
        *yi += a * xi;
    }
}

/// `y ← M·y` for the row-major (stride 4) inverse of a small block system of dimension `dim`.
#[inline(always)]
fn apply_inverse(m: &[f64; 16], y: &mut [f64; 4], dim: usize) {
    if dim == 1 {
        y[0] *= m[0];
        return;
    }
    let mut out = [0.0f64; 4];
    for (r, o) in out.iter_mut().enumerate().take(dim) {
        let mut acc = 0.0;
        for c in 0..dim {
            acc += m[r * 4 + c] * y[c];
        }
        *o = acc;
    }
    *y = out;
}
