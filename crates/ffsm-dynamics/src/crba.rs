//! The composite-rigid-body algorithm over the floating base (Featherstone 2008, §6.2, Table 6.2; floating base §9.3): `H_b`, `H_bm`, `H_m` of paper eq. 1.

use crate::kinematics::{base_pass, check_data, check_pose, check_vec, inertia_pass};
use crate::{Data, DynamicsError, Model};
use ffsm_spatial::Transform;
use nalgebra::DMatrix;

/// CRBA core in base coordinates, after `base_pass` and `inertia_pass`:
/// composite inertias `b_ic`, `H_bm` (base coordinates) in `b_hbm`, and `H_m` in `ff.h_m`.
///
/// `H_m` is written through its flat column-major slice, entry `(i, j)` at `j·n + i`; entries of
/// joints on different branches are zeroed by clearing the matrix first, which a serial chain
/// (every entry written, its ancestors the contiguous range `1..=i`) skips. Walking the ancestors
/// of every pair to find the unrelated entries, as before, was O(n²·depth): with it and the
/// bounds-checked 2-D indexing, [`crba`] on a random chain of n = 30 took 77 k instructions per
/// call, 38 k without (callgrind).
#[inline]
pub(crate) fn crba_base(data: &mut Data) {
    let nb = data.nb;
    let n = nb - 1;
    data.b_ic.copy_from_slice(&data.b_i);
    let hm = data.ff.h_m.as_mut_slice();
    if !data.chain {
        hm.fill(0.0);
    }
    let hbm = data.b_hbm.as_mut_slice();
    for i in (1..nb).rev() {
        let f = data.b_ic[i].mul(&data.b_s[i]);
        let ii = i - 1;
        let col = &mut hbm[6 * ii..6 * i];
        col[..3].copy_from_slice(f.lin.as_slice());
        col[3..].copy_from_slice(f.ang.as_slice());
        if data.chain {
            // the ancestors are 1..=i: column i of the upper triangle (contiguous) and row i of
            // the lower one (stride n, in the columns before)
            let (left, right) = hm.split_at_mut(ii * n);
            let row = left[ii..].chunks_mut(n);
            for ((h, l), s) in right[..ii].iter_mut().zip(row).zip(&data.b_s[1..i]) {
                let hij = s.dot(&f);
                *h = hij;
                l[0] = hij;
            }
            right[ii] = data.b_s[i].dot(&f);
        } else {
            let mut j = i;
            while j != 0 {
                let hij = data.b_s[j].dot(&f);
                let jj = j - 1;
                hm[jj * n + ii] = hij;
                hm[ii * n + jj] = hij;
                j = data.consts[j].parent;
            }
        }
        let p = data.consts[i].parent;
        let ci = data.b_ic[i];
        data.b_ic[p].add_assign(&ci);
    }
}

/// True when body `a` is on the path from body `b` to the base (`a` ≤ `b` in tree order).
#[inline]
pub(crate) fn is_ancestor(data: &Data, a: usize, mut b: usize) -> bool {
    while b > a {
        b = data.consts[b].parent;
    }
    b == a
}

/// `R̄ X` for a 6×n matrix of stacked `[lin; ang]` columns in base coordinates.
#[inline]
pub(crate) fn rotate_columns(
    rot: &nalgebra::Matrix3<f64>,
    src: &DMatrix<f64>,
    dst: &mut DMatrix<f64>,
) {
    for (s, d) in src
        .as_slice()
        .chunks_exact(6)
        .zip(dst.as_mut_slice().chunks_exact_mut(6))
    {
        let lin = rot * nalgebra::Vector3::new(s[0], s[1], s[2]);
        let ang = rot * nalgebra::Vector3::new(s[3], s[4], s[5]);
        d[..3].copy_from_slice(lin.as_slice());
        d[3..].copy_from_slice(ang.as_slice());
    }
}

/// Writes `H_b` and `H_bm` in the project conventions (base origin, Σ_I axes:
/// `H_b = R̄ H_bᵇ R̄ᵀ`, `H_bm = R̄ H_bmᵇ`, `R̄ = diag(R, R)`). `H_b` is written entry by entry,
/// the congruence `R I_o Rᵀ` on its six distinct entries: through a 6×6 temporary and two 3×3
/// products, [`crba`] on the random chain of n = 2 took 235 ns, 213 ns this way (fastest of 11
/// runs each, 2026-12-18).
#[inline]
pub(crate) fn crba_outputs(data: &mut Data) {
    let r = data.base_pose.rot;
    let c = data.b_ic[0];
    // written entry by entry: [[m·1, −[R h]×], [[R h]×, R I_o Rᵀ]], the congruence on its six
    // distinct entries ((R I_o Rᵀ)_ij = a_i·r_j with a_i, r_j the rows of R I_o and R)
    let h = r * c.h;
    let a = r * c.io;
    let e =
        |i: usize, j: usize| a[(i, 0)] * r[(j, 0)] + a[(i, 1)] * r[(j, 1)] + a[(i, 2)] * r[(j, 2)];
    let (xx, yy, zz, xy, xz, yz) = (e(0, 0), e(1, 1), e(2, 2), e(0, 1), e(0, 2), e(1, 2));
    let hb = data.ff.h_b.as_mut_slice();
    #[rustfmt::skip]
    let cols: [f64; 36] = [
        c.m, 0.0, 0.0, 0.0, h.z, -h.y,
        0.0, c.m, 0.0, -h.z, 0.0, h.x,
        0.0, 0.0, c.m, h.y, -h.x, 0.0,
        0.0, -h.z, h.y, xx, xy, xz,
        h.z, 0.0, -h.x, xy, yy, yz,
        -h.y, h.x, 0.0, xz, yz, zz,
    ];
    hb.copy_from_slice(&cols);
    rotate_columns(&r, &data.b_hbm, &mut data.ff.h_bm);
}

/// The joint-space inertia matrix of the free-floating system by the
/// composite-rigid-body algorithm (Featherstone 2008, §6.2, Table 6.2, with the
/// floating base of §9.3): fills `data.ff.h_b`, `data.ff.h_bm`, `data.ff.h_m`
/// such that the kinetic energy is `½ [ẋ_b; q̇]ᵀ [[H_b, H_bm], [H_bmᵀ, H_m]] [ẋ_b; q̇]`
/// (paper eq. 1) with `ẋ_b = [v_o; ω]` in Σ_I axes.
///
/// The recursion runs in base coordinates: `I^c_i = I_i + Σ_children I^c_j`,
/// `H_bm[:, i] = I^c_i S_i`, `H_m[i, j] = S_jᵀ I^c_i S_i` for `j` on the path
/// from `i` to the base, and `H_b = I^c_0` (the whole system's inertia at the
/// base origin).
pub fn crba(
    model: &Model,
    data: &mut Data,
    base_pose: &Transform,
    q: &[f64],
) -> Result<(), DynamicsError> {
    check_data(model, data)?;
    check_pose(base_pose)?;
    check_vec("q", q, data.nb - 1)?;
    data.base_pose = *base_pose;
    base_pass(data, q);
    inertia_pass(data);
    crba_base(data);
    crba_outputs(data);
    Ok(())
}
