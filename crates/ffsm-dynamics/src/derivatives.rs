//! Analytical derivatives of the free-floating dynamics: floating-base RNEA and ABA derivatives on the base's SE(3) tangent, and the reduced (zero-momentum) dynamics of paper eq. 5 with the base twist's joint dependence.
//!
//! The recursions run in base coordinates (a fixed frame coinciding with Σ_b at the current
//! instant), where a joint's perturbation moves its subtree rigidly along its motion subspace
//! `S_j`. With `λ(j)` the parent of body `j`, `v`, `a`, `f` the body velocities, accelerations
//! and net forces of the RNEA, `F_k = Σ_{i ⪰ k} f_i` the composite (transmitted) forces,
//! `I^C_k` the composite inertias and, per body,
//!
//! ```text
//! E_i = crf(v_i)·I_i − I_i·crm(v_i) + H̄(I_i v_i),   H̄(h)·u = u ×* h,
//! u_j = v_λ(j) × S_j,   y_j = a_λ(j) × S_j − u_j × v_λ(j),
//! ```
//!
//! (`E_i u` is the change of `f_i` when every velocity of the subtree moves by `u` with its
//! acceleration held, the rigid-body part of the derivative factored out), the derivatives of
//! `τ_k = S_kᵀ F_k` with the base motion held are, for `j ⪯ k` (`j` on the path from `k` to
//! the base, `j = k` included),
//!
//! ```text
//! ∂τ_k/∂q_j = (I^C_k S_k)·y_j + (E^Cᵀ_k S_k)·u_j,      ∂τ_k/∂q̇_j = 2 (I^C_k S_k)·u_j + (E^Cᵀ_k S_k)·S_j,
//! ```
//!
//! and for `k ≺ j`, with the subtree vectors `A^q_j = I^C_j y_j + E^C_j u_j + S_j ×* F_j` and
//! `A^v_j = 2 I^C_j u_j + E^C_j S_j`, `∂τ_k/∂q_j = S_k·A^q_j`, `∂τ_k/∂q̇_j = S_k·A^v_j`; the base
//! wrench has `∂F_0/∂q_j = A^q_j`, `∂F_0/∂q̇_j = A^v_j`. The base's own motion enters through
//! `∂F_k/∂v_0 = E^C_k + I^C_k crm(v_0)` (the base has no `v × S q̇` term of its own),
//! `∂F_k/∂a_0 = I^C_k`. The derivation is in docs/theory.md ("Derivatives
//! of the free-floating dynamics"); it is the fixed-frame form of Carpentier & Mansard (RSS 2018)
//! with the base treated as a six-column joint. The base pose's tangent is the left
//! perturbation in Σ_I (docs/conventions.md, "Derivatives"): `p ← p + δp`, `R ← exp([δθ]×) R`.

use crate::aba::base_classical_acc;
use crate::crba::{crba_base, crba_outputs};
use crate::free_floating::{ff_reduced, ic0, jbm_base, reduced_unchecked_with};
use crate::kinematics::{
    base_pass, check_finite6, check_state, check_vec, inertia_pass, to_base, velocity_pass,
};
use crate::linalg::{cholesky_into, neg_mul_into, spd_inverse_into};
use crate::rnea::{base_spatial_acc, rnea_base, wrench_to_world};
use crate::{Data, DynamicsError, Model};
use ffsm_spatial::{Force, Mat3, Motion, Transform, Vec3, skew};

/// The angular block of `E_i = crf(v)·I − I·crm(v) + H̄(I v)` for one body (base coordinates,
/// `I = [[m, −[h]×], [[h]×, I_o]]`, `v = [v_l; ω]`, momentum `p = I v`). Written out blockwise,
/// `E_i = [[0, −2[p_l]×], [0, E22]]` with
/// `E22 = −([v_l]×[h]× + [h]×[v_l]×) + [ω]×I_o − I_o[ω]× − [p_a]×`
/// (`[v]×[h]× + [h]×[v]× = h v_lᵀ + v_l hᵀ − 2(v_l·h)·1`): `E_i x` depends on the angular
/// part of `x` only, and composites add block by block.
#[inline]
fn e22_of(ii: &crate::data::RigidInertia, v: &Motion, p: &Force) -> Mat3 {
    let (vl, w, h) = (v.lin, v.ang, ii.h);
    // [ω]×I_o − I_o[ω]× = A + Aᵀ with A = [ω]×I_o (I_o symmetric): three cross products
    // instead of two 3×3 products
    let io = &ii.io;
    let a = Mat3::from_columns(&[
        w.cross(&io.column(0).into_owned()),
        w.cross(&io.column(1).into_owned()),
        w.cross(&io.column(2).into_owned()),
    ]);
    let comm = a + a.transpose();
    let sym = h * vl.transpose() + vl * h.transpose();
    let d = 2.0 * vl.dot(&h);
    let mut e = comm - sym - skew(&p.ang);
    for k in 0..3 {
        e[(k, k)] += d;
    }
    e
}

/// `E^C x = [−2 P_l × x_a; E22^C x_a]` (see [`e22_of`]).
#[inline]
fn e_mul(e22: &Mat3, pl: &Vec3, x: &Motion) -> Force {
    Force {
        lin: -2.0 * pl.cross(&x.ang),
        ang: e22 * x.ang,
    }
}

/// `E^Cᵀ s = [0; 2 P_l × s_l + E22^Cᵀ s_a]`, as a force (it pairs with motions).
#[inline]
fn e_tr_mul(e22: &Mat3, pl: &Vec3, s: &Motion) -> Force {
    Force {
        lin: Vec3::zeros(),
        ang: 2.0 * pl.cross(&s.lin) + e22.tr_mul(&s.ang),
    }
}

/// The held-base derivative core, in base coordinates, after `base_pass`, `inertia_pass`,
/// `velocity_pass`, `rnea_base` (so `b_a` and the composite forces `b_f` are those of the state)
/// and `crba_base` (`b_ic`, `b_hbm`): fills the scratch vectors and the n×n blocks `dq`, `dv`
/// (module documentation), and with `want_mq` the momentum's joint derivative `M^q_j` of
/// [`momentum_composites`] (the reduced derivatives need it, the RNEA and ABA ones do not).
///
/// Compiled for AVX2 + FMA and chosen at run time where the CPU has them (pulp's dispatch, as
/// `linalg::neg_mul_into`; no operation is fused or reordered, so the results are those of the
/// baseline build).
pub(crate) fn held_base_core(data: &mut Data, fill_mass: bool, want_mq: bool) {
    pulp::Arch::new().dispatch(HeldBaseCore {
        data,
        fill_mass,
        want_mq,
    });
}

/// [`held_base_core`] as a [`pulp::WithSimd`] operation.
struct HeldBaseCore<'a> {
    data: &'a mut Data,
    fill_mass: bool,
    want_mq: bool,
}

impl pulp::WithSimd for HeldBaseCore<'_> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) {
        held_base_core_body(self.data, self.fill_mass, self.want_mq);
    }
}

/// The body of [`held_base_core`] (inlined into pulp's target-feature context).
#[inline(always)]
fn held_base_core_body(data: &mut Data, fill_mass: bool, want_mq: bool) {
    let nb = data.nb;
    // the body momenta once, for E_i and for the composite momenta of momentum_terms
    let d = &mut data.der;
    for i in 0..nb {
        let v = data.b_v[i];
        let p = data.b_i[i].mul(&v);
        d.hc[i] = p;
        d.e22[i] = e22_of(&data.b_i[i], &v, &p);
    }
    for i in (1..nb).rev() {
        let p = data.consts[i].parent;
        let e = d.e22[i];
        d.e22[p] += e;
    }
    momentum_composites(data, want_mq);
    // a serial chain from CHAIN_PAIRS_MIN joints on: the pair loop by columns (chain_pairs)
    let by_columns = data.chain && nb > CHAIN_PAIRS_MIN;
    let d = &mut data.der;
    for j in 1..nb {
        let p = data.consts[j].parent;
        let (vl, al, s) = (data.b_v[p], data.b_a[p], data.b_s[j]);
        let u = d.u[j];
        let y = al.cross_motion(&s) - u.cross_motion(&vl);
        let ic = &data.b_ic[j];
        let (e22, pl) = (&d.e22[j], &d.hc[j].lin);
        d.y[j] = y;
        d.pk[j] = if fill_mass {
            ic.mul(&s)
        } else {
            // the CRBA of this state already formed I^C_j S_j as H_bm's column
            let c = &data.b_hbm.as_slice()[6 * (j - 1)..6 * j];
            Force {
                lin: Vec3::new(c[0], c[1], c[2]),
                ang: Vec3::new(c[3], c[4], c[5]),
            }
        };
        d.qk[j] = e_tr_mul(e22, pl, &s);
        d.aq[j] = ic.mul(&y) + e_mul(e22, pl, &u) + s.cross_force(&data.b_f[j]);
        d.av[j] = ic.mul(&u) * 2.0 + e_mul(e22, pl, &s);
        let pj = &mut d.pair_j[j];
        for (dst, v) in pj
            .chunks_exact_mut(3)
            .zip([s.lin, s.ang, u.lin, u.ang, y.lin, y.ang])
        {
            dst.copy_from_slice(v.as_slice());
        }
        let pk = &mut d.pair_k[j];
        let (p, a, v) = (d.pk[j], d.aq[j], d.av[j]);
        let parts = [p.lin, p.ang, d.qk[j].ang, a.lin, a.ang, v.lin, v.ang];
        for (dst, v) in pk.chunks_exact_mut(3).zip(parts) {
            dst.copy_from_slice(v.as_slice());
        }
        if by_columns {
            let (n, jj) = (nb - 1, j - 1);
            let (sk, ss) = (&mut d.soa_k, &mut d.soa_s);
            for (c, x) in pk[..9].iter().enumerate() {
                sk[c * n + jj] = *x;
            }
            for (c, x) in d.pair_j[j][..6].iter().enumerate() {
                ss[c * n + jj] = *x;
            }
        }
    }
    if by_columns {
        chain_pairs(data, fill_mass);
        return;
    }
    // Entries of joints on different branches stay zero (cleared unless the model is a serial
    // chain, where every entry is written). Flat column-major slices: entry
    // (k, j) at j·n + k (the bounds-checked 2-D indexing of DMatrix cost a third of the pairs).
    let n = nb - 1;
    let (dq, dv) = (d.dq.as_mut_slice(), d.dv.as_mut_slice());
    let hm = data.ff.h_m.as_mut_slice();
    if !data.chain {
        dq.fill(0.0);
        dv.fill(0.0);
        if fill_mass {
            hm.fill(0.0);
        }
    }
    for k in 1..nb {
        let kv = &d.pair_k[k];
        let (pk, qa, aqk, avk) = (&kv[..6], &kv[6..9], &kv[9..15], &kv[15..]);
        let kk = k - 1;
        if fill_mass {
            // the CRBA's column: H_bm[:, k] = I^C_k S_k, H_m[k, j] = S_j·I^C_k S_k (j ⪯ k)
            data.b_hbm.as_mut_slice()[6 * kk..6 * k].copy_from_slice(pk);
        }
        let mut j = k;
        while j != 0 {
            let jj = j - 1;
            let jv = &d.pair_j[j];
            let (s, u, y) = (&jv[..6], &jv[6..12], &jv[12..]);
            // E^Cᵀ_k S_k has no linear part (e_tr_mul)
            dq[jj * n + kk] = dot6(pk, y) + dot3(qa, &u[3..]);
            dv[jj * n + kk] = 2.0 * dot6(pk, u) + dot3(qa, &s[3..]);
            if fill_mass {
                let h = dot6(s, pk);
                hm[jj * n + kk] = h;
                hm[kk * n + jj] = h;
            }
            if j != k {
                dq[kk * n + jj] = dot6(s, aqk);
                dv[kk * n + jj] = dot6(s, avk);
            }
            j = data.consts[j].parent;
        }
    }
}

/// The joint count from which [`held_base_core_body`] takes a serial chain's pairs by columns
/// ([`chain_pairs`]): below it the short vector loops ran more instructions than the
/// entry-by-entry dots (callgrind, `aba_derivatives`: +4 % at n = 7, −2 % at n = 18).
const CHAIN_PAIRS_MIN: usize = 16;

/// The pair loop of [`held_base_core_body`] for a serial chain (the ancestors of joint `k` are
/// joints `1..=k`), by columns: column `j` of `dq`, `dv` (and `H_m`) on and below the diagonal
/// is, over the contiguous rows `k ≥ j`, a sum of the `k`-side components (`der.soa_k`) scaled
/// by `j`'s (`pair_j`), and column `k` above the diagonal a sum of the `S_j` components
/// (`der.soa_s`) scaled by `k`'s (`pair_k`): the same products summed in the same order as
/// [`dot6`] and [`dot3`] per entry (so the same results), as element-wise loops over contiguous
/// runs that the AVX2 context vectorizes, where the entry-by-entry dots ran one pair at a time.
#[inline(always)]
fn chain_pairs(data: &mut Data, fill_mass: bool) {
    let n = data.nb - 1;
    let d = &mut data.der;
    let (sk, ss) = (&d.soa_k, &d.soa_s);
    let (dq, dv) = (d.dq.as_mut_slice(), d.dv.as_mut_slice());
    let hm = data.ff.h_m.as_mut_slice();
    if fill_mass {
        let hbm = data.b_hbm.as_mut_slice();
        for k in 1..=n {
            hbm[6 * (k - 1)..6 * k].copy_from_slice(&d.pair_k[k][..6]);
        }
    }
    for jj in 0..n {
        let jv = &d.pair_j[jj + 1];
        let (s, u, y) = (&jv[..6], &jv[6..12], &jv[12..18]);
        let len = n - jj;
        let comp = |c: usize| &sk[c * n + jj..c * n + jj + len];
        let (p0, p1, p2, p3, p4, p5) = (comp(0), comp(1), comp(2), comp(3), comp(4), comp(5));
        let (q0, q1, q2) = (comp(6), comp(7), comp(8));
        let cq = &mut dq[jj * n + jj..jj * n + n];
        let cv = &mut dv[jj * n + jj..jj * n + n];
        for t in 0..len {
            let (a0, a1, a2, a3, a4, a5) = (p0[t], p1[t], p2[t], p3[t], p4[t], p5[t]);
            let (b0, b1, b2) = (q0[t], q1[t], q2[t]);
            // dot6(pk, y) + dot3(qa, u_ang); 2·dot6(pk, u) + dot3(qa, s_ang)
            cq[t] = ((a0 * y[0] + a1 * y[1] + a2 * y[2]) + (a3 * y[3] + a4 * y[4] + a5 * y[5]))
                + (b0 * u[3] + b1 * u[4] + b2 * u[5]);
            cv[t] = 2.0
                * ((a0 * u[0] + a1 * u[1] + a2 * u[2]) + (a3 * u[3] + a4 * u[4] + a5 * u[5]))
                + (b0 * s[3] + b1 * s[4] + b2 * s[5]);
        }
        if fill_mass {
            let ch = &mut hm[jj * n + jj..jj * n + n];
            for t in 0..len {
                // dot6(s, pk)
                ch[t] = (s[0] * p0[t] + s[1] * p1[t] + s[2] * p2[t])
                    + (s[3] * p3[t] + s[4] * p4[t] + s[5] * p5[t]);
            }
        }
    }
    for kk in 1..n {
        let kv = &d.pair_k[kk + 1];
        let (pk, aq, av) = (&kv[..6], &kv[9..15], &kv[15..21]);
        let comp = |c: usize| &ss[c * n..c * n + kk];
        let (s0, s1, s2, s3, s4, s5) = (comp(0), comp(1), comp(2), comp(3), comp(4), comp(5));
        let cq = &mut dq[kk * n..kk * n + kk];
        let cv = &mut dv[kk * n..kk * n + kk];
        for t in 0..kk {
            let (a0, a1, a2, a3, a4, a5) = (s0[t], s1[t], s2[t], s3[t], s4[t], s5[t]);
            // dot6(s, aq_k), dot6(s, av_k)
            cq[t] = (a0 * aq[0] + a1 * aq[1] + a2 * aq[2]) + (a3 * aq[3] + a4 * aq[4] + a5 * aq[5]);
            cv[t] = (a0 * av[0] + a1 * av[1] + a2 * av[2]) + (a3 * av[3] + a4 * av[4] + a5 * av[5]);
        }
        if fill_mass {
            let ch = &mut hm[kk * n..kk * n + kk];
            for t in 0..kk {
                // dot6(s, pk): the mirror of the entry below the diagonal
                ch[t] = (s0[t] * pk[0] + s1[t] * pk[1] + s2[t] * pk[2])
                    + (s3[t] * pk[3] + s4[t] * pk[4] + s5[t] * pk[5]);
            }
        }
    }
}

/// `a·b` of 3-vectors, summed left to right (as nalgebra's `dot`).
#[inline(always)]
fn dot3(a: &[f64], b: &[f64]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// `a·b` of packed 6-vectors `[lin; ang]`, in the order of `Motion::dot` (linear half, then
/// angular half), so `H_m` here is the CRBA's to the bit.
#[inline(always)]
fn dot6(a: &[f64], b: &[f64]) -> f64 {
    dot3(&a[..3], &b[..3]) + dot3(&a[3..6], &b[3..6])
}

/// The momentum's joint derivative at held velocities, after `velocity_pass` and `crba_base`:
/// the composite momenta `h^C_k = Σ_{i ⪰ k} I_i v_i`, `u_j = v_λ(j) × S_j` and
/// `M^q_j = ∂(Σ_i I_i v_i)/∂q_j = S_j ×* h^C_j + I^C_j u_j` (base coordinates).
fn momentum_terms(data: &mut Data) {
    let d = &mut data.der;
    for i in 0..data.nb {
        d.hc[i] = data.b_i[i].mul(&data.b_v[i]);
    }
    momentum_composites(data, true);
}

/// The rest of [`momentum_terms`] once `der.hc` holds the body momenta `I_i v_i`: their
/// composites, `u_j` and (with `want_mq`) `M^q_j`.
fn momentum_composites(data: &mut Data, want_mq: bool) {
    let nb = data.nb;
    let d = &mut data.der;
    for i in (1..nb).rev() {
        let p = data.consts[i].parent;
        let h = d.hc[i];
        d.hc[p] += h;
    }
    for j in 1..nb {
        let p = data.consts[j].parent;
        let s = data.b_s[j];
        let u = data.b_v[p].cross_motion(&s);
        d.u[j] = u;
        if want_mq {
            d.mq[j] = s.cross_force(&d.hc[j]) + data.b_ic[j].mul(&u);
        }
    }
}

/// `V_q = ∂v_0/∂q = −I^C_0⁻¹ M^q` (the zero-momentum base twist's joint derivative, base
/// coordinates, into `der.vq`) and its Σ_I form `dbase_twist_dq = R̄ V_q`, after
/// [`momentum_terms`] at zero momentum.
fn twist_dq(data: &mut Data, base_pose: &Transform) -> Result<(), DynamicsError> {
    let solver = ic0(data)?;
    let d = &mut data.der;
    let cols =
        d.vq.as_mut_slice()
            .chunks_exact_mut(6)
            .zip(data.deriv.dbase_twist_dq.as_mut_slice().chunks_exact_mut(6));
    for ((vc, wc), mq) in cols.zip(&d.mq[1..]) {
        let (l, a) = solver.solve(&mq.lin, &mq.ang);
        let (l, a) = (-l, -a);
        vc[..3].copy_from_slice(l.as_slice());
        vc[3..].copy_from_slice(a.as_slice());
        wc[..3].copy_from_slice((base_pose.rot * l).as_slice());
        wc[3..].copy_from_slice((base_pose.rot * a).as_slice());
    }
    Ok(())
}

/// The zero-momentum base twist `ẋ_b = J_bm(q) q̇` (paper eq. 4; `data.ff.base_twist`, with
/// `data.ff.j_bm` its `q̇`-derivative) and its joint derivative
/// `data.deriv.dbase_twist_dq = ∂(J_bm q̇)/∂q` (6×n, Σ_I, at a fixed base attitude):
/// `∂ẋ_b/∂q = −R̄ I^C_0⁻¹ (S_j ×* h^C_j + I^C_j u_j)_j`, differentiating zero momentum
/// `Σ_i I_i v_i = 0` (docs/theory.md). Cheaper than [`reduced_inverse_derivatives`] when only
/// the base motion is wanted (a joint path's base attitude, [`crate::PathSensitivity`]).
pub fn zero_momentum_twist_derivatives(
    model: &Model,
    data: &mut Data,
    base_pose: &Transform,
    q: &[f64],
    qd: &[f64],
) -> Result<(), DynamicsError> {
    check_state(model, data, base_pose, q, qd)?;
    zero_momentum_twist_derivatives_unchecked(data, base_pose, q, qd)
}

pub(crate) fn zero_momentum_twist_derivatives_unchecked(
    data: &mut Data,
    base_pose: &Transform,
    q: &[f64],
    qd: &[f64],
) -> Result<(), DynamicsError> {
    let v0 = ff_reduced(data, base_pose, q, qd)?;
    data.ff.base_twist = Motion {
        lin: base_pose.rot * v0.lin,
        ang: base_pose.rot * v0.ang,
    };
    momentum_terms(data);
    twist_dq(data, base_pose)
}

/// Writes the 6-vector `f`, rotated by `r` in both halves, into the first six entries of `col`.
#[inline]
fn put_rotated(col: &mut [f64], r: &Mat3, f: &Force) {
    let (l, a) = (r * f.lin, r * f.ang);
    col[..3].copy_from_slice(l.as_slice());
    col[3..6].copy_from_slice(a.as_slice());
}

/// The inverse dynamics `[F_b; τ] = rnea(base_pose, q, ẋ_b, q̇, ẍ_b, q̈)` of [`crate::rnea`] and
/// its analytical derivatives (module documentation; docs/theory.md): fills `data.base_wrench`,
/// `data.tau` and, in [`Data::deriv`], `drnea_dq`, `drnea_dv` and `mass` (= `H`, paper eq. 1,
/// the derivative with respect to `[ẍ_b; q̈]`). Base columns: the left tangent `[δp; δθ]` of the
/// base pose in Σ_I and the base twist `[v_o; ω]` in Σ_I (docs/conventions.md, "Derivatives").
///
/// The base enters the base-coordinate recursion through `v_0 = R̄ᵀ ẋ_b` and
/// `a_0 = [Rᵀ(a_o + v_o × ω); Rᵀ ω̇]`, so its columns are `∂/∂v_0 = [E^C; S_kᵀE^C_k]`,
/// `∂/∂a_0 = [I^C_0; S_kᵀ I^C_k]` chained with `∂v_0/∂ẋ_b = R̄ᵀ`,
/// `∂a_0/∂ẋ_b = [Rᵀ[−[ω]×, [v_o]×]; 0]`, `∂v_0/∂δθ = [Rᵀ[v_o]×; Rᵀ[ω]×]`,
/// `∂a_0/∂δθ = [Rᵀ[a_o + v_o × ω]×; Rᵀ[ω̇]×]`, and the base wrench rows rotate back,
/// `∂F_b/∂δθ` gaining `−[[F_b,lin]×; [F_b,ang]×]`.
#[allow(clippy::too_many_arguments)]
pub fn rnea_derivatives(
    model: &Model,
    data: &mut Data,
    base_pose: &Transform,
    q: &[f64],
    base_twist: &Motion,
    qd: &[f64],
    base_acc: &Motion,
    qdd: &[f64],
) -> Result<(), DynamicsError> {
    let n = check_state(model, data, base_pose, q, qd)?;
    check_vec("qdd", qdd, n)?;
    check_finite6("base_twist", &base_twist.lin, &base_twist.ang)?;
    check_finite6("base_acc", &base_acc.lin, &base_acc.ang)?;
    rnea_derivatives_unchecked(data, base_pose, q, base_twist, qd, base_acc, qdd, false);
    Ok(())
}

/// `prepared`: the placements, axes, inertias, velocities and the CRBA (`b_ic`, `b_hbm`,
/// `ff.h_m`) of this state are already in `data` (as [`aba_derivatives`] leaves them at the same
/// `(base_pose, q, ẋ_b, q̇)`).
#[allow(clippy::too_many_arguments)]
fn rnea_derivatives_unchecked(
    data: &mut Data,
    base_pose: &Transform,
    q: &[f64],
    base_twist: &Motion,
    qd: &[f64],
    base_acc: &Motion,
    qdd: &[f64],
    prepared: bool,
) {
    let n = data.nb - 1;
    let v0 = to_base(base_pose, base_twist);
    if !prepared {
        data.base_pose = *base_pose;
        base_pass(data, q);
        inertia_pass(data);
        velocity_pass(data, &v0, qd);
    }
    let a0 = base_spatial_acc(base_pose, &v0, base_acc);
    let mut tau = std::mem::take(&mut data.tau);
    rnea_base(data, &a0, qd, Some(qdd), tau.as_mut_slice());
    data.tau = tau;
    data.base_wrench = wrench_to_world(base_pose, &data.b_f[0]);
    if !prepared {
        // composite inertias (the CRBA's, whose H_bm and H_m columns the core fills on the way)
        data.b_ic.copy_from_slice(&data.b_i);
        for i in (1..data.nb).rev() {
            let p = data.consts[i].parent;
            let ci = data.b_ic[i];
            data.b_ic[p].add_assign(&ci);
        }
    }
    held_base_core(data, !prepared, false);
    crba_outputs(data);

    let r = base_pose.rot;
    let rt = r.transpose();
    let (vo, w) = (base_twist.lin, base_twist.ang);
    let (ao, wd) = (base_acc.lin, base_acc.ang);
    // ∂v0/∂ẋ_b = R̄ᵀ, ∂a0/∂ẋ_b = [Rᵀ[−[ω]×, [v_o]×]; 0]; ∂v0/∂δθ, ∂a0/∂δθ (6×3 each).
    // (the v_o inputs, ∂v0/∂v_o = Rᵀ with ∂a0/∂v_o = −Rᵀ[ω]×, give zero columns: below)
    let da_lin_dw = rt * skew(&vo);
    let dv_dth = (rt * skew(&vo), rt * skew(&w));
    let da_dth = (rt * skew(&(ao + vo.cross(&w))), rt * skew(&wd));
    // Column c of ∂v0/∂x and ∂a0/∂x for the base velocity inputs ω (c = 3..6) and the three δθ
    // inputs (c = 6..9).
    let base_cols = |c: usize| -> (Motion, Motion) {
        let col3 = |m: &Mat3, k: usize| Vec3::new(m[(0, k)], m[(1, k)], m[(2, k)]);
        match c {
            3..=5 => (
                Motion {
                    lin: Vec3::zeros(),
                    ang: col3(&rt, c - 3),
                },
                Motion {
                    lin: col3(&da_lin_dw, c - 3),
                    ang: Vec3::zeros(),
                },
            ),
            _ => {
                let k = c - 6;
                (
                    Motion {
                        lin: col3(&dv_dth.0, k),
                        ang: col3(&dv_dth.1, k),
                    },
                    Motion {
                        lin: col3(&da_dth.0, k),
                        ang: col3(&da_dth.1, k),
                    },
                )
            }
        }
    };
    let fb = data.base_wrench;
    let d = &data.der;
    let out = &mut data.deriv;
    // Flat column-major slices, column c of a (6+n)×(6+n) matrix at c·(6+n).
    let nn = 6 + n;
    let (dq_out, dv_out) = (out.drnea_dq.as_mut_slice(), out.drnea_dv.as_mut_slice());
    // Base input columns: 3..6 velocity (into drnea_dv), 6..9 attitude (into drnea_dq 3..6).
    // The v_o columns 0..3 are zero: the chain of ∂a_0/∂v_o = −Rᵀ[ω]× with the base term
    // v_0 × δv_0 below cancels, and nothing else depends on v_o (Galilean invariance).
    dv_out[..3 * nn].fill(0.0);
    for c in 3..9 {
        let (dv0, da0) = base_cols(c);
        // The base has no `v × S q̇` term of its own, so a change `δv_0` moves every body's
        // acceleration by `δv_0 × (v_i − v_0)`, not by `−v_i × δv_0` as `E^C` assumes:
        // the difference `v_0 × δv_0` acts as a base acceleration.
        let da0 = da0 + v0.cross_motion(&dv0);
        let f0 = e_mul(&d.e22[0], &d.hc[0].lin, &dv0) + data.b_ic[0].mul(&da0);
        let col = if c < 6 {
            &mut dv_out[c * nn..(c + 1) * nn]
        } else {
            &mut dq_out[(c - 3) * nn..(c - 2) * nn]
        };
        put_rotated(col, &r, &f0);
        // E^Cᵀ_k S_k has no linear part (e_tr_mul)
        for ((o, q), p) in col[6..].iter_mut().zip(&d.qk[1..]).zip(&d.pk[1..]) {
            *o = q.ang.dot(&dv0.ang) + p.dot(&da0);
        }
    }
    // −[F_b]× of the rotated output, per half.
    let (fl, fa) = (skew(&fb.lin), skew(&fb.ang));
    for b in 0..3 {
        let col = &mut dq_out[(3 + b) * nn..(4 + b) * nn];
        for a in 0..3 {
            col[a] -= fl[(a, b)];
            col[3 + a] -= fa[(a, b)];
        }
    }
    dq_out[..3 * nn].fill(0.0);
    // Joint columns: the base rows rotated, the joint rows the held-base n×n blocks.
    let (dq_held, dv_held) = (d.dq.as_slice(), d.dv.as_slice());
    for j in 1..=n {
        let (cq, cv) = (
            &mut dq_out[(5 + j) * nn..(6 + j) * nn],
            &mut dv_out[(5 + j) * nn..(6 + j) * nn],
        );
        put_rotated(cq, &r, &d.aq[j]);
        put_rotated(cv, &r, &d.av[j]);
        cq[6..].copy_from_slice(&dq_held[(j - 1) * n..j * n]);
        cv[6..].copy_from_slice(&dv_held[(j - 1) * n..j * n]);
    }
    // ∂/∂[ẍ_b; q̈] = H.
    let ff = &data.ff;
    let (hbm, hm) = (ff.h_bm.as_slice(), ff.h_m.as_slice());
    let mass = out.mass.as_mut_slice();
    for c in 0..6 {
        let col = &mut mass[c * nn..(c + 1) * nn];
        col[..6].copy_from_slice(ff.h_b.column(c).as_slice());
        for (o, bm) in col[6..].iter_mut().zip(hbm.chunks_exact(6)) {
            *o = bm[c];
        }
    }
    for j in 0..n {
        let col = &mut mass[(6 + j) * nn..(7 + j) * nn];
        col[..6].copy_from_slice(&hbm[6 * j..6 * j + 6]);
        col[6..].copy_from_slice(&hm[j * n..(j + 1) * n]);
    }
}

/// The forward dynamics `[ẍ_b; q̈]` of [`crate::aba`] (in `data.base_acc`, `data.qdd`) and its
/// analytical derivatives in [`Data::deriv`]: `daba_dq = −H⁻¹ ∂[F_b; τ]/∂[δp; δθ; q]`,
/// `daba_dv = −H⁻¹ ∂[F_b; τ]/∂[ẋ_b; q̇]` (the RNEA derivatives of [`rnea_derivatives`] at the
/// computed accelerations, which it also leaves in `drnea_dq`, `drnea_dv`, `mass`) and
/// `daba_dtau = H⁻¹` (differentiating `rnea(q, v, aba(q, v, τ)) = τ`; the approach of
/// Carpentier & Mansard 2018, §IV). `H⁻¹` comes by blocks through `H*` (paper eq. 5), and with it
/// the accelerations: the same solution of paper eq. 1 as the ABA's (up to rounding), as
/// `x = H⁻¹ r`, `r = [F_b; τ] − [c_b; c_m]` with the bias of one RNEA pass at zero acceleration,
/// refined once (`x += H⁻¹ (r − H x)`, `H` by the CRBA's blocks), in base coordinates.
#[allow(clippy::too_many_arguments)]
pub fn aba_derivatives(
    model: &Model,
    data: &mut Data,
    base_pose: &Transform,
    q: &[f64],
    base_twist: &Motion,
    qd: &[f64],
    tau: &[f64],
    base_wrench: &Force,
) -> Result<(), DynamicsError> {
    let n = check_state(model, data, base_pose, q, qd)?;
    check_vec("tau", tau, n)?;
    check_finite6("base_twist", &base_twist.lin, &base_twist.ang)?;
    check_finite6("base_wrench", &base_wrench.lin, &base_wrench.ang)?;
    data.base_pose = *base_pose;
    base_pass(data, q);
    inertia_pass(data);
    let v0 = to_base(base_pose, base_twist);
    velocity_pass(data, &v0, qd);
    crba_base(data);
    let tl = mass_inverse(data, base_pose)?;
    // the bias [c_0; c_m] at zero (spatial, base-coordinate) base acceleration and q̈ = 0
    let mut qdd = std::mem::take(&mut data.qdd);
    rnea_base(data, &Motion::zero(), qd, None, qdd.as_mut_slice());
    // r = [F_0 − c_0; τ − c_m], F_0 the base wrench in base axes; then [a_0; q̈] = H⁻¹ r by
    // blocks: q̈ = H*⁻¹ r_m + Kᵀ r_b, a_0 = T r_b + K r_m (K = J_bm H*⁻¹, T the top-left block)
    let c0 = data.b_f[0];
    let rb = [
        base_pose.rot.tr_mul(&base_wrench.lin) - c0.lin,
        base_pose.rot.tr_mul(&base_wrench.ang) - c0.ang,
    ];
    let mut rb = [rb[0][0], rb[0][1], rb[0][2], rb[1][0], rb[1][1], rb[1][2]];
    let rm = &mut data.der.rm;
    for ((r, t), c) in rm.iter_mut().zip(tau).zip(qdd.iter()) {
        *r = t - c;
    }
    qdd.fill(0.0);
    let mut a0 = [0.0f64; 6];
    let d = &mut data.der;
    let (k6, hsinv) = (d.k6.as_slice(), d.hsinv.as_slice());
    let blocks = (&tl, k6, hsinv);
    block_solve_add(blocks, &rb, &d.rm, &mut a0, qdd.as_mut_slice());
    // One step of iterative refinement, the residual r − H x by the CRBA's blocks (base
    // coordinates): the explicit H⁻¹ alone loses an order of magnitude against the ABA on
    // ill-conditioned systems (ffsm7 with its payload), the refined solution does not.
    let (hbm, hm) = (data.b_hbm.as_slice(), data.ff.h_m.as_slice());
    let ha = data.b_ic[0].mul(&Motion {
        lin: Vec3::new(a0[0], a0[1], a0[2]),
        ang: Vec3::new(a0[3], a0[4], a0[5]),
    });
    let mut hx = [
        ha.lin[0], ha.lin[1], ha.lin[2], ha.ang[0], ha.ang[1], ha.ang[2],
    ];
    for ((r, hc), x) in d.rm.iter_mut().zip(hbm.chunks_exact(6)).zip(qdd.iter()) {
        *r -= dot6(hc, &a0);
        for k in 0..6 {
            hx[k] += hc[k] * x;
        }
    }
    // H_m q̈ by columns (contiguous axpys)
    for (mc, x) in hm.chunks_exact(n).zip(qdd.iter()) {
        for (r, h) in d.rm.iter_mut().zip(mc) {
            *r -= h * x;
        }
    }
    for (r, h) in rb.iter_mut().zip(hx) {
        *r -= h;
    }
    block_solve_add(blocks, &rb, &d.rm, &mut a0, qdd.as_mut_slice());
    let a0 = Motion {
        lin: Vec3::new(a0[0], a0[1], a0[2]),
        ang: Vec3::new(a0[3], a0[4], a0[5]),
    };
    data.base_acc = base_classical_acc(base_pose, &v0, &a0);
    let acc = data.base_acc;
    rnea_derivatives_unchecked(
        data,
        base_pose,
        q,
        base_twist,
        qd,
        &acc,
        qdd.as_slice(),
        true,
    );
    data.qdd = qdd;
    let out = &mut data.deriv;
    neg_mul_into(&out.daba_dtau, &out.drnea_dq, &mut out.daba_dq, 3);
    neg_mul_into(&out.daba_dtau, &out.drnea_dv, &mut out.daba_dv, 3);
    Ok(())
}

/// `[a_0; q̈] += H⁻¹ [r_b; r_m]` by the blocks of [`mass_inverse`] (base coordinates):
/// `q̈ += H*⁻¹ r_m + Kᵀ r_b`, `a_0 += T r_b + K r_m` with `K = J_bm H*⁻¹` and `T` the top-left block.
fn block_solve_add(
    (tl, k6, hsinv): (&nalgebra::Matrix6<f64>, &[f64], &[f64]),
    rb: &[f64; 6],
    rm: &[f64],
    a0: &mut [f64; 6],
    qdd: &mut [f64],
) {
    let n = rm.len();
    for c in 0..6 {
        for r in 0..6 {
            a0[r] += tl[(r, c)] * rb[c];
        }
    }
    let qdd = &mut qdd[..n];
    for ((o, kc), x) in qdd.iter_mut().zip(k6.chunks_exact(6)).zip(rm) {
        *o += dot6(kc, rb);
        for r in 0..6 {
            a0[r] += kc[r] * x;
        }
    }
    // H*⁻¹ r_m by columns (contiguous axpys)
    for (sc, x) in hsinv.chunks_exact(n).zip(rm) {
        for (o, s) in qdd.iter_mut().zip(sc) {
            *o += s * x;
        }
    }
}

/// `H⁻¹` into `deriv.daba_dtau` by the floating base's block structure, after `crba_base`: with
/// `J = J_bm = −H_b⁻¹ H_bm` and `H* = H_m + H_bmᵀ J` (paper eq. 4-5),
/// `H⁻¹ = [[H_b⁻¹ + J H*⁻¹ Jᵀ, J H*⁻¹], [H*⁻¹ Jᵀ, H*⁻¹]]`, formed in base coordinates (`H_b⁻¹`
/// by the inertia's centre-of-mass solve, `H*⁻¹` by an n×n Cholesky factorization) and rotated to
/// Σ_I by `diag(R̄, 1)`: a third of the work of factorizing the (6+n)×(6+n) `H`. Leaves
/// `H*⁻¹` in `der.hsinv` and `K = J H*⁻¹` in `der.k6` and returns the top-left block
/// `T = H_b⁻¹ + K Jᵀ`, all in base coordinates (for the accelerations of [`aba_derivatives`]).
fn mass_inverse(
    data: &mut Data,
    base_pose: &Transform,
) -> Result<nalgebra::Matrix6<f64>, DynamicsError> {
    crate::linalg::wide(MassInverse { data, base_pose })
}

/// [`mass_inverse`] as a [`crate::linalg::Wide`] operation.
struct MassInverse<'a> {
    data: &'a mut Data,
    base_pose: &'a Transform,
}

impl crate::linalg::Wide for MassInverse<'_> {
    type Output = Result<nalgebra::Matrix6<f64>, DynamicsError>;

    #[inline(always)]
    fn run(self) -> Self::Output {
        mass_inverse_body(self.data, self.base_pose)
    }
}

/// The body of [`mass_inverse`], run through `linalg::wide` (AVX2 + FMA where available, the
/// same results). The timings first given here (`aba_derivatives` on the random chains of
/// n = 2 / 12 / 30: 2123 / 8312 / 29151 ns before, 1998 / 8154 / 28760 ns after) measured a
/// `wide` whose closure was not inlined, so this body still ran baseline code; with the trait
/// form it does run in the AVX2 context (with the blocked Cholesky, `aba_derivatives` on
/// ffsm7 5.28 → 4.9 µs, n = 30 31.7 → 30.0 µs, fastest of 30 batches, 2026-12-18).
#[inline(always)]
fn mass_inverse_body(
    data: &mut Data,
    base_pose: &Transform,
) -> Result<nalgebra::Matrix6<f64>, DynamicsError> {
    let n = data.nb - 1;
    jbm_base(data)?;
    let solver = ic0(data)?;
    let d = &mut data.der;
    // flat column-major slices (6×n: entry (k, c) at 6c + k; n×n: (r, c) at nc + r)
    let (p, j) = (data.b_hbm.as_slice(), data.b_jbm.as_slice());
    let (hm, hs) = (data.ff.h_m.as_slice(), d.hs.as_mut_slice());
    for (c, jc) in j.chunks_exact(6).enumerate() {
        for (r, pr) in p.chunks_exact(6).enumerate().take(c + 1) {
            let mut v = hm[c * n + r];
            for k in 0..6 {
                v += pr[k] * jc[k];
            }
            hs[c * n + r] = v;
            hs[r * n + c] = v;
        }
    }
    if !cholesky_into(&d.hs, &mut d.ls) {
        return Err(DynamicsError::NotPositiveDefinite {
            what: "H* (generalized inertia, paper eq. 5)",
            body: 0,
        });
    }
    spd_inverse_into(&d.ls, &mut d.hs, &mut d.hsinv);
    // K = J H*⁻¹ (6×n, base coordinates): column c = Σ_k J[:, k] H*⁻¹[k, c]
    let k6 = d.k6.as_mut_slice();
    for (kc, sc) in k6
        .chunks_exact_mut(6)
        .zip(d.hsinv.as_slice().chunks_exact(n))
    {
        let mut acc = [0.0f64; 6];
        for (jk, s) in j.chunks_exact(6).zip(sc) {
            for r in 0..6 {
                acc[r] += jk[r] * s;
            }
        }
        kc.copy_from_slice(&acc);
    }
    // top-left H_b⁻¹ + K Jᵀ (base coordinates)
    let mut tl = nalgebra::Matrix6::<f64>::zeros();
    for c in 0..6 {
        let mut e = [0.0; 6];
        e[c] = 1.0;
        let (l, a) = solver.solve(&Vec3::new(e[0], e[1], e[2]), &Vec3::new(e[3], e[4], e[5]));
        let mut col = [l[0], l[1], l[2], a[0], a[1], a[2]];
        for (kk, jk) in k6.chunks_exact(6).zip(j.chunks_exact(6)) {
            for r in 0..6 {
                col[r] += kk[r] * jk[c];
            }
        }
        tl.column_mut(c).copy_from_slice(&col);
    }
    let rm = base_pose.rot;
    // R̄ T R̄ᵀ block by block (R̄ = diag(R, R): four 3×3 congruences, half the products)
    let mut tlw = nalgebra::Matrix6::<f64>::zeros();
    let rmt = rm.transpose();
    for (r0, c0) in [(0, 0), (0, 3), (3, 0), (3, 3)] {
        let b: Mat3 = tl.fixed_view::<3, 3>(r0, c0).into_owned();
        tlw.fixed_view_mut::<3, 3>(r0, c0)
            .copy_from(&(rm * b * rmt));
    }
    let nn = 6 + n;
    let out = data.deriv.daba_dtau.as_mut_slice();
    for c in 0..6 {
        out[c * nn..c * nn + 6].copy_from_slice(tlw.column(c).as_slice());
    }
    let (top, bottom) = out.split_at_mut(6 * nn);
    for ((kc, oc), sc) in
        d.k6.as_slice()
            .chunks_exact(6)
            .zip(bottom.chunks_exact_mut(nn))
            .zip(d.hsinv.as_slice().chunks_exact(n))
    {
        let (l, a) = (
            rm * Vec3::new(kc[0], kc[1], kc[2]),
            rm * Vec3::new(kc[3], kc[4], kc[5]),
        );
        oc[..3].copy_from_slice(l.as_slice());
        oc[3..6].copy_from_slice(a.as_slice());
        oc[6..].copy_from_slice(sc);
    }
    // the symmetric lower-left block: row 6 + c, columns 0..6
    for (r, col) in top.chunks_exact_mut(nn).enumerate() {
        for (c, oc) in bottom.chunks_exact(nn).enumerate() {
            col[6 + c] = oc[r];
        }
    }
    Ok(tl)
}

/// The reduced part after `ff_reduced` (kinematics, CRBA, `J_bm`, zero-momentum velocities and
/// `H*` of the state): runs the RNEA at `q̈` with the base acceleration of zero base wrench
/// (`a_0 = −I^C_0⁻¹ F_0(a_0 = 0)`), leaving `τ*` in `data.tau`, and the derivatives
/// `dtau_star_dq`, `dtau_star_dqd`, `dbase_twist_dq`.
fn reduced_core(
    data: &mut Data,
    base_pose: &Transform,
    qd: &[f64],
    qdd: &[f64],
) -> Result<(), DynamicsError> {
    let solver = ic0(data)?;
    let mut tau = std::mem::take(&mut data.tau);
    rnea_base(data, &Motion::zero(), qd, Some(qdd), tau.as_mut_slice());
    let f0 = data.b_f[0];
    let (al, aa) = solver.solve(&f0.lin, &f0.ang);
    let a0 = Motion { lin: -al, ang: -aa };
    rnea_base(data, &a0, qd, Some(qdd), tau.as_mut_slice());
    data.tau = tau;
    reduced_assemble(data, base_pose)
}

/// The reduced derivatives from the RNEA state of the zero-wrench motion (`b_a`, `b_f` of
/// `rnea_base` at `v_0 = J_bm q̇` and the zero-wrench `a_0`): the held-base core, `V_q`, and
/// `dτ*/dx` for `x = q, q̇`.
fn reduced_assemble(data: &mut Data, base_pose: &Transform) -> Result<(), DynamicsError> {
    let n = data.nb - 1;
    held_base_core(data, false, true);
    twist_dq(data, base_pose)?;
    let d = &mut data.der;
    // dτ*/dx = [∂τ/∂x + Qᵀ V_x] + J_bmᵀ [∂F_0/∂x + E^C_0 V_x], x = q (V_q) or q̇ (V = J_bm).
    // (The base term I^C_k crm(v_0) V_x of rnea_derivatives acts as a base acceleration, which
    // the zero-wrench elimination absorbs: Pᵀ + J_bmᵀ I^C_0 = 0.)
    let out = &mut data.deriv;
    let jbm = data.b_jbm.as_slice();
    let motion6 = |c: &[f64]| Motion {
        lin: Vec3::new(c[0], c[1], c[2]),
        ang: Vec3::new(c[3], c[4], c[5]),
    };
    let (e22_0, pl0) = (&d.e22[0], &d.hc[0].lin);
    for (x, held, dst, fxs) in [
        (
            d.vq.as_slice(),
            d.dq.as_slice(),
            &mut out.dtau_star_dq,
            &d.aq,
        ),
        (jbm, d.dv.as_slice(), &mut out.dtau_star_dqd, &d.av),
    ] {
        let dst = dst.as_mut_slice();
        for (j, ((xc, hc), oc)) in x
            .chunks_exact(6)
            .zip(held.chunks_exact(n))
            .zip(dst.chunks_exact_mut(n))
            .enumerate()
        {
            let vx = motion6(xc);
            let fb = fxs[j + 1] + e_mul(e22_0, pl0, &vx);
            // E^Cᵀ_k S_k has no linear part (e_tr_mul)
            for (((o, h), q), jk) in oc
                .iter_mut()
                .zip(hc)
                .zip(&d.qk[1..])
                .zip(jbm.chunks_exact(6))
            {
                *o = h + q.ang.dot(&vx.ang) + motion6(jk).dot(&fb);
            }
        }
    }
    Ok(())
}

/// The reduced inverse dynamics `τ* = H*(q) q̈ + c*(q, q̇)` of paper eq. 5 (in `data.tau`; the
/// base twist is `J_bm q̇`, the base wrench zero) and its derivatives `dtau_star_dq`,
/// `dtau_star_dqd` (`∂τ*/∂q̈ = H*`, in `data.ff.h_star`) and `dbase_twist_dq = ∂(J_bm q̇)/∂q`,
/// in [`Data::deriv`]. With the held-base derivatives of the module documentation and the base
/// eliminated (`v_0 = J_bm q̇` from zero momentum, `a_0` from zero base wrench):
/// `dτ*/dx = ∂τ/∂x + Qᵀ V_x + J_bmᵀ (∂F_0/∂x + E^C_0 V_x)`, `V_q̇ = J_bm`,
/// `V_q = −I^C_0⁻¹ (S_j ×* h^C_j + I^C_j u_j)_j` (base coordinates; docs/theory.md). The base
/// pose enters only the Σ_I axes of `dbase_twist_dq`.
pub fn reduced_inverse_derivatives(
    model: &Model,
    data: &mut Data,
    base_pose: &Transform,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
) -> Result<(), DynamicsError> {
    let n = check_state(model, data, base_pose, q, qd)?;
    check_vec("qdd", qdd, n)?;
    ff_reduced(data, base_pose, q, qd)?;
    reduced_core(data, base_pose, qd, qdd)
}

/// The reduced forward dynamics `q̈* = H*⁻¹(τ − c*)` of paper eq. 5-6 (in `data.qdd`, as
/// [`crate::reduced_forward_dynamics`] computes it) and its derivatives in [`Data::deriv`]:
/// `dqdd_star_dq = −H*⁻¹ ∂τ*/∂q`, `dqdd_star_dqd = −H*⁻¹ ∂τ*/∂q̇` (at `q̈ = q̈*`),
/// `dqdd_star_dtau = H*⁻¹`, with `dtau_star_dq`, `dtau_star_dqd` and `dbase_twist_dq` of
/// [`reduced_inverse_derivatives`] at the same state. Of `data.ff` it fills what the reduced
/// model uses (`H_m`, `J_bm`, `H*`, `c_m`, `c*`, `c_b`, the base twist), not the rest of
/// [`crate::reduced_forward_dynamics`]'s (`H_b`, `H_bm`, momentum, energy, centre of mass).
pub fn reduced_forward_derivatives(
    model: &Model,
    data: &mut Data,
    base_pose: &Transform,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
) -> Result<(), DynamicsError> {
    let n = check_state(model, data, base_pose, q, qd)?;
    check_vec("tau", tau, n)?;
    reduced_forward_derivatives_unchecked(data, base_pose, q, qd, tau)
}

/// [`reduced_forward_derivatives`] without the argument checks (the simulator checks once).
pub(crate) fn reduced_forward_derivatives_unchecked(
    data: &mut Data,
    base_pose: &Transform,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
) -> Result<(), DynamicsError> {
    // q̈* exactly as the reduced simulator computes it (the same bits), leaving the bias c_b of
    // ff_core (at the base acceleration a_c of zero classical ẍ_b, q̈ = 0) in b_f[0]; without
    // the Σ_I extras the derivatives do not use
    reduced_unchecked_with(data, base_pose, q, qd, tau, false)?;
    let solver = ic0(data)?;
    // F_0 is affine in a_0 and q̈: F_0 = c_b + P q̈ + I^C_0 (a_0 − a_c), so the base acceleration
    // of zero base wrench at q̈* needs no further pass
    let v0 = data.b_v[0];
    let ac = base_spatial_acc(base_pose, &v0, &Motion::zero());
    let cb = data.b_f[0];
    let pq = crate::free_floating::mul6(&data.b_hbm, data.qdd.as_slice());
    let (al, aa) = solver.solve(&(cb.lin + pq.lin), &(cb.ang + pq.ang));
    let a0 = Motion {
        lin: ac.lin - al,
        ang: ac.ang - aa,
    };
    let qdd = std::mem::take(&mut data.qdd);
    let mut t = std::mem::take(&mut data.tau);
    rnea_base(data, &a0, qd, Some(qdd.as_slice()), t.as_mut_slice());
    data.qdd = qdd;
    data.tau = t;
    reduced_assemble(data, base_pose)?;
    let out = &mut data.deriv;
    spd_inverse_into(&data.red_l, &mut data.der.hs, &mut out.dqdd_star_dtau);
    neg_mul_into(
        &out.dqdd_star_dtau,
        &out.dtau_star_dq,
        &mut out.dqdd_star_dq,
        0,
    );
    neg_mul_into(
        &out.dqdd_star_dtau,
        &out.dtau_star_dqd,
        &mut out.dqdd_star_dqd,
        0,
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A serial chain of `n` revolute joints with tilted axes and offset centres of mass.
    fn chain_urdf(n: usize) -> String {
        let mut s = String::from(
            r#"<robot name="c"><link name="l0"><inertial><origin xyz="0.1 0 0"/><mass value="50"/><inertia ixx="9" iyy="8" izz="7" ixy="0.1" ixz="0" iyz="0.2"/></inertial></link>"#,
        );
        for i in 1..=n {
            let f = i as f64;
            s += &format!(
                r#"<link name="l{i}"><inertial><origin xyz="{} 0.02 0.1"/><mass value="{}"/><inertia ixx="0.3" iyy="0.2" izz="0.25" ixy="0.01" ixz="0.02" iyz="0"/></inertial></link><joint name="j{i}" type="revolute"><parent link="l{}"/><child link="l{i}"/><origin xyz="0.05 0.01 0.3" rpy="{} 0.2 -0.1"/><axis xyz="{} 0.6 0.8"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>"#,
                0.03 * f,
                2.0 + 0.1 * f,
                i - 1,
                0.1 * f,
                0.1 * (f % 3.0)
            );
        }
        s + "</robot>"
    }

    /// [`chain_pairs`] (a serial chain from [`CHAIN_PAIRS_MIN`] joints on) gives the RNEA and
    /// ABA derivatives of the entry-by-entry pair loop to the bit (the model's serial-chain flag
    /// cleared, so the general loop runs).
    #[test]
    fn chain_pairs_match_the_entry_by_entry_loop_bitwise() {
        let n = CHAIN_PAIRS_MIN + 3;
        let m = match Model::from_urdf_str(&chain_urdf(n), "chain") {
            Ok(m) => m,
            Err(e) => panic!("chain URDF: {e}"),
        };
        let q: Vec<f64> = (0..n).map(|i| 0.3 + 0.7 * i as f64).collect();
        let qd: Vec<f64> = (0..n).map(|i| 0.2 - 0.03 * i as f64).collect();
        let qdd: Vec<f64> = (0..n).map(|i| -0.1 + 0.02 * i as f64).collect();
        let pose = Transform::identity();
        let tw = Motion::new(Vec3::new(0.1, -0.2, 0.05), Vec3::new(0.02, 0.01, -0.03));
        let acc = Motion::new(Vec3::new(0.01, 0.0, -0.02), Vec3::new(0.0, 0.03, 0.01));
        let wrench = Force::zero();
        let outs = |chain: bool| {
            let mut d = Data::new(&m);
            assert!(d.chain);
            d.chain = chain;
            if let Err(e) = rnea_derivatives(&m, &mut d, &pose, &q, &tw, &qd, &acc, &qdd) {
                panic!("rnea_derivatives: {e}");
            }
            let r = d.deriv.clone();
            if let Err(e) = aba_derivatives(&m, &mut d, &pose, &q, &tw, &qd, &qdd, &wrench) {
                panic!("aba_derivatives: {e}");
            }
            (r, d.deriv.clone())
        };
        let (a, b) = (outs(true), outs(false));
        for (x, y) in [(&a.0, &b.0), (&a.1, &b.1)] {
            assert_eq!(x.drnea_dq, y.drnea_dq);
            assert_eq!(x.drnea_dv, y.drnea_dv);
            assert_eq!(x.mass, y.mass);
        }
        assert_eq!(a.1.daba_dq, b.1.daba_dq);
        assert_eq!(a.1.daba_dv, b.1.daba_dv);
    }
}
