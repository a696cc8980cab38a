//! The mutable `Data` workspace (Pinocchio's Model/Data split): allocated once by `Data::new`, written by every algorithm.

use crate::{JointKind, Model};
use ffsm_spatial::{Force, Mat3, Mat6, Motion, SpatialInertia, Transform, Vec3, Vec6, skew};
use nalgebra::{DMatrix, DVector, Matrix6, Vector3, Vector6};

/// A rigid-body spatial inertia stored by its mass `m`, first moment `h = m c`
/// and rotational inertia `I_o` about the coordinate origin: the 6×6 matrix is
/// `[[m·1, −[h]×], [[h]×, I_o]]` (Featherstone 2008, eq. 2.62-2.63, linear
/// first). In this form the inertias of bodies expressed in one frame add
/// entry by entry (eq. 2.65), which is what the composite-rigid-body
/// recursion needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct RigidInertia {
    pub m: f64,
    pub h: Vec3,
    pub io: Mat3,
}

impl RigidInertia {
    pub(crate) fn zero() -> Self {
        Self {
            m: 0.0,
            h: Vec3::zeros(),
            io: Mat3::zeros(),
        }
    }
    /// The inertia of `si` (given in body frame i) expressed in the frame where
    /// body i sits at `x` (Featherstone 2008, eq. 2.66).
    ///
    /// `I_o = R I_c Rᵀ − m[c]×[c]× = R I_c Rᵀ + m(|c|²·1 − c cᵀ)`, evaluated on its six distinct
    /// entries (symmetric by construction).
    #[inline]
    pub(crate) fn from_body(si: &SpatialInertia, x: &Transform) -> Self {
        let r = &x.rot;
        let c = r * si.com + x.trans;
        let m = si.mass;
        let a = r * si.inertia_com;
        let c2 = c.norm_squared();
        // (R I_c Rᵀ)_ij = a_i·r_j with a_i, r_j the rows of R I_c and R
        let e = |i: usize, j: usize| {
            a[(i, 0)] * r[(j, 0)] + a[(i, 1)] * r[(j, 1)] + a[(i, 2)] * r[(j, 2)] - m * c[i] * c[j]
        };
        let (xx, yy, zz) = (e(0, 0) + m * c2, e(1, 1) + m * c2, e(2, 2) + m * c2);
        let (xy, xz, yz) = (e(0, 1), e(0, 2), e(1, 2));
        let io = Mat3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz);
        Self { m, h: c * m, io }
    }
    /// `I v` (momentum at the origin).
    #[inline]
    pub(crate) fn mul(&self, v: &Motion) -> Force {
        Force {
            lin: v.lin * self.m - self.h.cross(&v.ang),
            ang: self.h.cross(&v.lin) + self.io * v.ang,
        }
    }
    #[inline]
    pub(crate) fn add_assign(&mut self, o: &RigidInertia) {
        self.m += o.m;
        self.h += o.h;
        self.io += o.io;
    }
    /// The 6×6 matrix (linear first).
    pub(crate) fn to_matrix(self) -> Mat6 {
        let mut out = Mat6::zeros();
        let hx = skew(&self.h);
        out.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(Mat3::identity() * self.m));
        out.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-hx));
        out.fixed_view_mut::<3, 3>(3, 0).copy_from(&hx);
        out.fixed_view_mut::<3, 3>(3, 3).copy_from(&self.io);
        out
    }
    /// Solves `I x = f` through the centre-of-mass Schur complement:
    /// `ω = I_G⁻¹ (n − c × f)`, `v = f/m + c × ω` with `I_G = I_o + m[c]×[c]×`
    /// (the inertia about the centre of mass). `None` unless `m > 0` and `I_G`
    /// is positive definite.
    #[inline]
    pub(crate) fn solver(&self) -> Option<InertiaSolver> {
        if self.m.is_nan() || self.m <= 0.0 {
            return None;
        }
        let c = self.h / self.m;
        let cx = skew(&c);
        let ig = self.io + self.m * cx * cx;
        let chol = nalgebra::Cholesky::new(ig)?;
        Some(InertiaSolver {
            inv_m: 1.0 / self.m,
            c,
            ig_inv: chol.inverse(),
        })
    }
}

/// A factorized rigid-body inertia (see [`RigidInertia::solver`]).
#[derive(Debug, Clone, Copy)]
pub(crate) struct InertiaSolver {
    pub inv_m: f64,
    pub c: Vec3,
    pub ig_inv: Mat3,
}

impl InertiaSolver {
    /// `x = I⁻¹ f` as a motion.
    #[inline]
    pub(crate) fn solve(&self, f_lin: &Vec3, f_ang: &Vec3) -> (Vec3, Vec3) {
        let w = self.ig_inv * (f_ang - self.c.cross(f_lin));
        let v = f_lin * self.inv_m + self.c.cross(&w);
        (v, w)
    }
}

/// Per-body constants precomputed from the model once (`Data::new`).
#[derive(Debug, Clone, Copy)]
pub(crate) struct BodyConst {
    pub parent: usize,
    pub kind: JointKind,
    /// Placement rotation `P`, `P[a]×` and `P[a]×²` (Rodrigues: `P·R_a(θ) = P + sinθ P[a]× + (1−cosθ) P[a]×²`).
    pub rot0: Mat3,
    pub rot1: Mat3,
    pub rot2: Mat3,
    /// `P a`: the axis in the parent frame.
    pub pa: Vec3,
    /// Placement translation.
    pub trans: Vec3,
    pub inertia: SpatialInertia,
}

/// The free-floating quantities of paper eq. 1-5 for one state, in the
/// project conventions (docs/conventions.md, "Frames and ordering"): twists `[v; ω]`
/// in Σ_I coordinates with `v` the velocity of the frame's origin, wrenches and
/// momenta linear first, `ẍ_b` the classical time derivative of `ẋ_b`.
#[derive(Debug, Clone, PartialEq)]
pub struct FreeFloatingTerms {
    /// The base twist `ẋ_b = [v_o; ω]` used (momentum-consistent: `J_bm q̇`, paper eq. 4).
    pub base_twist: Motion,
    /// `H_b` (6×6), paper eq. 1: the composite inertia of the whole system at the base origin, Σ_I axes.
    pub h_b: Matrix6<f64>,
    /// `H_bm` (6×n), paper eq. 1.
    pub h_bm: DMatrix<f64>,
    /// `H_m` (n×n), paper eq. 1.
    pub h_m: DMatrix<f64>,
    /// `c_b` (6), paper eq. 1: base bias wrench (at the base origin, Σ_I axes) for `ẍ_b = 0, q̈ = 0`.
    pub c_b: Vector6<f64>,
    /// `c_m` (n), paper eq. 1: joint bias torques.
    pub c_m: DVector<f64>,
    /// `J_b` (6×6), paper eq. 3.
    pub j_b: Matrix6<f64>,
    /// `J_m` (6×n), paper eq. 3.
    pub j_m: DMatrix<f64>,
    /// `J_bm = −H_b⁻¹ H_bm` (6×n), paper eq. 4.
    pub j_bm: DMatrix<f64>,
    /// `J_float = J_m + J_b J_bm` (6×n), paper eq. 4.
    pub j_float: DMatrix<f64>,
    /// `H* = H_m − H_bmᵀ H_b⁻¹ H_bm` (n×n), paper eq. 5.
    pub h_star: DMatrix<f64>,
    /// `c* = c_m − H_bmᵀ H_b⁻¹ c_b` (n), paper eq. 5.
    pub c_star: DVector<f64>,
    /// End-effector pose `ᴵM_e`.
    pub ee_pose: Transform,
    /// End-effector twist `ẋ_e = J_b ẋ_b + J_m q̇` (paper eq. 3).
    pub ee_twist: Motion,
    /// Centre of mass of the whole system in Σ_I (m).
    pub com: Vector3<f64>,
    /// Total momentum `[p; L]` about the Σ_I origin, Σ_I coordinates.
    pub momentum: Force,
    /// Kinetic energy `½ [ẋ_b; q̇]ᵀ H [ẋ_b; q̇]` (J).
    pub kinetic_energy: f64,
}

impl FreeFloatingTerms {
    /// The full (6+n)×(6+n) mass matrix of paper eq. 1, `H = [[H_b, H_bm], [H_bmᵀ, H_m]]` (base
    /// rows and columns first, `[v_o; ω]` in Σ_I axes), assembled from the blocks of the last
    /// [`crate::crba`] (allocates: for cross-checks and reports, not for hot loops).
    pub fn mass_matrix(&self) -> DMatrix<f64> {
        let n = self.h_m.nrows();
        let mut h = DMatrix::zeros(6 + n, 6 + n);
        h.view_mut((0, 0), (6, 6)).copy_from(&self.h_b);
        h.view_mut((0, 6), (6, n)).copy_from(&self.h_bm);
        h.view_mut((6, 0), (n, 6)).tr_copy_from(&self.h_bm);
        h.view_mut((6, 6), (n, n)).copy_from(&self.h_m);
        h
    }

    fn new(n: usize) -> Self {
        Self {
            base_twist: Motion::zero(),
            h_b: Matrix6::zeros(),
            h_bm: DMatrix::zeros(6, n),
            h_m: DMatrix::zeros(n, n),
            c_b: Vector6::zeros(),
            c_m: DVector::zeros(n),
            j_b: Matrix6::zeros(),
            j_m: DMatrix::zeros(6, n),
            j_bm: DMatrix::zeros(6, n),
            j_float: DMatrix::zeros(6, n),
            h_star: DMatrix::zeros(n, n),
            c_star: DVector::zeros(n),
            ee_pose: Transform::identity(),
            ee_twist: Motion::zero(),
            com: Vector3::zeros(),
            momentum: Force::zero(),
            kinetic_energy: 0.0,
        }
    }
}

/// The outputs of the derivative algorithms (in [`Data::deriv`]), each sized once by
/// [`Data::new`]. Rows are output components, columns input components. The floating-base
/// matrices are `(6+n)×(6+n)`: rows `[F_b; τ]` (the base wrench at the base origin, Σ_I axes,
/// then the joint forces); configuration columns `[δp; δθ; q]` (the left tangent of the base pose
/// in Σ_I, then the joints); velocity columns `[v_o; ω; q̇]` (the base twist `ẋ_b` in Σ_I, then
/// the joint rates). The reduced matrices are `n×n` in the joints.
#[derive(Debug, Clone, PartialEq)]
pub struct Derivatives {
    /// `∂[F_b; τ]/∂[δp; δθ; q]` of the inverse dynamics ([`rnea_derivatives`]); the `δp`
    /// columns are zero (no gravity: the dynamics are invariant under translation).
    pub drnea_dq: DMatrix<f64>,
    /// `∂[F_b; τ]/∂[ẋ_b; q̇]`; the `v_o` columns are zero (Galilean invariance: without gravity,
    /// a uniform translational velocity at fixed classical accelerations changes no force).
    pub drnea_dv: DMatrix<f64>,
    /// `∂[F_b; τ]/∂[ẍ_b; q̈] = H`, the mass matrix of paper eq. 1.
    pub mass: DMatrix<f64>,
    /// `∂[ẍ_b; q̈]/∂[δp; δθ; q] = −H⁻¹ ∂[F_b; τ]/∂[δp; δθ; q]` at the forward-dynamics solution
    /// ([`aba_derivatives`]).
    pub daba_dq: DMatrix<f64>,
    /// `∂[ẍ_b; q̈]/∂[ẋ_b; q̇] = −H⁻¹ ∂[F_b; τ]/∂[ẋ_b; q̇]` (zero `v_o` columns, as in
    /// `drnea_dv`).
    pub daba_dv: DMatrix<f64>,
    /// `∂[ẍ_b; q̈]/∂[F_b; τ] = H⁻¹`.
    pub daba_dtau: DMatrix<f64>,
    /// `∂τ*/∂q` of the reduced inverse dynamics `τ* = H*(q) q̈ + c*(q, q̇)` (paper eq. 5), the
    /// base twist `J_bm q̇` and the base acceleration of zero base wrench following `q`
    /// ([`reduced_inverse_derivatives`]).
    pub dtau_star_dq: DMatrix<f64>,
    /// `∂τ*/∂q̇`.
    pub dtau_star_dqd: DMatrix<f64>,
    /// `∂q̈*/∂q = −H*⁻¹ ∂τ*/∂q` at `q̈* = H*⁻¹(τ − c*)` ([`reduced_forward_derivatives`]).
    pub dqdd_star_dq: DMatrix<f64>,
    /// `∂q̈*/∂q̇ = −H*⁻¹ ∂τ*/∂q̇`.
    pub dqdd_star_dqd: DMatrix<f64>,
    /// `∂q̈*/∂τ = H*⁻¹`.
    pub dqdd_star_dtau: DMatrix<f64>,
    /// `∂(J_bm(q) q̇)/∂q` (6×n): the joint dependence of the zero-momentum base twist
    /// `ẋ_b = [v_o; ω]` (Σ_I) at fixed `q̇` and base attitude (paper eq. 4).
    pub dbase_twist_dq: DMatrix<f64>,
}

impl Derivatives {
    pub(crate) fn new(n: usize) -> Self {
        let nn = 6 + n;
        let full = || DMatrix::zeros(nn, nn);
        let red = || DMatrix::zeros(n, n);
        Self {
            drnea_dq: full(),
            drnea_dv: full(),
            mass: full(),
            daba_dq: full(),
            daba_dv: full(),
            daba_dtau: full(),
            dtau_star_dq: red(),
            dtau_star_dqd: red(),
            dqdd_star_dq: red(),
            dqdd_star_dqd: red(),
            dqdd_star_dtau: red(),
            dbase_twist_dq: DMatrix::zeros(6, n),
        }
    }
}

/// Per-body scratch of the derivative recursions (allocated by [`Data::new`]).
#[derive(Debug, Clone)]
pub(crate) struct DerivScratch {
    /// The angular block `E22^C_k` of `E^C_k` (composite after the backward pass); the linear
    /// block row is `−2[P_l]×` with `P_l` the composite linear momentum `hc[k].lin`
    /// ([`e_mul`]).
    pub e22: Vec<Mat3>,
    /// Composite momenta `h^C_k = Σ_{i ⪰ k} I_i v_i`.
    pub hc: Vec<Force>,
    /// `u_j`, `y_j`.
    pub u: Vec<Motion>,
    pub y: Vec<Motion>,
    /// `E^Cᵀ_k S_k` as a force (pairs with motions).
    pub qk: Vec<Force>,
    /// `I^C_k S_k`.
    pub pk: Vec<Force>,
    /// `A^q_j`, `A^v_j`, and `M^q_j = S_j ×* h^C_j + I^C_j u_j` (the momentum's joint derivative).
    pub aq: Vec<Force>,
    pub av: Vec<Force>,
    pub mq: Vec<Force>,
    /// The pair loop's operands packed flat: per body `[S_j; u_j; y_j]`, and
    /// `[I^C_k S_k; (E^Cᵀ_k S_k)_ang; A^q_k; A^v_k]`.
    pub pair_j: Vec<[f64; 18]>,
    pub pair_k: Vec<[f64; 21]>,
    /// The same operands by component for a long serial chain's pair loop (each component a
    /// contiguous run over the joints, entry `c·n + j`): `[I^C_k S_k; (E^Cᵀ_k S_k)_ang]` (9
    /// components) and `S_j` (6).
    pub soa_k: Vec<f64>,
    pub soa_s: Vec<f64>,
    /// Held-base joint blocks `∂τ/∂q`, `∂τ/∂q̇` (n×n).
    pub dq: DMatrix<f64>,
    pub dv: DMatrix<f64>,
    /// `∂v_0/∂q` at zero momentum, base coordinates (6×n).
    pub vq: DMatrix<f64>,
    /// `H*`, its Cholesky factor and inverse (n×n), and `J_bm H*⁻¹` (6×n), base coordinates,
    /// for `H⁻¹` by blocks.
    pub hs: DMatrix<f64>,
    pub ls: DMatrix<f64>,
    pub hsinv: DMatrix<f64>,
    pub k6: DMatrix<f64>,
    /// The joint rows `τ − c_m` of the forward-dynamics right-hand side (n).
    pub rm: Vec<f64>,
}

impl DerivScratch {
    pub(crate) fn new(nb: usize) -> Self {
        let n = nb.saturating_sub(1);
        Self {
            e22: vec![Mat3::zeros(); nb],
            hc: vec![Force::zero(); nb],
            u: vec![Motion::zero(); nb],
            y: vec![Motion::zero(); nb],
            qk: vec![Force::zero(); nb],
            pk: vec![Force::zero(); nb],
            aq: vec![Force::zero(); nb],
            av: vec![Force::zero(); nb],
            mq: vec![Force::zero(); nb],
            pair_j: vec![[0.0; 18]; nb],
            pair_k: vec![[0.0; 21]; nb],
            soa_k: vec![0.0; 9 * n],
            soa_s: vec![0.0; 6 * n],
            dq: DMatrix::zeros(n, n),
            dv: DMatrix::zeros(n, n),
            vq: DMatrix::zeros(6, n),
            hs: DMatrix::zeros(n, n),
            ls: DMatrix::zeros(n, n),
            hsinv: DMatrix::zeros(n, n),
            k6: DMatrix::zeros(6, n),
            rm: vec![0.0; n],
        }
    }
}

/// The workspace of every algorithm. `Data::new(&model)` allocates everything
/// once; afterwards no algorithm allocates. Quantities with a `b_` prefix are in
/// base-frame coordinates (a fixed frame that coincides with Σ_b at the current
/// instant); the public outputs are in the project conventions.
#[derive(Debug, Clone)]
pub struct Data {
    pub(crate) nb: usize,
    pub(crate) nframes: usize,
    pub(crate) consts: Vec<BodyConst>,
    /// Every body's parent is the body before it (a serial chain: no two joints on different
    /// branches, so the dense joint-space matrices have no structural zeros to clear).
    pub(crate) chain: bool,
    /// The base pose `ᴵM_b` the last kinematics pass used.
    pub(crate) base_pose: Transform,
    /// `ᵇM_i`: body placements in the base frame.
    pub(crate) b_m: Vec<Transform>,
    /// Joint motion subspace `S_i` of body i's joint in base coordinates.
    pub(crate) b_s: Vec<Motion>,
    /// Body inertias in base coordinates (the base's own, `b_i[0]`, set once by `Data::new`).
    pub(crate) b_i: Vec<RigidInertia>,
    /// Composite inertias (CRBA) in base coordinates.
    pub(crate) b_ic: Vec<RigidInertia>,
    /// Body spatial velocities, accelerations and forces in base coordinates.
    pub(crate) b_v: Vec<Motion>,
    pub(crate) b_a: Vec<Motion>,
    pub(crate) b_f: Vec<Force>,
    /// ABA: articulated inertias, bias forces, `U_i`, `D_i⁻¹`, `u_i`, `c_i`.
    pub(crate) aba_ia: Vec<Mat6>,
    pub(crate) aba_pa: Vec<Vec6>,
    pub(crate) aba_u: Vec<Vec6>,
    pub(crate) aba_dinv: Vec<f64>,
    pub(crate) aba_uu: Vec<f64>,
    pub(crate) aba_c: Vec<Motion>,
    /// `I^C_0` (the system's composite inertia) factorized by the last `jbm_base`, for the solves
    /// that follow it within the same algorithm call (its centre-of-mass Cholesky and 3×3
    /// inverse cost about 350 instructions, and the reduced derivatives needed it three times).
    pub(crate) ic0: Option<InertiaSolver>,
    /// Base-coordinate `H_bm` and `J_bm` (6×n) and scratch.
    pub(crate) b_hbm: DMatrix<f64>,
    pub(crate) b_jbm: DMatrix<f64>,
    /// Coriolis: per-body `J_i` and `J̇_i` scratch (6 × (n+6)) and `C P` ((n+6) × n).
    pub(crate) cor_j: DMatrix<f64>,
    pub(crate) cor_jd: DMatrix<f64>,
    pub(crate) cor_tmp: DMatrix<f64>,
    pub(crate) cor_cp: DMatrix<f64>,
    /// Recursive `C*`: per body the composite `(Σ p_i, Σ B22_i)` of `B_i = [[0, −[p_i]×], [0, B22_i]]`
    /// over its subtree (`coriolis::c_star_recursive`).
    pub(crate) cor_b: Vec<(Vec3, Mat3)>,
    /// Recursive `C*`: per joint r the row vector `Φ_r`, per joint c the three column vectors
    /// `Ψ_c` (c, r unrelated / c ⪯ r / r ≺ c).
    pub(crate) cor_phi: Vec<[f64; 24]>,
    pub(crate) cor_psi: Vec<[[f64; 24]; 3]>,
    /// Cholesky factor of `H*` (lower triangle) and a right-hand side, for the reduced model.
    pub(crate) red_l: DMatrix<f64>,
    pub(crate) red_rhs: DVector<f64>,
    /// World placements of the bodies and frames after [`forward_kinematics`](crate::forward_kinematics).
    pub(crate) body_pose: Vec<Transform>,
    pub(crate) frame_pose: Vec<Transform>,
    /// World twists of the bodies (origin velocity, Σ_I axes) after [`forward_velocity`](crate::forward_velocity).
    pub(crate) body_twist: Vec<Motion>,
    /// Everything of paper eq. 1-5 (filled piecewise by [`crba`](crate::crba),
    /// [`nonlinear_effects`](crate::nonlinear_effects) and wholly by
    /// [`free_floating_terms`](crate::free_floating_terms)).
    pub ff: FreeFloatingTerms,
    /// Output of [`rnea`](crate::rnea): the base wrench `F_b` (base origin, Σ_I axes).
    pub base_wrench: Force,
    /// Output of [`rnea`](crate::rnea): the joint torques `τ`.
    pub tau: DVector<f64>,
    /// Output of [`aba`](crate::aba): `ẍ_b` (classical acceleration of the base origin and `ω̇`, Σ_I).
    pub base_acc: Motion,
    /// Output of [`aba`](crate::aba): `q̈`.
    pub qdd: DVector<f64>,
    /// Output of [`coriolis_matrix`](crate::coriolis_matrix): the full `C` ((n+6)×(n+6)).
    pub coriolis: DMatrix<f64>,
    /// Output of [`reduced_coriolis_matrix`](crate::reduced_coriolis_matrix): `C*` (n×n).
    pub c_star_matrix: DMatrix<f64>,
    /// Outputs of the derivative algorithms ([`rnea_derivatives`](crate::rnea_derivatives),
    /// [`aba_derivatives`](crate::aba_derivatives),
    /// [`reduced_inverse_derivatives`](crate::reduced_inverse_derivatives),
    /// [`reduced_forward_derivatives`](crate::reduced_forward_derivatives)).
    pub deriv: Derivatives,
    /// Their per-body scratch.
    pub(crate) der: DerivScratch,
}

impl Data {
    /// Allocates the workspace for `model` and precomputes the per-body constants.
    pub fn new(model: &Model) -> Data {
        let nb = model.bodies.len();
        let n = nb.saturating_sub(1);
        let consts = model
            .bodies
            .iter()
            .map(|b| {
                let (kind, axis) = match &b.joint {
                    Some(j) => (j.kind, j.axis),
                    None => (JointKind::Revolute, Vec3::zeros()),
                };
                let p = b.placement.rot;
                let ax = skew(&axis);
                BodyConst {
                    parent: b.parent.unwrap_or(usize::MAX),
                    kind,
                    rot0: p,
                    rot1: p * ax,
                    rot2: p * ax * ax,
                    pa: p * axis,
                    trans: b.placement.trans,
                    inertia: b.inertia,
                }
            })
            .collect::<Vec<BodyConst>>();
        let chain = consts
            .iter()
            .enumerate()
            .skip(1)
            .all(|(i, c)| c.parent == i - 1);
        let mut b_i = vec![RigidInertia::zero(); nb];
        if let Some(c) = consts.first() {
            // the base's own inertia in base coordinates: constant (inertia_pass skips it)
            b_i[0] = RigidInertia::from_body(&c.inertia, &Transform::identity());
        }
        Data {
            nb,
            chain,
            nframes: model.frames.len(),
            consts,
            base_pose: Transform::identity(),
            b_m: vec![Transform::identity(); nb],
            b_s: vec![Motion::zero(); nb],
            b_i,
            b_ic: vec![RigidInertia::zero(); nb],
            b_v: vec![Motion::zero(); nb],
            b_a: vec![Motion::zero(); nb],
            b_f: vec![Force::zero(); nb],
            aba_ia: vec![Mat6::zeros(); nb],
            aba_pa: vec![Vec6::zeros(); nb],
            aba_u: vec![Vec6::zeros(); nb],
            aba_dinv: vec![0.0; nb],
            aba_uu: vec![0.0; nb],
            aba_c: vec![Motion::zero(); nb],
            ic0: None,
            b_hbm: DMatrix::zeros(6, n),
            b_jbm: DMatrix::zeros(6, n),
            cor_j: DMatrix::zeros(6, n + 6),
            cor_jd: DMatrix::zeros(6, n + 6),
            cor_tmp: DMatrix::zeros(6, n + 6),
            cor_cp: DMatrix::zeros(n + 6, n),
            cor_b: vec![(Vec3::zeros(), Mat3::zeros()); nb],
            cor_phi: vec![[0.0; 24]; n],
            cor_psi: vec![[[0.0; 24]; 3]; n],
            red_l: DMatrix::zeros(n, n),
            red_rhs: DVector::zeros(n),
            body_pose: vec![Transform::identity(); nb],
            frame_pose: vec![Transform::identity(); model.frames.len()],
            body_twist: vec![Motion::zero(); nb],
            ff: FreeFloatingTerms::new(n),
            base_wrench: Force::zero(),
            tau: DVector::zeros(n),
            base_acc: Motion::zero(),
            qdd: DVector::zeros(n),
            coriolis: DMatrix::zeros(n + 6, n + 6),
            c_star_matrix: DMatrix::zeros(n, n),
            deriv: Derivatives::new(n),
            der: DerivScratch::new(nb),
        }
    }

    /// Number of actuated joints `n` this workspace is sized for.
    pub fn nq(&self) -> usize {
        self.nb - 1
    }

    /// World placement `ᴵM_i` of body `i` (valid after [`forward_kinematics`](crate::forward_kinematics)).
    pub fn body_pose(&self, i: usize) -> Option<&Transform> {
        self.body_pose.get(i)
    }

    /// World placement `ᴵM_f` of frame `f` (valid after [`forward_kinematics`](crate::forward_kinematics)).
    pub fn frame_pose(&self, f: usize) -> Option<&Transform> {
        self.frame_pose.get(f)
    }

    /// Twist `[v; ω]` of body `i` (velocity of its origin, Σ_I axes; valid after
    /// [`forward_velocity`](crate::forward_velocity)).
    pub fn body_twist(&self, i: usize) -> Option<&Motion> {
        self.body_twist.get(i)
    }
}
