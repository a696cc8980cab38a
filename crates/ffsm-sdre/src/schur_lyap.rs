//! The closed-loop matrix of a Taylor expansion point in real Schur form, A_cl = U T Uᵀ, and an
//! allocation-free symmetric Bartels–Stewart kernel for Tᵀ Y + Y T = F (Bartels & Stewart 1972;
//! the symmetric variant of LAPACK `dtrsyl` / SLICOT `SB03MY`) used by the first-order Taylor
//! step in Schur coordinates (docs/theory.md §5). For n ≤ 32 the triangular part of each column
//! block is a product with an inverse prepared once (fixed-length padded columns).

use crate::SdreError;
use nalgebra::DMatrix;

/// A = U T Uᵀ with T upper quasi-triangular (1×1 and 2×2 diagonal blocks) and U orthogonal.
#[derive(Clone, Debug)]
pub(crate) struct SchurLyap {
    pub(crate) u: DMatrix<f64>,
    pub(crate) t: DMatrix<f64>,
    /// Diagonal blocks as (start, size).
    blocks: Vec<(usize, usize)>,
    /// Per diagonal block pair (k ≤ l, in solve order): the inverse of the small system
    /// T_kkᵀ X + X T_ll (row-major, stride 4; 1×1: the reciprocal in entry 0).
    inv: Vec<[f64; 16]>,
    /// The prepared column systems, when n ≤ 32.
    padded: Option<Padded>,
}

/// Largest n with prepared column systems (their storage grows as n³).
const PADDED_MAX: usize = 32;

/// Column-block inverses and buffers of [`SchurLyap::solve_symmetric`]'s padded path: Y's columns
/// are stored with a fixed stride `h` ∈ {8, 16, 32} ≥ n (rows ≥ n zero), and column block
/// (l₀, n_l) works on their first [`block_height`]`(l₀)` rows, so that every inner loop has a
/// compile-time length.
#[derive(Clone, Debug)]
struct Padded {
    h: usize,
    /// Per column block (l₀, n_l): offset into `w` of the inverse W of the map
    /// Y ↦ T[:l₀, :l₀]ᵀ Y + Y T_ll on Y (l₀ × n_l), as n_l² blocks W_{q,q'} (h_b × l₀, h_b =
    /// [`block_height`]`(l₀)`,
    /// column-major, rows ≥ l₀ zero; q' outer): Y[:, q] = Σ_q' W_{q,q'} r_q'.
    woff: Vec<usize>,
    w: Vec<f64>,
    /// Y, h × n.
    y: Vec<f64>,
}

impl SchurLyap {
    /// Real Schur form of `a` (nalgebra's Francis QR), with its reconstruction checked.
    pub(crate) fn new(a: &DMatrix<f64>) -> Result<Self, SdreError> {
        let n = a.nrows();
        let fail = |reason: String| SdreError::InvalidParameter {
            name: "A_cl (Taylor expansion point)",
            reason,
        };
        let schur = nalgebra::linalg::Schur::try_new(a.clone(), f64::EPSILON, 10_000)
            .ok_or_else(|| fail("the real Schur iteration did not converge".into()))?;
        let (u, mut t) = schur.unpack();
        for j in 0..n {
            for i in j + 2..n {
                t[(i, j)] = 0.0;
            }
        }
        let mut blocks = Vec::with_capacity(n);
        let mut k = 0;
        while k < n {
            if k + 1 < n && t[(k + 1, k)] != 0.0 {
                if k + 2 < n && t[(k + 2, k + 1)] != 0.0 {
                    return Err(fail(format!(
                        "Schur form not quasi-triangular at rows {k}..{}",
                        k + 2
                    )));
                }
                blocks.push((k, 2));
                k += 2;
            } else {
                blocks.push((k, 1));
                k += 1;
            }
        }
        let rec = &u * &t * u.transpose() - a;
        let scale = a.norm().max(f64::MIN_POSITIVE);
        if rec.norm() > 1e-10 * scale {
            return Err(fail(format!(
                "Schur reconstruction error {:e} relative",
                rec.norm() / scale
            )));
        }
        let smin = (8.0 * n as f64 * f64::EPSILON * t.amax()).max(f64::MIN_POSITIVE);
        let mut inv = Vec::with_capacity(blocks.len() * (blocks.len() + 1) / 2);
        for (bl, &(l0, nl)) in blocks.iter().enumerate() {
            for &(k0, nk) in &blocks[..=bl] {
                inv.push(small_inverse(&t, k0, nk, l0, nl, smin).ok_or_else(|| {
                    fail(format!(
                        "λ_i + λ_j ≈ 0 in the Lyapunov kernel at block ({k0}, {l0})"
                    ))
                })?);
            }
        }
        let padded = if n <= PADDED_MAX {
            Some(Padded::new(&t, &blocks).ok_or_else(|| {
                fail("a column system T[:l₀,:l₀]ᵀ Y + Y T_ll = R is singular".into())
            })?)
        } else {
            None
        };
        Ok(Self {
            u,
            t,
            blocks,
            inv,
            padded,
        })
    }

    /// Solves Tᵀ Y + Y T = F in place for symmetric F (only its upper triangle is read); Y is
    /// symmetric and returned in full. Column blocks l left to right. With prepared column
    /// systems (n ≤ 32): the rows above the diagonal block are W (F[:l₀, l] − Y[:l₀, :l₀] T[:l₀, l])
    /// (`Padded`), then the diagonal block comes from F_ll − Z − Zᵀ, Z = T[:l₀, l]ᵀ Y[:l₀, l].
    /// Otherwise row blocks top-down by substitution ([`Self::solve_by_substitution`]).
    pub(crate) fn solve_symmetric(&mut self, f: &mut DMatrix<f64>) {
        let n = self.t.nrows();
        assert_eq!(f.shape(), (n, n), "solve_symmetric: F must be {n}×{n}");
        let Some(p) = self.padded.as_mut() else {
            self.solve_by_substitution(f);
            return;
        };
        match p.h {
            8 => p.solve::<8>(&self.t, &self.blocks, &self.inv, f),
            16 => p.solve::<16>(&self.t, &self.blocks, &self.inv, f),
            _ => p.solve::<32>(&self.t, &self.blocks, &self.inv, f),
        }
    }

    /// [`Self::solve_symmetric`] by substitution: block (k, l), k ≤ l, needs Y's blocks above
    /// it in column l and left of it in row k, the latter read as Y_kj = Y_jkᵀ from the columns
    /// already done.
    fn solve_by_substitution(&self, f: &mut DMatrix<f64>) {
        let t = &self.t;
        let mut pair = 0;
        for (bl, &(l0, nl)) in self.blocks.iter().enumerate() {
            for &(k0, nk) in &self.blocks[..=bl] {
                let mut rhs = [0.0f64; 4];
                for q in 0..nl {
                    let lq = l0 + q;
                    for p in 0..nk {
                        let kp = k0 + p;
                        let mut v = f[(kp.min(lq), kp.max(lq))];
                        // Σ_{i < k0} T[i, kp] Y[i, lq]
                        let tc = &t.as_slice()[kp * t.nrows()..kp * t.nrows() + k0];
                        let yc = &f.as_slice()[lq * f.nrows()..lq * f.nrows() + k0];
                        v -= dot(tc, yc);
                        // Σ_{j < l0} Y[kp, j] T[j, lq] = Σ_j Y[j, kp] T[j, lq]
                        let yk = &f.as_slice()[kp * f.nrows()..kp * f.nrows() + l0];
                        let tl = &t.as_slice()[lq * t.nrows()..lq * t.nrows() + l0];
                        v -= dot(yk, tl);
                        rhs[p + nk * q] = v;
                    }
                }
                // T_kkᵀ X + X T_ll = rhs, X nk×nl, vec column-major: X = inverse · rhs.
                apply_inverse(&self.inv[pair], &mut rhs, nk * nl);
                pair += 1;
                for q in 0..nl {
                    for p in 0..nk {
                        let v = rhs[p + nk * q];
                        f[(k0 + p, l0 + q)] = v;
                        f[(l0 + q, k0 + p)] = v;
                    }
                }
            }
        }
    }
}

impl Padded {
    /// The column-system inverses of T (None if one is singular).
    fn new(t: &DMatrix<f64>, blocks: &[(usize, usize)]) -> Option<Self> {
        let n = t.nrows();
        let h = [8, 16, 32].into_iter().find(|&h| h >= n)?;
        let mut woff = Vec::with_capacity(blocks.len());
        let mut w = Vec::new();
        for &(l0, nl) in blocks {
            woff.push(w.len());
            let m = l0 * nl;
            if m == 0 {
                continue;
            }
            // vec(Y) column-major: (TᵀY)[i, q] = Σ_r T[r, i] Y[r, q], (Y T_ll)[i, q] = Σ_s Y[i, s] T[l₀+s, l₀+q]
            let mut op = DMatrix::<f64>::zeros(m, m);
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
            let inv = op.try_inverse()?;
            if !inv.iter().all(|v| v.is_finite()) {
                return None;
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
        Some(Self {
            h,
            woff,
            w,
            y: vec![0.0; h * n],
        })
    }

    /// [`SchurLyap::solve_symmetric`] with columns of height `H` (= `self.h`).
    fn solve<const H: usize>(
        &mut self,
        t: &DMatrix<f64>,
        blocks: &[(usize, usize)],
        inv: &[[f64; 16]],
        f: &mut DMatrix<f64>,
    ) {
        let n = t.nrows();
        let t = t.as_slice();
        let fs = f.as_mut_slice();
        let y = &mut self.y[..];
        // the diagonal block's pair index: block pairs are numbered column by column
        let mut pair = 0;
        for (bl, &(l0, nl)) in blocks.iter().enumerate() {
            pair += bl;
            if l0 > 0 {
                let w = &self.w[self.woff[bl]..];
                match block_height(l0) {
                    8 => column_block::<H, 8>(t, n, l0, nl, w, fs, y),
                    16 => column_block::<H, 16>(t, n, l0, nl, w, fs, y),
                    _ => column_block::<H, 32>(t, n, l0, nl, w, fs, y),
                }
            }
            // T_llᵀ Y_ll + Y_ll T_ll = F_ll − Z − Zᵀ, Z = T[:l₀, l]ᵀ Y[:l₀, l]
            let mut z = [0.0f64; 4];
            for q in 0..nl {
                for p in 0..nl {
                    z[p + 2 * q] = dot(
                        &t[(l0 + p) * n..(l0 + p) * n + l0],
                        &y[(l0 + q) * H..(l0 + q) * H + l0],
                    );
                }
            }
            let mut d = [0.0f64; 4];
            for q in 0..nl {
                for p in 0..nl {
                    let (a, b) = (l0 + p.min(q), l0 + p.max(q));
                    d[p + nl * q] = fs[b * n + a] - z[p + 2 * q] - z[q + 2 * p];
                }
            }
            apply_inverse(&inv[pair], &mut d, nl * nl);
            pair += 1;
            for q in 0..nl {
                for p in 0..nl {
                    y[(l0 + q) * H + l0 + p] = d[p + nl * q];
                }
            }
        }
        for j in 0..n {
            fs[j * n..(j + 1) * n].copy_from_slice(&y[j * H..j * H + n]);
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
    fs: &[f64],
    y: &mut [f64],
) {
    // r_q = F[:l₀, l₀+q] − Y[:l₀, :l₀] T[:l₀, l₀+q] (rows ≥ l₀ unused)
    let mut r = [[0.0f64; HB]; 2];
    for (q, rq) in r.iter_mut().enumerate().take(nl) {
        let lq = l0 + q;
        rq[..l0].copy_from_slice(&fs[lq * n..lq * n + l0]);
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

/// y ← y + a x for columns of compile-time length (fully unrolled and vectorized).
#[inline(always)]
fn axpy_fixed<const H: usize>(y: &mut [f64; H], a: f64, x: &[f64]) {
    let x: &[f64; H] = x.try_into().expect("a padded column has length H");
    for i in 0..H {
        y[i] += a * x[i];
    }
}

/// y ← M y for the row-major (stride 4) inverse of a small block system of dimension `dim`.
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

/// The inverse of the (nk·nl)×(nk·nl) system X ↦ T_kkᵀ X + X T_ll (vec column-major), row-major
/// with stride 4, by Gauss–Jordan with complete pivoting on the identity. `None` when a pivot
/// falls below `smin` (λ_i + λ_j ≈ 0).
fn small_inverse(
    t: &DMatrix<f64>,
    k0: usize,
    nk: usize,
    l0: usize,
    nl: usize,
    smin: f64,
) -> Option<[f64; 16]> {
    let dim = nk * nl;
    let mut m = [0.0f64; 16];
    for q in 0..nl {
        for p in 0..nk {
            let row = p + nk * q;
            for r in 0..nk {
                // (T_kkᵀ X)[p, q] = Σ_r T[k0 + r, k0 + p] X[r, q]
                m[row * 4 + r + nk * q] += t[(k0 + r, k0 + p)];
            }
            for s in 0..nl {
                // (X T_ll)[p, q] = Σ_s X[p, s] T[l0 + s, l0 + q]
                m[row * 4 + p + nk * s] += t[(l0 + s, l0 + q)];
            }
        }
    }
    let mut out = [0.0f64; 16];
    for c in 0..dim {
        let mut e = [0.0f64; 4];
        e[c] = 1.0;
        let mut mc = m;
        solve_small(&mut mc, &mut e, dim, smin)?;
        for r in 0..dim {
            out[r * 4 + c] = e[r];
        }
    }
    Some(out)
}

/// Inner product with four accumulators (the reduction is latency-bound otherwise).
#[inline(always)]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0f64; 4];
    let ca = a.chunks_exact(4);
    let cb = b.chunks_exact(4);
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        acc[0] += x[0] * y[0];
        acc[1] += x[1] * y[1];
        acc[2] += x[2] * y[2];
        acc[3] += x[3] * y[3];
    }
    let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for (x, y) in ra.iter().zip(rb) {
        s += x * y;
    }
    s
}

/// Gaussian elimination with complete pivoting on a row-major `dim`×`dim` (≤ 4) system stored
/// with row stride 4. `None` if a pivot falls below `smin`.
fn solve_small(m: &mut [f64; 16], b: &mut [f64; 4], dim: usize, smin: f64) -> Option<()> {
    let mut perm = [0usize, 1, 2, 3];
    for c in 0..dim {
        let (mut pr, mut pc, mut best) = (c, c, 0.0);
        for r in c..dim {
            for k in c..dim {
                let v = m[r * 4 + k].abs();
                if v > best {
                    (pr, pc, best) = (r, k, v);
                }
            }
        }
        if best.is_nan() || best <= smin {
            return None;
        }
        if pr != c {
            for k in 0..dim {
                m.swap(pr * 4 + k, c * 4 + k);
            }
            b.swap(pr, c);
        }
        if pc != c {
            for r in 0..dim {
                m.swap(r * 4 + pc, r * 4 + c);
            }
            perm.swap(pc, c);
        }
        let piv = m[c * 4 + c];
        for r in c + 1..dim {
            let f = m[r * 4 + c] / piv;
            if f != 0.0 {
                for k in c..dim {
                    m[r * 4 + k] -= f * m[c * 4 + k];
                }
                b[r] -= f * b[c];
            }
        }
    }
    let mut y = [0.0f64; 4];
    for c in (0..dim).rev() {
        let mut s = b[c];
        for k in c + 1..dim {
            s -= m[c * 4 + k] * y[k];
        }
        y[c] = s / m[c * 4 + c];
    }
    for c in 0..dim {
        b[perm[c]] = y[c];
    }
    Some(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Residual of Aᵀ X + X A + Q = 0 solved via F = −Uᵀ Q U, X = U Y Uᵀ, relative, and the
    /// block sizes of the Schur form.
    fn solve_and_check(a: &DMatrix<f64>) -> Vec<usize> {
        let n = a.nrows();
        let mut s = SchurLyap::new(a).unwrap();
        let q = DMatrix::from_fn(n, n, |i, j| ((i + j) as f64 * 0.3).cos() + (i * j) as f64);
        let mut f = -(s.u.transpose() * &q * &s.u);
        // only the upper triangle may be read: spoil the strict lower one
        for j in 0..n {
            for i in j + 1..n {
                f[(i, j)] = f64::NAN;
            }
        }
        s.solve_symmetric(&mut f);
        let x = &s.u * f * s.u.transpose();
        let r = a.transpose() * &x + &x * a + &q;
        assert!(
            r.norm() < 1e-12 * q.norm() * (1.0 + x.norm()),
            "n = {n}: residual {}",
            r.norm()
        );
        assert!((&x - x.transpose()).norm() <= 1e-12 * x.norm());
        s.blocks.iter().map(|b| b.1).collect()
    }

    #[test]
    fn symmetric_kernel_solves_the_lyapunov_equation_with_complex_pairs() {
        // Stable matrices with complex and real eigenvalues, blocks mixed in every position.
        let mut seen_pairs = false;
        let mut seen_mixed = false;
        for n in [1, 2, 3, 4, 5, 8, 9, 14, 16, 17, 24, 32, 33, 40] {
            for w in [0.0, 0.7, 1.5, 3.0] {
                let a = DMatrix::from_fn(n, n, |i, j| {
                    let x = (i * 7 + j * 3 + n) as f64;
                    0.4 * (x * 0.37).sin() - if i == j { 2.0 + 0.1 * i as f64 } else { 0.0 }
                        + if j == i + 1 {
                            w * (1.0 + 0.2 * i as f64)
                        } else {
                            0.0
                        }
                        - if i == j + 1 { w } else { 0.0 }
                });
                let sizes = solve_and_check(&a);
                seen_pairs |= sizes.contains(&2);
                seen_mixed |= sizes.contains(&2) && sizes.contains(&1);
            }
        }
        assert!(
            seen_pairs && seen_mixed,
            "want complex pairs beside real ones"
        );
    }
}
