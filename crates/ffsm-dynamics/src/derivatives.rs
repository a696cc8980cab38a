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

use crate::crba::crba_outputs;
use crate::free_floating::{ff_reduced, jbm_base, reduced_unchecked};
use crate::kinematics::{
    base_pass, check_finite6, check_state, check_vec, inertia_pass, to_base, velocity_pass,
};
use crate::linalg::{cholesky_into, cholesky_solve_columns, neg_mul_into};
use crate::rnea::{base_spatial_acc, rnea_base, wrench_to_world};
use crate::{Data, DynamicsError, Model, aba::aba_unchecked};
use ffsm_spatial::{Force, Mat3, Motion, Transform, Vec3, skew};
use nalgebra::DMatrix;

/// The angular block of `E_i = crf(v)·I − I·crm(v) + H̄(I v)` for one body (base coordinates,
/// `I = [[m, −[h]×], [[h]×, I_o]]`, `v = [v_l; ω]`, momentum `p = I v`). Written out blockwise,
/// `E_i = [[0, −2[p_l]×], [0, E22]]` with
/// `E22 = −([v_l]×[h]× + [h]×[v_l]×) + [ω]×I_o − I_o[ω]× − [p_a]×`
/// (`[v]×[h]× + [h]×[v]× = h v_lᵀ + v_l hᵀ − 2(v_l·h)·1`): `E_i x` depends on the angular
/// part of `x` only, and composites add block by block.
#[inline]
fn e22_of(ii: &crate::data::RigidInertia, v: &Motion, p: &Force) -> Mat3 {
    let (vl, w, h) = (v.lin, v.ang, ii.h);
    let wx = skew(&w);
    let comm = wx * ii.io - ii.io * wx;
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
/// (module documentation).
pub(crate) fn held_base_core(data: &mut Data, fill_mass: bool) {
    let nb = data.nb;
    momentum_terms(data);
    let d = &mut data.der;
    for i in 0..nb {
        let v = data.b_v[i];
        let p = data.b_i[i].mul(&v);
        d.e22[i] = e22_of(&data.b_i[i], &v, &p);
    }
    for i in (1..nb).rev() {
        let p = data.consts[i].parent;
        let e = d.e22[i];
        d.e22[p] += e;
    }
    for j in 1..nb {
        let p = data.consts[j].parent;
        let (vl, al, s) = (data.b_v[p], data.b_a[p], data.b_s[j]);
        let u = d.u[j];
        let y = al.cross_motion(&s) - u.cross_motion(&vl);
        let ic = &data.b_ic[j];
        let (e22, pl) = (&d.e22[j], &d.hc[j].lin);
        d.y[j] = y;
        d.pk[j] = ic.mul(&s);
        d.qk[j] = e_tr_mul(e22, pl, &s);
        d.aq[j] = ic.mul(&y) + e_mul(e22, pl, &u) + s.cross_force(&data.b_f[j]);
        d.av[j] = ic.mul(&u) * 2.0 + e_mul(e22, pl, &s);
    }
    d.dq.fill(0.0);
    d.dv.fill(0.0);
    if fill_mass {
        data.ff.h_m.fill(0.0);
    }
    for k in 1..nb {
        let (pk, qk) = (d.pk[k], d.qk[k]);
        if fill_mass {
            // the CRBA's column: H_bm[:, k] = I^C_k S_k, H_m[k, j] = S_j·I^C_k S_k (j ⪯ k)
            let col = &mut data.b_hbm.as_mut_slice()[6 * (k - 1)..6 * k];
            col[..3].copy_from_slice(pk.lin.as_slice());
            col[3..].copy_from_slice(pk.ang.as_slice());
        }
        let mut j = k;
        while j != 0 {
            let (u, y, s) = (d.u[j], d.y[j], data.b_s[j]);
            d.dq[(k - 1, j - 1)] = pk.dot(&y) + qk.dot(&u);
            d.dv[(k - 1, j - 1)] = 2.0 * pk.dot(&u) + qk.dot(&s);
            if fill_mass {
                let h = s.dot(&pk);
                data.ff.h_m[(k - 1, j - 1)] = h;
                data.ff.h_m[(j - 1, k - 1)] = h;
            }
            if j != k {
                d.dq[(j - 1, k - 1)] = s.dot(&d.aq[k]);
                d.dv[(j - 1, k - 1)] = s.dot(&d.av[k]);
            }
            j = data.consts[j].parent;
        }
    }
}

/// The momentum's joint derivative at held velocities, after `velocity_pass` and `crba_base`:
/// the composite momenta `h^C_k = Σ_{i ⪰ k} I_i v_i`, `u_j = v_λ(j) × S_j` and
/// `M^q_j = ∂(Σ_i I_i v_i)/∂q_j = S_j ×* h^C_j + I^C_j u_j` (base coordinates).
fn momentum_terms(data: &mut Data) {
    let nb = data.nb;
    let d = &mut data.der;
    for i in 0..nb {
        d.hc[i] = data.b_i[i].mul(&data.b_v[i]);
    }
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
        d.mq[j] = s.cross_force(&d.hc[j]) + data.b_ic[j].mul(&u);
    }
}

/// `V_q = ∂v_0/∂q = −I^C_0⁻¹ M^q` (the zero-momentum base twist's joint derivative, base
/// coordinates, into `der.vq`) and its Σ_I form `dbase_twist_dq = R̄ V_q`, after
/// [`momentum_terms`] at zero momentum.
fn twist_dq(data: &mut Data, base_pose: &Transform) -> Result<(), DynamicsError> {
    let n = data.nb - 1;
    let solver = data.b_ic[0]
        .solver()
        .ok_or(DynamicsError::NotPositiveDefinite {
            what: "H_b (the system's composite inertia)",
            body: 0,
        })?;
    let d = &mut data.der;
    for j in 1..=n {
        let (l, a) = solver.solve(&d.mq[j].lin, &d.mq[j].ang);
        for k in 0..3 {
            d.vq[(k, j - 1)] = -l[k];
            d.vq[(k + 3, j - 1)] = -a[k];
        }
        let (l, a) = (base_pose.rot * (-l), base_pose.rot * (-a));
        for k in 0..3 {
            data.deriv.dbase_twist_dq[(k, j - 1)] = l[k];
            data.deriv.dbase_twist_dq[(k + 3, j - 1)] = a[k];
        }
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

/// Writes the 6-vector `f` (rotated by `r` in both halves) into rows `0..6` of column `c`.
#[inline]
fn put_rotated(m: &mut DMatrix<f64>, c: usize, r: &Mat3, f: &Force) {
    let (l, a) = (r * f.lin, r * f.ang);
    for k in 0..3 {
        m[(k, c)] = l[k];
        m[(k + 3, c)] = a[k];
    }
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

/// `kinematics_done`: the placements, axes, inertias and velocities of this state are already in
/// `data` (after the ABA at the same `(base_pose, q, ẋ_b, q̇)`).
#[allow(clippy::too_many_arguments)]
fn rnea_derivatives_unchecked(
    data: &mut Data,
    base_pose: &Transform,
    q: &[f64],
    base_twist: &Motion,
    qd: &[f64],
    base_acc: &Motion,
    qdd: &[f64],
    kinematics_done: bool,
) {
    let n = data.nb - 1;
    let v0 = to_base(base_pose, base_twist);
    if !kinematics_done {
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
    // composite inertias (the CRBA's, whose H_bm and H_m columns the core fills on the way)
    data.b_ic.copy_from_slice(&data.b_i);
    for i in (1..data.nb).rev() {
        let p = data.consts[i].parent;
        let ci = data.b_ic[i];
        data.b_ic[p].add_assign(&ci);
    }
    held_base_core(data, true);
    crba_outputs(data);

    let r = base_pose.rot;
    let rt = r.transpose();
    let (vo, w) = (base_twist.lin, base_twist.ang);
    let (ao, wd) = (base_acc.lin, base_acc.ang);
    // ∂v0/∂ẋ_b = R̄ᵀ, ∂a0/∂ẋ_b = [Rᵀ[−[ω]×, [v_o]×]; 0]; ∂v0/∂δθ, ∂a0/∂δθ (6×3 each).
    let da_lin_dvo = -(rt * skew(&w));
    let da_lin_dw = rt * skew(&vo);
    let dv_dth = (rt * skew(&vo), rt * skew(&w));
    let da_dth = (rt * skew(&(ao + vo.cross(&w))), rt * skew(&wd));
    // Column c of ∂v0/∂x and ∂a0/∂x for the six base velocity inputs and the three δθ inputs.
    let base_cols = |c: usize| -> (Motion, Motion) {
        let col3 = |m: &Mat3, k: usize| Vec3::new(m[(0, k)], m[(1, k)], m[(2, k)]);
        match c {
            0..=2 => (
                Motion {
                    lin: col3(&rt, c),
                    ang: Vec3::zeros(),
                },
                Motion {
                    lin: col3(&da_lin_dvo, c),
                    ang: Vec3::zeros(),
                },
            ),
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
    // Base input columns: 0..6 velocity (into drnea_dv), 6..9 attitude (into drnea_dq 3..6).
    for c in 0..9 {
        let (dv0, da0) = base_cols(c);
        // The base has no `v × S q̇` term of its own, so a change `δv_0` moves every body's
        // acceleration by `δv_0 × (v_i − v_0)`, not by `−v_i × δv_0` as `E^C` assumes:
        // the difference `v_0 × δv_0` acts as a base acceleration.
        let da0 = da0 + v0.cross_motion(&dv0);
        let f0 = e_mul(&d.e22[0], &d.hc[0].lin, &dv0) + data.b_ic[0].mul(&da0);
        let (m, col) = if c < 6 {
            (&mut out.drnea_dv, c)
        } else {
            (&mut out.drnea_dq, c - 3)
        };
        put_rotated(m, col, &r, &f0);
        for k in 1..=n {
            m[(5 + k, col)] = d.qk[k].dot(&dv0) + d.pk[k].dot(&da0);
        }
    }
    // −[F_b]× of the rotated output, per half.
    let (fl, fa) = (skew(&fb.lin), skew(&fb.ang));
    for a in 0..3 {
        for b in 0..3 {
            out.drnea_dq[(a, 3 + b)] -= fl[(a, b)];
            out.drnea_dq[(3 + a, 3 + b)] -= fa[(a, b)];
        }
    }
    for c in 0..3 {
        for k in 0..6 + n {
            out.drnea_dq[(k, c)] = 0.0;
        }
    }
    // Joint columns.
    for j in 1..=n {
        put_rotated(&mut out.drnea_dq, 5 + j, &r, &d.aq[j]);
        put_rotated(&mut out.drnea_dv, 5 + j, &r, &d.av[j]);
        for k in 1..=n {
            out.drnea_dq[(5 + k, 5 + j)] = d.dq[(k - 1, j - 1)];
            out.drnea_dv[(5 + k, 5 + j)] = d.dv[(k - 1, j - 1)];
        }
    }
    // ∂/∂[ẍ_b; q̈] = H.
    let ff = &data.ff;
    out.mass.view_mut((0, 0), (6, 6)).copy_from(&ff.h_b);
    out.mass.view_mut((0, 6), (6, n)).copy_from(&ff.h_bm);
    out.mass.view_mut((6, 0), (n, 6)).tr_copy_from(&ff.h_bm);
    out.mass.view_mut((6, 6), (n, n)).copy_from(&ff.h_m);
}

/// The forward dynamics `[ẍ_b; q̈]` of [`crate::aba`] (in `data.base_acc`, `data.qdd`) and its
/// analytical derivatives in [`Data::deriv`]: `daba_dq = −H⁻¹ ∂[F_b; τ]/∂[δp; δθ; q]`,
/// `daba_dv = −H⁻¹ ∂[F_b; τ]/∂[ẋ_b; q̇]` (the RNEA derivatives of [`rnea_derivatives`] at the
/// computed accelerations, which it also leaves in `drnea_dq`, `drnea_dv`, `mass`) and
/// `daba_dtau = H⁻¹` (differentiating `rnea(q, v, aba(q, v, τ)) = τ`; the approach of
/// Carpentier & Mansard 2018, §IV). `H⁻¹` comes by blocks through `H*` (paper eq. 5).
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
    aba_unchecked(data, base_pose, q, base_twist, qd, tau, base_wrench)?;
    let acc = data.base_acc;
    let qdd = std::mem::take(&mut data.qdd);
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
    mass_inverse(data, base_pose)?;
    let out = &mut data.deriv;
    neg_mul_into(&out.daba_dtau, &out.drnea_dq, &mut out.daba_dq);
    neg_mul_into(&out.daba_dtau, &out.drnea_dv, &mut out.daba_dv);
    Ok(())
}

/// `H⁻¹` into `deriv.daba_dtau` by the floating base's block structure, after `crba_base`: with
/// `J = J_bm = −H_b⁻¹ H_bm` and `H* = H_m + H_bmᵀ J` (paper eq. 4-5),
/// `H⁻¹ = [[H_b⁻¹ + J H*⁻¹ Jᵀ, J H*⁻¹], [H*⁻¹ Jᵀ, H*⁻¹]]`, formed in base coordinates (`H_b⁻¹`
/// by the inertia's centre-of-mass solve, `H*⁻¹` by an n×n Cholesky factorization) and rotated to
/// Σ_I by `diag(R̄, 1)`: a third of the work of factorizing the (6+n)×(6+n) `H`.
fn mass_inverse(data: &mut Data, base_pose: &Transform) -> Result<(), DynamicsError> {
    let n = data.nb - 1;
    jbm_base(data)?;
    let solver = data.b_ic[0]
        .solver()
        .ok_or(DynamicsError::NotPositiveDefinite {
            what: "H_b (the system's composite inertia)",
            body: 0,
        })?;
    let d = &mut data.der;
    let (p, j) = (&data.b_hbm, &data.b_jbm);
    for c in 0..n {
        for r in 0..=c {
            let mut v = data.ff.h_m[(r, c)];
            for k in 0..6 {
                v += p[(k, r)] * j[(k, c)];
            }
            d.hs[(r, c)] = v;
            d.hs[(c, r)] = v;
        }
    }
    if !cholesky_into(&d.hs, &mut d.ls) {
        return Err(DynamicsError::NotPositiveDefinite {
            what: "H* (generalized inertia, paper eq. 5)",
            body: 0,
        });
    }
    d.hsinv.fill_with_identity();
    cholesky_solve_columns(&d.ls, &mut d.hsinv);
    // K = J H*⁻¹ (6×n, base coordinates)
    for c in 0..n {
        for r in 0..6 {
            let mut v = 0.0;
            for k in 0..n {
                v += j[(r, k)] * d.hsinv[(k, c)];
            }
            d.k6[(r, c)] = v;
        }
    }
    // top-left H_b⁻¹ + K Jᵀ (base coordinates)
    let mut tl = nalgebra::Matrix6::<f64>::zeros();
    for c in 0..6 {
        let mut e = [0.0; 6];
        e[c] = 1.0;
        let (l, a) = solver.solve(&Vec3::new(e[0], e[1], e[2]), &Vec3::new(e[3], e[4], e[5]));
        for k in 0..3 {
            tl[(k, c)] = l[k];
            tl[(k + 3, c)] = a[k];
        }
        for r in 0..6 {
            let mut v = 0.0;
            for k in 0..n {
                v += d.k6[(r, k)] * j[(c, k)];
            }
            tl[(r, c)] += v;
        }
    }
    let rm = base_pose.rot;
    let mut rb = nalgebra::Matrix6::<f64>::zeros();
    rb.fixed_view_mut::<3, 3>(0, 0).copy_from(&rm);
    rb.fixed_view_mut::<3, 3>(3, 3).copy_from(&rm);
    let tlw = rb * tl * rb.transpose();
    let out = &mut data.deriv.daba_dtau;
    out.view_mut((0, 0), (6, 6)).copy_from(&tlw);
    for c in 0..n {
        let col = d.k6.column(c);
        let (l, a) = (
            rm * Vec3::new(col[0], col[1], col[2]),
            rm * Vec3::new(col[3], col[4], col[5]),
        );
        for k in 0..3 {
            out[(k, 6 + c)] = l[k];
            out[(k + 3, 6 + c)] = a[k];
            out[(6 + c, k)] = l[k];
            out[(6 + c, k + 3)] = a[k];
        }
    }
    out.view_mut((6, 6), (n, n)).copy_from(&d.hsinv);
    Ok(())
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
    let solver = data.b_ic[0]
        .solver()
        .ok_or(DynamicsError::NotPositiveDefinite {
            what: "H_b (the system's composite inertia)",
            body: 0,
        })?;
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
    held_base_core(data, false);
    twist_dq(data, base_pose)?;
    let d = &mut data.der;
    // dτ*/dx = [∂τ/∂x + Qᵀ V_x] + J_bmᵀ [∂F_0/∂x + E^C_0 V_x], x = q (V_q) or q̇ (V = J_bm).
    // (The base term I^C_k crm(v_0) V_x of rnea_derivatives acts as a base acceleration, which
    // the zero-wrench elimination absorbs: Pᵀ + J_bmᵀ I^C_0 = 0.)
    let out = &mut data.deriv;
    let jbm = &data.b_jbm;
    let col6 = |m: &DMatrix<f64>, j: usize| {
        let c = m.column(j);
        Motion {
            lin: Vec3::new(c[0], c[1], c[2]),
            ang: Vec3::new(c[3], c[4], c[5]),
        }
    };
    for j in 0..n {
        for (vx, fx, held, dst) in [
            (col6(&d.vq, j), d.aq[j + 1], &d.dq, &mut out.dtau_star_dq),
            (col6(jbm, j), d.av[j + 1], &d.dv, &mut out.dtau_star_dqd),
        ] {
            let fb = fx + e_mul(&d.e22[0], &d.hc[0].lin, &vx);
            for k in 0..n {
                let jk = col6(jbm, k);
                dst[(k, j)] = held[(k, j)] + d.qk[k + 1].dot(&vx) + jk.dot(&fb);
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
/// [`reduced_inverse_derivatives`] at the same state.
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
    // ff_core (at the base acceleration a_c of zero classical ẍ_b, q̈ = 0) in b_f[0]
    reduced_unchecked(data, base_pose, q, qd, tau)?;
    let solver = data.b_ic[0]
        .solver()
        .ok_or(DynamicsError::NotPositiveDefinite {
            what: "H_b (the system's composite inertia)",
            body: 0,
        })?;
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
    out.dqdd_star_dtau.fill_with_identity();
    cholesky_solve_columns(&data.red_l, &mut out.dqdd_star_dtau);
    neg_mul_into(
        &out.dqdd_star_dtau,
        &out.dtau_star_dq,
        &mut out.dqdd_star_dq,
    );
    neg_mul_into(
        &out.dqdd_star_dtau,
        &out.dtau_star_dqd,
        &mut out.dqdd_star_dqd,
    );
    Ok(())
}
