//! Real Schur decomposition written for small dense matrices: Householder Hessenberg reduction
//! (LAPACK `dgehd2`), Francis double-shift QR (LAPACK `dlahqr`, Golub & Van Loan 2013 Alg. 7.5.2),
//! standardization of 2×2 blocks (LAPACK `dlanv2`) and reordering by swapping adjacent 1×1/2×2
//! blocks (Bai & Demmel 1993, LAPACK `dlaexc`/`dtrexc`).

use crate::dense::{
    Dm, givens, householder, hypot, refl3_left, refl3_right, rot_cols, rot_rows, solve_small,
};

/// Reduces `h` to upper Hessenberg form `Zᵀ·h·Z` by Householder reflectors (LAPACK `dgehd2`);
/// if `z` is given it is multiplied from the right by the reflectors (start it at `I`). Stays
/// hand-written: `cargo bench -p ffsm-riccati --bench riccati`, rows `kernel hessenberg n=14 ours`
/// and `kernel hessenberg n=14 faer` (faer's `hessenberg_in_place`, sequential, neither forming
/// the orthogonal factor), measured 3.38 µs against faer's 6.73 µs at n = 14 and 10.47 µs
/// against 23.52 µs at n = 28 (the Hamiltonian's order).
pub(crate) fn hessenberg(h: &mut Dm, z: Option<&mut Dm>, v: &mut Vec<f64>, w: &mut Vec<f64>) {
    pulp::Arch::new().dispatch(Hessenberg { h, z, v, w })
}

/// [`hessenberg`] under [`pulp::WithSimd`] (AVX2 column updates when available; same operations
/// in the same order as the baseline build).
struct Hessenberg<'a, 'b> {
    h: &'a mut Dm,
    z: Option<&'b mut Dm>,
    v: &'a mut Vec<f64>,
    w: &'a mut Vec<f64>,
}

impl pulp::WithSimd for Hessenberg<'_, '_> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) {
        hessenberg_kernel(self.h, self.z, self.v, self.w)
    }
}

#[inline(always)]
fn hessenberg_kernel(h: &mut Dm, mut z: Option<&mut Dm>, v: &mut Vec<f64>, w: &mut Vec<f64>) {
    let n = h.r;
    v.clear();
    v.resize(n, 0.0);
    w.clear();
    w.resize(n, 0.0);
    for k in 0..n.saturating_sub(2) {
        let m = n - k - 1; // reflector length
        let alpha = h[(k + 1, k)];
        let (beta, tau) = {
            let col = &mut h.col_mut(k)[k + 2..n];
            householder(alpha, col)
        };
        if tau == 0.0 {
            continue;
        }
        v[0] = 1.0;
        {
            let col = h.col_mut(k);
            v[1..m].copy_from_slice(&col[k + 2..n]);
            col[k + 1] = beta;
            for x in &mut col[k + 2..n] {
                *x = 0.0;
            }
        }
        let v = &v[..m];
        // right: h[:, k+1..n] -= tau (h v) vᵀ
        right_apply(h, v, tau, k + 1, 0, n, w);
        // left: h[k+1..n, k+1..n] -= tau v (vᵀ h)
        for j in (k + 1)..n {
            let c = &mut h.col_mut(j)[k + 1..n];
            let s = tau * c.iter().zip(v).map(|(a, b)| a * b).sum::<f64>();
            for (ci, vi) in c.iter_mut().zip(v) {
                *ci -= s * vi;
            }
        }
        if let Some(z) = z.as_deref_mut() {
            let nz = z.r;
            right_apply(z, v, tau, k + 1, 0, nz, w);
        }
    }
}

/// `m[i0..i1, j0..j0+len(v)] -= tau·(m v)·vᵀ`.
#[inline(always)]
fn right_apply(m: &mut Dm, v: &[f64], tau: f64, j0: usize, i0: usize, i1: usize, w: &mut [f64]) {
    let w = &mut w[i0..i1];
    w.fill(0.0);
    for (jj, &vj) in v.iter().enumerate() {
        let c = &m.col(j0 + jj)[i0..i1];
        for (wi, ci) in w.iter_mut().zip(c) {
            *wi += vj * ci;
        }
    }
    for (jj, &vj) in v.iter().enumerate() {
        let f = tau * vj;
        let c = &mut m.col_mut(j0 + jj)[i0..i1];
        for (ci, wi) in c.iter_mut().zip(w.iter()) {
            *ci -= f * wi;
        }
    }
}

/// Result of the standardization of one 2×2 block (LAPACK `dlanv2`).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Std2 {
    pub a: f64,
    pub b: f64,
    pub c: f64,
    pub d: f64,
    pub cs: f64,
    pub sn: f64,
}

/// Schur factorization of a real 2×2 matrix in standard form (LAPACK `dlanv2`):
/// `[a b; c d] = [cs −sn; sn cs]·[aa bb; cc dd]·[cs sn; −sn cs]` where either `cc = 0` (real
/// eigenvalues) or `aa = dd` and `bb·cc < 0` (complex pair).
pub(crate) fn std2(mut a: f64, mut b: f64, mut c: f64, mut d: f64) -> Std2 {
    let eps = f64::EPSILON;
    let (mut cs, mut sn);
    if c == 0.0 {
        cs = 1.0;
        sn = 0.0;
    } else if b == 0.0 {
        cs = 0.0;
        sn = 1.0;
        std::mem::swap(&mut a, &mut d);
        b = -c;
        c = 0.0;
    } else if a - d == 0.0 && b.signum() != c.signum() {
        cs = 1.0;
        sn = 0.0;
    } else {
        let temp = a - d;
        let mut p = 0.5 * temp;
        let bcmax = b.abs().max(c.abs());
        let bcmis = b.abs().min(c.abs()) * b.signum() * c.signum();
        let scale = p.abs().max(bcmax);
        let mut z = (p / scale) * p + (bcmax / scale) * bcmis;
        if z >= 4.0 * eps {
            // real eigenvalues
            z = p + (scale.sqrt() * z.sqrt()).copysign(p);
            a = d + z;
            d -= (bcmax / z) * bcmis;
            let tau = hypot(c, z);
            cs = z / tau;
            sn = c / tau;
            b -= c;
            c = 0.0;
        } else {
            // complex or nearly equal real eigenvalues: equalize the diagonal
            let sigma = b + c;
            let tau = hypot(sigma, temp);
            cs = (0.5 * (1.0 + sigma.abs() / tau)).sqrt();
            sn = -(p / (tau * cs)) * if sigma >= 0.0 { 1.0 } else { -1.0 };
            let aa = a * cs + b * sn;
            let bb = -a * sn + b * cs;
            let cc = c * cs + d * sn;
            let dd = -c * sn + d * cs;
            a = aa * cs + cc * sn;
            b = bb * cs + dd * sn;
            c = -aa * sn + cc * cs;
            d = -bb * sn + dd * cs;
            let temp = 0.5 * (a + d);
            a = temp;
            d = temp;
            if c != 0.0 {
                if b != 0.0 {
                    if b.signum() == c.signum() {
                        // real eigenvalues: reduce to upper triangular form
                        let sab = b.abs().sqrt();
                        let sac = c.abs().sqrt();
                        p = (sab * sac).copysign(c);
                        let tau = 1.0 / (b + c).abs().sqrt();
                        a = temp + p;
                        d = temp - p;
                        b -= c;
                        c = 0.0;
                        let cs1 = sab * tau;
                        let sn1 = sac * tau;
                        let t = cs * cs1 - sn * sn1;
                        sn = cs * sn1 + sn * cs1;
                        cs = t;
                    }
                } else {
                    b = -c;
                    c = 0.0;
                    let t = cs;
                    cs = -sn;
                    sn = t;
                }
            }
        }
    }
    Std2 { a, b, c, d, cs, sn }
}

/// Standardizes the 2×2 diagonal block at `(j, j)` of the quasi-triangular `t` and applies the
/// rotation to the rest of `t` and to `z`.
pub(crate) fn standardize_block(t: &mut Dm, z: Option<&mut Dm>, j: usize) {
    standardize_block_in(t, z, j, true);
}

/// [`standardize_block`]; with `wantt = false` the rotation is applied to the block only (the
/// rest of `t` is not kept, as in `dlahqr` computing eigenvalues only).
fn standardize_block_in(t: &mut Dm, z: Option<&mut Dm>, j: usize, wantt: bool) {
    let n = t.r;
    let s = std2(t[(j, j)], t[(j, j + 1)], t[(j + 1, j)], t[(j + 1, j + 1)]);
    t[(j, j)] = s.a;
    t[(j, j + 1)] = s.b;
    t[(j + 1, j)] = s.c;
    t[(j + 1, j + 1)] = s.d;
    if !wantt {
        return;
    }
    if j + 2 < n {
        rot_rows(t, j, j + 1, j + 2, n, s.cs, s.sn);
    }
    rot_cols(t, j, j + 1, 0, j, s.cs, s.sn);
    if let Some(z) = z {
        let nz = z.r;
        rot_cols(z, j, j + 1, 0, nz, s.cs, s.sn);
    }
}

/// Francis double-shift QR iteration on an upper Hessenberg `h` (LAPACK `dlahqr` with
/// `wantt = true`), producing the real Schur form in standard form; `z` (if given) is updated by
/// the same orthogonal transformations. On failure returns the index of the unconverged
/// eigenvalue.
pub(crate) fn hqr(h: &mut Dm, z: Option<&mut Dm>) -> Result<(), usize> {
    pulp::Arch::new().dispatch(Hqr { h, z, wantt: true })
}

/// The eigenvalues of the upper Hessenberg `h` only (`dlahqr` with `wantt = false`): every
/// transformation is applied to the active diagonal block alone, so that on return the
/// diagonal 1×1 and standardized 2×2 blocks of `h` carry the eigenvalues (with zero
/// subdiagonal entries between the blocks) but the rest of `h` is not its Schur form.
pub(crate) fn hqr_eigenvalues(h: &mut Dm) -> Result<(), usize> {
    pulp::Arch::new().dispatch(Hqr {
        h,
        z: None,
        wantt: false,
    })
}

/// [`hqr`] as a [`pulp::WithSimd`] operation: the sweep and its reflector kernels are inlined
/// into pulp's target-feature entry point, so they compile to AVX2 (VEX-encoded scalar code and
/// 4-lane column updates) when the CPU has it. The same IEEE operations in the same order: the
/// result does not depend on the instruction set.
struct Hqr<'a, 'b> {
    h: &'a mut Dm,
    z: Option<&'b mut Dm>,
    wantt: bool,
}

impl pulp::WithSimd for Hqr<'_, '_> {
    type Output = Result<(), usize>;

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) -> Self::Output {
        hqr_kernel(self.h, self.z, self.wantt)
    }
}

#[inline(always)]
fn hqr_kernel(h: &mut Dm, mut z: Option<&mut Dm>, wantt: bool) -> Result<(), usize> {
    debug_assert!(wantt || z.is_none());
    let n = h.r;
    if n == 0 {
        return Ok(());
    }
    for j in 0..n {
        for i in (j + 2)..n {
            h[(i, j)] = 0.0;
        }
    }
    let ulp = f64::EPSILON;
    let smlnum = f64::MIN_POSITIVE * (n as f64 / ulp);
    let itmax = 30 * n.max(10);
    let mut i = n - 1;
    loop {
        let mut l = 0usize;
        let mut converged = false;
        for its in 0..=itmax {
            // look for a single small subdiagonal element
            let mut k = i;
            while k > l {
                let hk = h[(k, k - 1)].abs();
                if hk <= smlnum {
                    break;
                }
                let mut tst = h[(k - 1, k - 1)].abs() + h[(k, k)].abs();
                if tst == 0.0 {
                    if k >= 2 {
                        tst += h[(k - 1, k - 2)].abs();
                    }
                    if k + 1 < n {
                        tst += h[(k + 1, k)].abs();
                    }
                }
                if hk <= ulp * tst {
                    // Ahues & Tisseur conservative deflation criterion (as in dlahqr)
                    let hkk1 = h[(k - 1, k)].abs();
                    let ab = hk.max(hkk1);
                    let ba = hk.min(hkk1);
                    let dd = (h[(k - 1, k - 1)] - h[(k, k)]).abs();
                    let aa = h[(k, k)].abs().max(dd);
                    let bb = h[(k, k)].abs().min(dd);
                    let s = aa + ab;
                    if ba * (ab / s) <= smlnum.max(ulp * (bb * (aa / s))) {
                        break;
                    }
                }
                k -= 1;
            }
            l = k;
            if l > 0 {
                h[(l, l - 1)] = 0.0;
            }
            if l + 1 >= i {
                converged = true;
                break;
            }
            // shifts
            let (h11, h12, h21, h22);
            if its == 10 {
                let s = h[(l + 1, l)].abs() + h[(l + 2, l + 1)].abs();
                h11 = 0.75 * s + h[(l, l)];
                h12 = -0.4375 * s;
                h21 = s;
                h22 = h11;
            } else if its == 20 {
                let s = h[(i, i - 1)].abs() + h[(i - 1, i - 2)].abs();
                h11 = 0.75 * s + h[(i, i)];
                h12 = -0.4375 * s;
                h21 = s;
                h22 = h11;
            } else {
                h11 = h[(i - 1, i - 1)];
                h21 = h[(i, i - 1)];
                h12 = h[(i - 1, i)];
                h22 = h[(i, i)];
            }
            let s = h11.abs() + h12.abs() + h21.abs() + h22.abs();
            let (rt1r, rt1i, rt2r, rt2i);
            if s == 0.0 {
                rt1r = 0.0;
                rt1i = 0.0;
                rt2r = 0.0;
                rt2i = 0.0;
            } else {
                let (h11, h12, h21, h22) = (h11 / s, h12 / s, h21 / s, h22 / s);
                let tr = 0.5 * (h11 + h22);
                let det = (h11 - tr) * (h22 - tr) - h12 * h21;
                let rtdisc = det.abs().sqrt();
                if det >= 0.0 {
                    rt1r = tr * s;
                    rt2r = rt1r;
                    rt1i = rtdisc * s;
                    rt2i = -rt1i;
                } else {
                    let a = tr + rtdisc;
                    let b = tr - rtdisc;
                    let r = if (a - h22).abs() <= (b - h22).abs() {
                        a * s
                    } else {
                        b * s
                    };
                    rt1r = r;
                    rt2r = r;
                    rt1i = 0.0;
                    rt2i = 0.0;
                }
            }
            // look for two consecutive small subdiagonal elements
            let mut m = i - 2;
            let mut v = [0.0f64; 3];
            loop {
                let mut h21s = h[(m + 1, m)];
                let s = (h[(m, m)] - rt2r).abs() + rt2i.abs() + h21s.abs();
                h21s /= s;
                v[0] = h21s * h[(m, m + 1)] + (h[(m, m)] - rt1r) * ((h[(m, m)] - rt2r) / s)
                    - rt1i * (rt2i / s);
                v[1] = h21s * (h[(m, m)] + h[(m + 1, m + 1)] - rt1r - rt2r);
                v[2] = h21s * h[(m + 2, m + 1)];
                let s = v[0].abs() + v[1].abs() + v[2].abs();
                v[0] /= s;
                v[1] /= s;
                v[2] /= s;
                if m == l {
                    break;
                }
                let h00 = h[(m, m - 1)].abs() * (v[1].abs() + v[2].abs());
                let h11 = v[0].abs()
                    * (h[(m - 1, m - 1)].abs() + h[(m, m)].abs() + h[(m + 1, m + 1)].abs());
                if h00 <= ulp * h11 {
                    break;
                }
                m -= 1;
            }
            // double-shift QR sweep
            for k in m..i {
                let nr = 3.min(i - k + 1);
                if k > m {
                    for (jj, vj) in v.iter_mut().enumerate().take(nr) {
                        *vj = h[(k + jj, k - 1)];
                    }
                }
                let (beta, t1) = {
                    let (head, tail) = v.split_at_mut(1);
                    householder(head[0], &mut tail[..nr - 1])
                };
                v[0] = beta;
                if k > m {
                    h[(k, k - 1)] = beta;
                    h[(k + 1, k - 1)] = 0.0;
                    if k + 2 < i + 1 {
                        h[(k + 2, k - 1)] = 0.0;
                    }
                } else if m > l {
                    h[(k, k - 1)] *= 1.0 - t1;
                }
                // the columns right of and the rows above the active block only with wantt
                let (col_end, row_start) = if wantt { (n, 0) } else { (i + 1, l) };
                if nr == 3 {
                    let u = [1.0, v[1], v[2]];
                    refl3_left_unit(h, v[1], v[2], t1, k, k, col_end);
                    let i1 = (k + 3).min(i) + 1;
                    refl3_right(h, &u, t1, k, row_start, i1);
                    if let Some(z) = z.as_deref_mut() {
                        let nz = z.r;
                        refl3_right(z, &u, t1, k, 0, nz);
                    }
                } else {
                    let v2 = v[1];
                    let t2 = t1 * v2;
                    for j in k..col_end {
                        let sum = h[(k, j)] + v2 * h[(k + 1, j)];
                        h[(k, j)] -= sum * t1;
                        h[(k + 1, j)] -= sum * t2;
                    }
                    {
                        let (x, y) = h.two_cols_mut(k, k + 1);
                        for (a, b) in x[row_start..=i].iter_mut().zip(y[row_start..=i].iter_mut()) {
                            let sum = *a + v2 * *b;
                            *a -= sum * t1;
                            *b -= sum * t2;
                        }
                    }
                    if let Some(z) = z.as_deref_mut() {
                        let (x, y) = z.two_cols_mut(k, k + 1);
                        for (a, b) in x.iter_mut().zip(y.iter_mut()) {
                            let sum = *a + v2 * *b;
                            *a -= sum * t1;
                            *b -= sum * t2;
                        }
                    }
                }
            }
        }
        if !converged {
            return Err(i);
        }
        if l + 1 == i {
            standardize_block_in(h, z.as_deref_mut(), i - 1, wantt);
        }
        if l == 0 {
            break;
        }
        i = l - 1;
        if i == 0 {
            break;
        }
    }
    Ok(())
}

/// The reflector `I − τ·u·uᵀ`, `u = [1, v2, v3]`, from the left on rows `i..i+3`, columns
/// `j0..j1` of `m`, in the form of LAPACK `dlahqr` (`sum = m₀ + v2·m₁ + v3·m₂`, then
/// `m₀ −= sum·τ`, `m₁ −= sum·τv2`, `m₂ −= sum·τv3`): the unit first entry saves two
/// multiplications per column.
#[inline(always)]
fn refl3_left_unit(m: &mut Dm, v2: f64, v3: f64, tau: f64, i: usize, j0: usize, j1: usize) {
    let r = m.r;
    let (t2, t3) = (tau * v2, tau * v3);
    for col in m.d[j0 * r..j1 * r].chunks_exact_mut(r) {
        let c = &mut col[i..i + 3];
        let sum = c[0] + v2 * c[1] + v3 * c[2];
        c[0] -= sum * tau;
        c[1] -= sum * t2;
        c[2] -= sum * t3;
    }
}

/// Eigenvalues `(re, im)` of a standardized quasi-triangular matrix, in diagonal order.
pub(crate) fn eigenvalues(t: &Dm, re: &mut Vec<f64>, im: &mut Vec<f64>) {
    let n = t.r;
    re.clear();
    im.clear();
    let mut k = 0;
    while k < n {
        if k + 1 < n && t[(k + 1, k)] != 0.0 {
            let w = t[(k, k + 1)].abs().sqrt() * t[(k + 1, k)].abs().sqrt();
            let a = 0.5 * (t[(k, k)] + t[(k + 1, k + 1)]);
            re.extend_from_slice(&[a, a]);
            im.extend_from_slice(&[w, -w]);
            k += 2;
        } else {
            re.push(t[(k, k)]);
            im.push(0.0);
            k += 1;
        }
    }
}

/// Size of the diagonal block starting at `k`.
#[inline]
pub(crate) fn block_size(t: &Dm, k: usize) -> usize {
    if k + 1 < t.r && t[(k + 1, k)] != 0.0 {
        2
    } else {
        1
    }
}

/// Swaps the adjacent diagonal blocks `T11` (order `n1`, at `j1`) and `T22` (order `n2`) of the
/// standardized quasi-triangular `t` by an orthogonal similarity (LAPACK `dlaexc`, Bai & Demmel
/// 1993): solves `T11·X − X·T22 = T12`, takes the QR factorization of `[−X; I]`, applies it and
/// rejects the swap if the would-be-zero block exceeds `10·eps·‖D‖` (backward stability test).
pub(crate) fn swap_blocks(
    t: &mut Dm,
    mut z: Option<&mut Dm>,
    j1: usize,
    n1: usize,
    n2: usize,
) -> Result<(), ()> {
    let n = t.r;
    let j2 = j1 + 1;
    let j3 = j1 + 2;
    let j4 = j1 + 3;
    if n1 == 1 && n2 == 1 {
        let t11 = t[(j1, j1)];
        let t22 = t[(j2, j2)];
        let (cs, sn, _) = givens(t[(j1, j2)], t22 - t11);
        if j3 < n {
            rot_rows(t, j1, j2, j3, n, cs, sn);
        }
        rot_cols(t, j1, j2, 0, j1, cs, sn);
        t[(j1, j1)] = t22;
        t[(j2, j2)] = t11;
        if let Some(z) = z {
            let nz = z.r;
            rot_cols(z, j1, j2, 0, nz, cs, sn);
        }
        return Ok(());
    }
    let nd = n1 + n2;
    let mut d = Dm::zeros(nd, nd);
    for jj in 0..nd {
        for ii in 0..nd {
            d[(ii, jj)] = t[(j1 + ii, j1 + jj)];
        }
    }
    let dnorm = d.max_abs();
    let eps = f64::EPSILON;
    let smlnum = f64::MIN_POSITIVE / eps;
    let thresh = (10.0 * eps * dnorm).max(smlnum);
    // Kronecker system for T11·X − X·T22 = T12, vec(X) column-major (n1 × n2).
    let mut m = [0.0f64; 16];
    let mut rhs = [0.0f64; 4];
    for q in 0..n2 {
        for p in 0..n1 {
            let row = p + n1 * q;
            rhs[row] = d[(p, n1 + q)];
            for r in 0..n1 {
                m[row + 4 * (r + n1 * q)] += d[(p, r)];
            }
            for s in 0..n2 {
                m[row + 4 * (p + n1 * s)] -= d[(n1 + s, n1 + q)];
            }
        }
    }
    let smin = (eps * dnorm).max(smlnum);
    solve_small(&mut m, &mut rhs, nd.min(4).min(n1 * n2), smin).ok_or(())?;
    let x = |p: usize, q: usize| rhs[p + n1 * q];
    let scale = 1.0;
    if n1 == 1 && n2 == 2 {
        let mut u = [scale, x(0, 0), x(0, 1)];
        let (_beta, tau) = {
            let (head, tail) = u.split_at_mut(2);
            householder(tail[0], head)
        };
        u[2] = 1.0;
        let t11 = t[(j1, j1)];
        refl3_left(&mut d, &u, tau, 0, 0, 3);
        refl3_right(&mut d, &u, tau, 0, 0, 3);
        let ws = d[(2, 0)]
            .abs()
            .max(d[(2, 1)].abs())
            .max((d[(2, 2)] - t11).abs());
        if ws > thresh {
            return Err(());
        }
        refl3_left(t, &u, tau, j1, j1, n);
        refl3_right(t, &u, tau, j1, 0, j2 + 1);
        t[(j3, j1)] = 0.0;
        t[(j3, j2)] = 0.0;
        t[(j3, j3)] = t11;
        if let Some(z) = z.as_deref_mut() {
            let nz = z.r;
            refl3_right(z, &u, tau, j1, 0, nz);
        }
    } else if n1 == 2 && n2 == 1 {
        let mut u = [-x(0, 0), -x(1, 0), scale];
        let (_beta, tau) = {
            let (head, tail) = u.split_at_mut(1);
            householder(head[0], tail)
        };
        u[0] = 1.0;
        let t33 = t[(j3, j3)];
        refl3_left(&mut d, &u, tau, 0, 0, 3);
        refl3_right(&mut d, &u, tau, 0, 0, 3);
        let ws = d[(1, 0)]
            .abs()
            .max(d[(2, 0)].abs())
            .max((d[(0, 0)] - t33).abs());
        if ws > thresh {
            return Err(());
        }
        refl3_right(t, &u, tau, j1, 0, j3 + 1);
        refl3_left(t, &u, tau, j1, j2, n);
        t[(j1, j1)] = t33;
        t[(j2, j1)] = 0.0;
        t[(j3, j1)] = 0.0;
        if let Some(z) = z.as_deref_mut() {
            let nz = z.r;
            refl3_right(z, &u, tau, j1, 0, nz);
        }
    } else {
        let mut u1 = [-x(0, 0), -x(1, 0), scale];
        let (_b1, tau1) = {
            let (head, tail) = u1.split_at_mut(1);
            householder(head[0], tail)
        };
        u1[0] = 1.0;
        let temp = -tau1 * (x(0, 1) + u1[1] * x(1, 1));
        let mut u2 = [-temp * u1[1] - x(1, 1), -temp * u1[2], scale];
        let (_b2, tau2) = {
            let (head, tail) = u2.split_at_mut(1);
            householder(head[0], tail)
        };
        u2[0] = 1.0;
        refl3_left(&mut d, &u1, tau1, 0, 0, 4);
        refl3_right(&mut d, &u1, tau1, 0, 0, 4);
        refl3_left(&mut d, &u2, tau2, 1, 0, 4);
        refl3_right(&mut d, &u2, tau2, 1, 0, 4);
        let ws = d[(2, 0)]
            .abs()
            .max(d[(2, 1)].abs())
            .max(d[(3, 0)].abs())
            .max(d[(3, 1)].abs());
        if ws > thresh {
            return Err(());
        }
        refl3_left(t, &u1, tau1, j1, j1, n);
        refl3_right(t, &u1, tau1, j1, 0, j4 + 1);
        refl3_left(t, &u2, tau2, j2, j1, n);
        refl3_right(t, &u2, tau2, j2, 0, j4 + 1);
        t[(j3, j1)] = 0.0;
        t[(j3, j2)] = 0.0;
        t[(j4, j1)] = 0.0;
        t[(j4, j2)] = 0.0;
        if let Some(z) = z.as_deref_mut() {
            let nz = z.r;
            refl3_right(z, &u1, tau1, j1, 0, nz);
            refl3_right(z, &u2, tau2, j2, 0, nz);
        }
    }
    if n2 == 2 {
        standardize_block(t, z.as_deref_mut(), j1);
    }
    if n1 == 2 {
        standardize_block(t, z, j1 + n2);
    }
    Ok(())
}

/// Reorders the standardized real Schur form `t` (with Schur vectors `z`) so that every block
/// whose eigenvalues satisfy `select(re)` comes first (LAPACK `dtrsen`/`dtrexc` strategy: each
/// selected block is bubbled up by adjacent swaps). Returns the order of the leading selected
/// part, or `Err(position)` when a swap was rejected as numerically unstable.
pub(crate) fn reorder(
    t: &mut Dm,
    mut z: Option<&mut Dm>,
    select: impl Fn(f64) -> bool,
) -> Result<usize, usize> {
    let n = t.r;
    let mut ks = 0usize;
    let mut k = 0usize;
    while k < n {
        let nb = block_size(t, k);
        let re = if nb == 2 {
            0.5 * (t[(k, k)] + t[(k + 1, k + 1)])
        } else {
            t[(k, k)]
        };
        if select(re) {
            let mut here = k;
            while here > ks {
                let nbprev = if here >= ks + 2 && t[(here - 1, here - 2)] != 0.0 {
                    2
                } else {
                    1
                };
                swap_blocks(t, z.as_deref_mut(), here - nbprev, nbprev, nb).map_err(|()| here)?;
                here -= nbprev;
            }
            ks += nb;
        }
        k += nb;
    }
    Ok(ks)
}
