//! Coriolis matrices: the full free-floating `C(q, ν)` with `Ḣ − 2C` skew-symmetric, and the reduced `C*` with `c* = C* q̇` and `Ḣ* − 2C*` skew-symmetric.
//!
//! # Derivation
//!
//! Let `ν = [ẋ_b; q̇]` (the base twist `[v_o; ω]` in Σ_I axes, then the joint
//! rates) and let `J_i(q, R_b)` map `ν` to body i's spatial velocity
//! `v_i = J_i ν` in an inertial frame F (we use the fixed frame that coincides
//! with Σ_b at the current instant). Body i's momentum is `I_i v_i` and, in F,
//! `d/dt(I_i v_i) = I_i a_i + v_i ×* I_i v_i` with `a_i = J_i ν̇ + J̇_i ν`.
//! Projecting d'Alembert's principle on `ν` (power `Σ f_iᵀ v_i = Qᵀ ν`) gives
//! `H ν̇ + C ν = Q` with `H = Σ J_iᵀ I_i J_i` and
//!
//! `C = Σ_i J_iᵀ (I_i J̇_i + B_i J_i)`,
//! `B_i = ½ (v_i ×* I_i − I_i v_i× + (I_i v_i)×̄)`, where `(h)×̄ x := x ×* h`
//!
//! (the construction of Echeverría et al. / Pinocchio's `computeCoriolisMatrix`).
//! `B_i v_i = v_i ×* I_i v_i`, so `C ν = c` (the RNEA bias, [`nonlinear_effects`](crate::nonlinear_effects)).
//! With `İ_i = v_i ×* I_i − I_i v_i×` (Featherstone 2008, §2.13 for a moving
//! body's inertia in a fixed frame), `Ḣ − 2C = Σ (J̇_iᵀ I_i J_i − J_iᵀ I_i J̇_i)
//! − Σ J_iᵀ (I_i v_i)×̄ J_i`; the first sum is skew by inspection and `(h)×̄`
//! is skew (linear first it is `[[0, −[f]×], [−[f]×, −[n]×]]`), so `Ḣ − 2C`
//! is skew-symmetric for every `ν`.
//!
//! The columns of `J_i` are: for the base, `F`'s coordinates of a twist
//! `[v_o; ω]` at the base origin, `blockdiag(Rᵀ, Rᵀ)`, whose rate in the fixed
//! frame is `[[0, [Rᵀ v_o]× Rᵀ], [0, 0]]` (the base origin moves with `v_o`);
//! for joint j on body i's path, the motion subspace `S_j` with rate `v_j × S_j`.
//!
//! **Reduction.** With zero momentum `ẋ_b = J_bm q̇`, i.e. `ν = P q̇` with
//! `P = [J_bm; 1]`. Since `H P = [H_b J_bm + H_bm; H_bmᵀ J_bm + H_m] = [0; H*]`
//! and `Ṗ = [J̇_bm; 0]`: `Pᵀ H Ṗ = [0, H*] [J̇_bm; 0] = 0`. Substituting
//! `ν̇ = P q̈ + Ṗ q̇` into `H ν̇ + C ν = [0; τ]` and multiplying by `Pᵀ`
//! (`Pᵀ [0; τ] = τ`) gives `H* q̈ + C* q̇ = τ` with
//!
//! `C* = Pᵀ C P`, hence `C* q̇ = Pᵀ c = c_m + J_bmᵀ c_b = c*` (paper eq. 5),
//!
//! and `Ḣ* = Ṗᵀ H P + Pᵀ Ḣ P + Pᵀ H Ṗ = Pᵀ Ḣ P` (the outer terms vanish as
//! above), so `Ḣ* − 2C* = Pᵀ (Ḣ − 2C) P` is skew-symmetric: the property the
//! SDRE factorization `A(x)` needs.

use crate::free_floating::{ff_core, ff_reduced};
use crate::kinematics::{
    base_pass, check_finite6, check_state, inertia_pass, to_base, velocity_pass,
};
use crate::{Data, DynamicsError, Model};
use ffsm_spatial::{Motion, Transform, skew};

#[inline]
fn col_motion(m: &nalgebra::DMatrix<f64>, k: usize) -> Motion {
    let c = m.column(k);
    Motion {
        lin: nalgebra::Vector3::new(c[0], c[1], c[2]),
        ang: nalgebra::Vector3::new(c[3], c[4], c[5]),
    }
}

#[inline]
fn set_col(
    m: &mut nalgebra::DMatrix<f64>,
    k: usize,
    lin: &nalgebra::Vector3<f64>,
    ang: &nalgebra::Vector3<f64>,
) {
    let mut c = m.column_mut(k);
    c[0] = lin.x;
    c[1] = lin.y;
    c[2] = lin.z;
    c[3] = ang.x;
    c[4] = ang.y;
    c[5] = ang.z;
}

/// Full C after base_pass, inertia_pass, velocity_pass (see the module docs).
pub(crate) fn coriolis_base(data: &mut Data) {
    let nb = data.nb;
    let r = data.base_pose.rot;
    let rt = r.transpose();
    let vo_b = data.b_v[0].lin;
    let dbase = skew(&vo_b) * rt;
    data.coriolis.fill(0.0);
    for i in 0..nb {
        data.cor_j.fill(0.0);
        data.cor_jd.fill(0.0);
        data.cor_j.fixed_view_mut::<3, 3>(0, 0).copy_from(&rt);
        data.cor_j.fixed_view_mut::<3, 3>(3, 3).copy_from(&rt);
        data.cor_jd.fixed_view_mut::<3, 3>(0, 3).copy_from(&dbase);
        let mut j = i;
        while j != 0 {
            let s = data.b_s[j];
            let sd = data.b_v[j].cross_motion(&s);
            set_col(&mut data.cor_j, 5 + j, &s.lin, &s.ang);
            set_col(&mut data.cor_jd, 5 + j, &sd.lin, &sd.ang);
            j = data.consts[j].parent;
        }
        let bi = data.b_i[i];
        let v = data.b_v[i];
        let h = bi.mul(&v);
        for k in 0..data.cor_j.ncols() {
            let x = col_motion(&data.cor_j, k);
            let xd = col_motion(&data.cor_jd, k);
            // I ẋ + ½ (v ×* (I x) − I (v × x) + x ×* h)
            let t = bi.mul(&xd)
                + (v.cross_force(&bi.mul(&x)) - bi.mul(&v.cross_motion(&x)) + x.cross_force(&h))
                    * 0.5;
            set_col(&mut data.cor_tmp, k, &t.lin, &t.ang);
        }
        data.coriolis.gemm_tr(1.0, &data.cor_j, &data.cor_tmp, 1.0);
    }
}

/// The Coriolis matrix of the full free-floating system in the coordinates
/// `ν = [ẋ_b; q̇]` of paper eq. 1 (`data.coriolis`, (n+6)×(n+6)), built as
/// in the module documentation so that `C ν = [c_b; c_m]` and `Ḣ − 2C` is
/// skew-symmetric, at an arbitrary base twist.
pub fn coriolis_matrix(
    model: &Model,
    data: &mut Data,
    base_pose: &Transform,
    q: &[f64],
    base_twist: &Motion,
    qd: &[f64],
) -> Result<(), DynamicsError> {
    check_state(model, data, base_pose, q, qd)?;
    check_finite6("base_twist", &base_twist.lin, &base_twist.ang)?;
    data.base_pose = *base_pose;
    base_pass(data, q);
    inertia_pass(data);
    let v0 = to_base(base_pose, base_twist);
    velocity_pass(data, &v0, qd);
    coriolis_base(data);
    Ok(())
}

/// The reduced Coriolis matrix `C* = Pᵀ C P`, `P = [J_bm; 1]` (`data.c_star_matrix`,
/// n×n) at zero momentum: `c* = C* q̇` (paper eq. 5) and `Ḣ* − 2C*` skew-symmetric
/// (derivation in the module documentation). Also fills the frame-independent
/// fields of `data.ff` and the full `data.coriolis`.
pub fn reduced_coriolis_matrix(
    model: &Model,
    data: &mut Data,
    base_pose: &Transform,
    q: &[f64],
    qd: &[f64],
) -> Result<(), DynamicsError> {
    let n = check_state(model, data, base_pose, q, qd)?;
    // ff_core leaves b_v at the zero-momentum twist.
    ff_core(data, base_pose, q, qd)?;
    coriolis_base(data);
    // C P = C[:, ..6] J_bm + C[:, 6..] and C* = Pᵀ (C P) = J_bmᵀ (C P)[..6, :] + (C P)[6.., :]
    // (explicit loops: the block structure of P = [J_bm; 1] halves the work, and nothing allocates).
    let jbm = &data.ff.j_bm;
    let c = &data.coriolis;
    let cp = &mut data.cor_cp;
    for j in 0..n {
        for i in 0..n + 6 {
            let mut s = c[(i, 6 + j)];
            for k in 0..6 {
                s += c[(i, k)] * jbm[(k, j)];
            }
            cp[(i, j)] = s;
        }
    }
    for j in 0..n {
        for i in 0..n {
            let mut s = cp[(6 + i, j)];
            for k in 0..6 {
                s += jbm[(k, i)] * cp[(k, j)];
            }
            data.c_star_matrix[(i, j)] = s;
        }
    }
    Ok(())
}

/// The blocks of `B_i = ½ (h)×̄ − sym(I crm(v))` (the matrix of the module documentation) for a
/// body with inertia `bi` (base coordinates; first moment `c`, rotational inertia `I_o`) and
/// velocity `v = [v; ω]`, with `I v = [p; ℓ]`: writing `I = [[m 1, −[c]×], [[c]×, I_o]]` and
/// `crm(v) = [[[ω]×, [v]×], [0, [ω]×]]`, `[a]×[b]× = b aᵀ − (a·b) 1` gives
/// `B_i = [[0, −[p]×], [0, B₂₂]]` with
/// `B₂₂ = (c·v) 1 − ½ (v cᵀ + c vᵀ) − ½ (I_o[ω]× + (I_o[ω]×)ᵀ) − ½ [ℓ]×`
/// (so `B_i v = v ×* I v`). Returns `(p, B₂₂)`.
#[inline]
fn body_b_blocks(
    bi: &crate::data::RigidInertia,
    v: &Motion,
) -> (ffsm_spatial::Vec3, ffsm_spatial::Mat3) {
    let f = bi.mul(v);
    let (c, vl, w) = (bi.h, v.lin, v.ang);
    // I_o [ω]×: row i is (I_o row i) × ω (I_o symmetric)
    let mut iw = ffsm_spatial::Mat3::zeros();
    for i in 0..3 {
        let r = bi.io.column(i).cross(&w);
        for j in 0..3 {
            iw[(i, j)] = r[j];
        }
    }
    let cv = c.dot(&vl);
    let l = f.ang;
    let lx = skew(&l);
    let mut b = ffsm_spatial::Mat3::zeros();
    for j in 0..3 {
        for i in 0..3 {
            b[(i, j)] = -0.5 * (vl[i] * c[j] + c[i] * vl[j] + iw[(i, j)] + iw[(j, i)] + lx[(i, j)])
                + if i == j { cv } else { 0.0 };
        }
    }
    (f.lin, b)
}

#[inline]
fn v6(m: &Motion) -> ffsm_spatial::Vec6 {
    ffsm_spatial::Vec6::new(m.lin.x, m.lin.y, m.lin.z, m.ang.x, m.ang.y, m.ang.z)
}

#[inline]
fn col6(m: &nalgebra::DMatrix<f64>, k: usize) -> ffsm_spatial::Vec6 {
    let c = m.column(k);
    ffsm_spatial::Vec6::new(c[0], c[1], c[2], c[3], c[4], c[5])
}

/// `C*` by composite sums in O(n²) (after `ff_core`): see [`reduced_coriolis_recursive`]; each
/// entry is one 24-term inner product of a row vector Φ_r and one of three column vectors Ψ_c.
pub(crate) fn c_star_recursive(data: &mut Data) {
    let nb = data.nb;
    let n = nb - 1;
    // Composite B matrices BC_k = Σ_{i ∈ subtree(k)} B_i = [[0, −[P_k]×], [0, B₂₂_k]] (parents
    // precede children).
    for i in 0..nb {
        data.cor_b[i] = body_b_blocks(&data.b_i[i], &data.b_v[i]);
    }
    for i in (1..nb).rev() {
        let p = data.consts[i].parent;
        let (pc, bc) = data.cor_b[i];
        data.cor_b[p].0 += pc;
        data.cor_b[p].1 += bc;
    }
    // Φ_r = [u_r; α_r; β_r; s_r] with α_r = IC_{b_r} s_r (the base-coordinate H_bm column) and
    // β_r = BC_{b_r}ᵀ s_r = [0; P × s_lin + B₂₂ᵀ s_ang] (stored: its angular half).
    for r in 0..n {
        let br = r + 1;
        let s = data.b_s[br];
        let (pc, bc) = &data.cor_b[br];
        let ba = pc.cross(&s.lin) + bc.tr_mul(&s.ang);
        let phi = &mut data.cor_phi[r];
        phi[..6].copy_from_slice(&data.b_jbm.as_slice()[6 * r..6 * r + 6]);
        phi[6..12].copy_from_slice(&data.b_hbm.as_slice()[6 * r..6 * r + 6]);
        phi[12..15].copy_from_slice(ba.as_slice());
        phi[15..18].copy_from_slice(s.lin.as_slice());
        phi[18..21].copy_from_slice(s.ang.as_slice());
    }
    // Ancestor sets as bit masks (anc[i] bit a ⇔ a ⪯ i) when the tree has at most 64 bodies.
    let mut anc = [0u64; 64];
    let masks = nb <= 64;
    if masks {
        anc[0] = 1;
        for i in 1..nb {
            anc[i] = anc[data.consts[i].parent] | (1u64 << i);
        }
    }
    let is_anc = |data: &Data, a: usize, b: usize| {
        if masks {
            anc[b] >> a & 1 == 1
        } else {
            crate::crba::is_ancestor(data, a, b)
        }
    };
    let vo = data.b_v[0].lin;
    let ic0 = data.b_ic[0];
    let bc0 = data.cor_b[0];
    // BC_k x = [−P_k × x_ang; B₂₂_k x_ang]
    let bc_mul = |b: &(ffsm_spatial::Vec3, ffsm_spatial::Mat3), x: &Motion| {
        let a = b.1 * x.ang;
        let l = -b.0.cross(&x.ang);
        ffsm_spatial::Vec6::new(l.x, l.y, l.z, a.x, a.y, a.z)
    };
    for c in 0..n {
        let bc = c + 1;
        let u = col6(&data.b_jbm, c);
        let um = Motion {
            lin: nalgebra::Vector3::new(u[0], u[1], u[2]),
            ang: nalgebra::Vector3::new(u[3], u[4], u[5]),
        };
        // w_c = J̇_base u_c = [v_o × ω_c; 0], ṡ_c = v_{b_c} × s_c.
        let wm = Motion {
            lin: vo.cross(&um.ang),
            ang: nalgebra::Vector3::zeros(),
        };
        let w = v6(&wm);
        let sm = data.b_s[bc];
        let s = v6(&sm);
        let sdm = data.b_v[bc].cross_motion(&sm);
        let sd = v6(&sdm);
        // g_c = IC_{b_c} ṡ_c + BC_{b_c} s_c, f0_c = IC_0 w_c + BC_0 u_c + g_c.
        let g = v6_force(&data.b_ic[bc].mul(&sdm)) + bc_mul(&data.cor_b[bc], &sm);
        let f0 = v6_force(&ic0.mul(&wm)) + bc_mul(&bc0, &um) + g;
        // C*[r, c] = Φ_r · Ψ_c: Ψ_c = [f0; w; u_ang; 0] (r, c unrelated),
        // [f0; w + ṡ; u_ang + s_ang; 0] (c ⪯ r) or [f0; w; u_ang; g] (r ≺ c).
        let psi = &mut data.cor_psi[c];
        for p in psi.iter_mut() {
            p[..6].copy_from_slice(f0.as_slice());
            p[6..12].copy_from_slice(w.as_slice());
            p[12..15].copy_from_slice(&u.as_slice()[3..]);
            p[15..].fill(0.0);
        }
        for k in 0..6 {
            psi[1][6 + k] += sd[k];
            psi[2][15 + k] = g[k];
        }
        for k in 0..3 {
            psi[1][12 + k] += s[3 + k];
        }
    }
    for c in 0..n {
        let bc = c + 1;
        for r in 0..n {
            let br = r + 1;
            let rel = if is_anc(data, bc, br) {
                1
            } else if is_anc(data, br, bc) {
                2
            } else {
                0
            };
            data.c_star_matrix[(r, c)] = dot24(&data.cor_phi[r], &data.cor_psi[c][rel]);
        }
    }
}

/// Inner product of two 24-vectors in four lanes (fixed sizes, so it vectorizes).
#[inline(always)]
fn dot24(a: &[f64; 24], b: &[f64; 24]) -> f64 {
    let mut acc = [0.0f64; 4];
    for i in 0..6 {
        for k in 0..4 {
            acc[k] += a[4 * i + k] * b[4 * i + k];
        }
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3])
}

#[inline]
fn v6_force(f: &ffsm_spatial::Force) -> ffsm_spatial::Vec6 {
    ffsm_spatial::Vec6::new(f.lin.x, f.lin.y, f.lin.z, f.ang.x, f.ang.y, f.ang.z)
}

/// The reduced Coriolis matrix `C* = Pᵀ C P` (`data.c_star_matrix`, n×n) at zero momentum, the
/// same matrix as [`reduced_coriolis_matrix`] (so `c* = C* q̇`, paper eq. 5, and `Ḣ* − 2C*`
/// skew-symmetric) but by composite sums in O(n²) with 6-vector inner products, without
/// forming the full `C` (`data.coriolis` is left untouched). Also fills the frame-independent
/// fields of `data.ff` (as [`free_floating_terms`](crate::free_floating_terms) does).
///
/// With `K_i = J_i P` (column c: `u_c + [c ⪯ i] s_c`, `u_c` the zero-momentum base twist per
/// unit `q̇_c`, `s_c` joint c's axis) and `K̇_i = J̇_i P` (column c: `w_c + [c ⪯ i] ṡ_c`,
/// `w_c = [v_o × ω(u_c); 0]`, `ṡ_c = v_c × s_c`),
/// `C* = Σ_i K_iᵀ (I_i K̇_i + B_i K_i)`. Splitting `K_i = U + Σ_{c ⪯ i} s_c e_cᵀ` and summing
/// over subtrees with the composites `IC_k = Σ_{sub(k)} I_i`, `BC_k = Σ_{sub(k)} B_i`:
///
/// `C*[r, c] = u_r·f0_c + α_r·w_c + β_r·u_c + [c ⪯ r](α_r·ṡ_c + β_r·s_c) + [r ≺ c] s_r·g_c`
///
/// with `α_r = IC_r s_r`, `β_r = BC_rᵀ s_r`, `g_c = IC_c ṡ_c + BC_c s_c`,
/// `f0_c = IC_0 w_c + BC_0 u_c + g_c` (the composite form of Pinocchio's
/// `computeCoriolisMatrix`, Echeverría et al.; derivation in docs/theory.md §6).
pub fn reduced_coriolis_recursive(
    model: &Model,
    data: &mut Data,
    base_pose: &Transform,
    q: &[f64],
    qd: &[f64],
) -> Result<(), DynamicsError> {
    check_state(model, data, base_pose, q, qd)?;
    // ff_core leaves b_v at the zero-momentum twist and b_ic at the composite inertias.
    ff_core(data, base_pose, q, qd)?;
    c_star_recursive(data);
    Ok(())
}

/// `H*` (`data.ff.h_star`, paper eq. 5), `J_bm` (`data.ff.j_bm`, Σ_I axes, paper eq. 4) and
/// `C*` (`data.c_star_matrix`, as [`reduced_coriolis_recursive`]): what a state-dependent
/// factorization `A = [[0, 1], [0, −H*⁻¹C*]]`, `B = [0; H*⁻¹]`, `C = [0, J_bm]` of the reduced
/// model needs, without the RNEA bias and the other outputs of `data.ff` (which keep their
/// previous values). Same numbers as [`reduced_coriolis_recursive`], bit for bit.
pub fn reduced_sdc_terms(
    model: &Model,
    data: &mut Data,
    base_pose: &Transform,
    q: &[f64],
    qd: &[f64],
) -> Result<(), DynamicsError> {
    check_state(model, data, base_pose, q, qd)?;
    ff_reduced(data, base_pose, q, qd)?;
    c_star_recursive(data);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const LINK: &str = r#"<inertial><origin xyz="0.1 -0.05 0.2" rpy="0.3 0.1 -0.2"/><mass value="MASS"/><inertia ixx="0.3" ixy="0.01" ixz="-0.02" iyy="0.2" iyz="0.03" izz="0.25"/></inertial>"#;

    /// A branched tree (base with two chains, one joint prismatic) with offset, rotated inertias.
    fn tree() -> Model {
        let l = |n: &str, m: f64| {
            format!(
                r#"<link name="{n}">{}</link>"#,
                LINK.replace("MASS", &m.to_string())
            )
        };
        let lim = r#"<limit lower="-3" upper="3" effort="5" velocity="3"/>"#;
        let xml = format!(
            r#"<robot name="t">{}{}{}{}{}{}
            <joint name="j1" type="revolute"><parent link="base"/><child link="a"/>
              <origin xyz="0.3 0.1 0" rpy="0.2 0 0.4"/><axis xyz="0 0 1"/>{lim}</joint>
            <joint name="j2" type="revolute"><parent link="a"/><child link="b"/>
              <origin xyz="0 0.5 0.1"/><axis xyz="1 0 0"/>{lim}</joint>
            <joint name="j3" type="prismatic"><parent link="b"/><child link="c"/>
              <origin xyz="0.2 0 0.4" rpy="0 0.3 0"/><axis xyz="0 0.6 0.8"/>{lim}</joint>
            <joint name="j4" type="revolute"><parent link="base"/><child link="d"/>
              <origin xyz="-0.3 0 0.2"/><axis xyz="0 1 0"/>{lim}</joint>
            <joint name="j5" type="revolute"><parent link="d"/><child link="e"/>
              <origin xyz="0 0 0.6" rpy="0.5 0 0"/><axis xyz="0.6 0 0.8"/>{lim}</joint>
            </robot>"#,
            l("base", 40.0),
            l("a", 3.0),
            l("b", 2.0),
            l("c", 1.5),
            l("d", 2.5),
            l("e", 1.0)
        );
        Model::from_urdf_str(&xml, "tree").unwrap()
    }

    #[test]
    fn recursive_c_star_equals_the_dense_projection_on_a_branched_tree() {
        let m = tree();
        let n = m.nq();
        let mut d1 = Data::new(&m);
        let mut d2 = Data::new(&m);
        let pose = Transform::new(
            nalgebra::Rotation3::from_scaled_axis(nalgebra::Vector3::new(0.2, -0.1, 0.4))
                .into_inner(),
            nalgebra::Vector3::new(0.5, -1.0, 2.0),
        );
        let mut worst: f64 = 0.0;
        for k in 0..20 {
            let t = k as f64;
            let q: Vec<f64> = (0..n).map(|i| (0.7 * t + 1.3 * i as f64).sin()).collect();
            let qd: Vec<f64> = (0..n)
                .map(|i| 2.0 * (0.4 * t - 0.9 * i as f64).cos())
                .collect();
            reduced_coriolis_matrix(&m, &mut d1, &pose, &q, &qd).unwrap();
            reduced_coriolis_recursive(&m, &mut d2, &pose, &q, &qd).unwrap();
            let mut d3 = Data::new(&m);
            reduced_sdc_terms(&m, &mut d3, &pose, &q, &qd).unwrap();
            assert_eq!(d3.c_star_matrix, d2.c_star_matrix);
            assert_eq!(d3.ff.h_star, d2.ff.h_star);
            assert_eq!(d3.ff.j_bm, d2.ff.j_bm);
            let scale = d1.c_star_matrix.amax().max(1e-300);
            let e = (&d1.c_star_matrix - &d2.c_star_matrix).amax() / scale;
            worst = worst.max(e);
            assert_eq!(d1.ff.h_star, d2.ff.h_star);
            assert_eq!(d1.ff.c_star, d2.ff.c_star);
        }
        assert!(worst < 1e-12, "relative difference {worst}");
    }
}
