//! `ffsm.Model` (a URDF with an optional payload, the validated payload-mass builder) and its free-floating terms of paper eq. 1-5 and their analytical derivatives.

use crate::arrays::{from_nalgebra, vector, vector_from_nalgebra, vector_or_zeros};
use crate::errors::{OrRaise, input};
use ffsm_dynamics::{Data, Payload, free_floating_terms, state_derivatives};
use ffsm_spatial::{Transform, Vec3, quat};
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;
use std::sync::{Mutex, MutexGuard};

/// The base pose `[x, y, z, qw, qx, qy, qz]` (Σ_I position, unit quaternion; `ffsm inspect
/// --base-pose`'s order and tolerance), the identity when `None`.
pub fn base_pose(obj: Option<&Bound<'_, PyAny>>, name: &str) -> PyResult<Transform> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(Transform::identity());
    };
    let v = vector(obj, name, 7)?;
    let wxyz = [v[3], v[4], v[5], v[6]];
    let q = quat::from_wxyz(&wxyz).map_err(|e| input(format!("{name}: {e}")))?;
    let norm = wxyz.iter().map(|c| c * c).sum::<f64>().sqrt();
    // Finite: `from_wxyz` refused non-finite components.
    if (norm - 1.0).abs() > 1e-3 {
        return Err(input(format!(
            "{name}: quaternion [w,x,y,z] must be unit length, its norm is {norm}"
        )));
    }
    Ok(Transform::new(
        quat::to_matrix(&q),
        Vec3::new(v[0], v[1], v[2]),
    ))
}

/// A robot model: a URDF whose root link is the free-floating base, with an optional payload
/// merged onto a link or frame. Immutable: `with_payload_mass` returns a new model.
#[pyclass(frozen, module = "ffsm")]
pub struct Model {
    /// The model with its payload merged.
    pub(crate) model: ffsm_dynamics::Model,
    /// The URDF's model without the payload, for `with_payload_mass`.
    bare: ffsm_dynamics::Model,
    /// The payload as read (its file's numbers), if any.
    payload: Option<Payload>,
    /// The workspace the algorithms write into (reused across calls; every algorithm
    /// overwrites what it reads).
    data: Mutex<Data>,
}

impl Model {
    fn build(bare: ffsm_dynamics::Model, payload: Option<Payload>) -> PyResult<Model> {
        let model = match &payload {
            Some(p) => bare.with_payload(p).or_raise()?,
            None => bare.clone(),
        };
        let data = Mutex::new(Data::new(&model));
        Ok(Model {
            model,
            bare,
            payload,
            data,
        })
    }

    /// The workspace; a panic in an earlier call leaves nothing that the next algorithm reads.
    pub(crate) fn data(&self) -> MutexGuard<'_, Data> {
        self.data.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// The index of frame `name`, or an InputError listing the frames.
    pub(crate) fn frame(&self, name: &str) -> PyResult<usize> {
        self.model.frame_index(name).ok_or_else(|| {
            input(format!(
                "ee: no frame {name:?} in robot {:?}; frames: {}",
                self.model.name(),
                self.model.frame_names().join(", ")
            ))
        })
    }
}

#[pymethods]
impl Model {
    /// Loads a URDF (the root link is the free-floating base) and, when `payload` is given, the
    /// payload RON merged onto its `attach_to` link or frame. Raises ModelError naming the file
    /// and the element.
    #[staticmethod]
    #[pyo3(signature = (urdf, payload=None))]
    fn from_urdf(urdf: PathBuf, payload: Option<PathBuf>) -> PyResult<Model> {
        let bare = ffsm_dynamics::Model::from_urdf_file(&urdf).or_raise()?;
        let payload = payload
            .map(|p| Payload::from_ron_file(&p))
            .transpose()
            .or_raise()?;
        Model::build(bare, payload)
    }

    /// The same robot with the payload's mass set to `mass` (kg) and its rotational inertia
    /// scaled with it (inertia ∝ mass at fixed geometry), validated like a payload file.
    fn with_payload_mass(&self, mass: f64) -> PyResult<Model> {
        let p = self.payload.as_ref().ok_or_else(|| {
            input(format!(
                "robot {:?} has no payload whose mass could be set; load one with \
                 Model.from_urdf(urdf, payload=...)",
                self.model.name()
            ))
        })?;
        Model::build(self.bare.clone(), Some(p.with_mass(mass).or_raise()?))
    }

    /// The robot name (URDF `<robot name>`).
    #[getter]
    fn name(&self) -> &str {
        self.model.name()
    }

    /// Number of actuated joints n.
    #[getter]
    fn nq(&self) -> usize {
        self.model.nq()
    }

    /// The joints' names in q order.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.model.joints().map(|j| j.name.clone()).collect()
    }

    /// Total mass (kg), the payload included.
    #[getter]
    fn total_mass(&self) -> f64 {
        self.model.total_mass()
    }

    /// Every frame name (each URDF link is one), in depth-first order.
    #[getter]
    fn frames(&self) -> Vec<String> {
        self.model.frames().iter().map(|f| f.name.clone()).collect()
    }

    /// The merged payload as `inspect --json` reports it (`link`, `attached_to`, `mass`, and
    /// `com`, `inertia` in the link's frame, about the centre of mass), or None.
    #[getter]
    fn payload<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(p) = self.model.payload() else {
            return Ok(None);
        };
        let d = PyDict::new(py);
        d.set_item("link", &self.model.bodies()[p.body].name)?;
        d.set_item("attached_to", &p.attached_to)?;
        d.set_item("mass", p.mass)?;
        d.set_item("com", vector_from_nalgebra(py, &p.com))?;
        d.set_item("inertia", from_nalgebra(py, &p.inertia))?;
        Ok(Some(d))
    }

    /// The free-floating terms of paper eq. 1-5 at joint positions `q`, rates `qd` (default
    /// zero) and base pose `base_pose` = [x, y, z, qw, qx, qy, qz] (default the origin), with
    /// the base twist that makes the total momentum zero; `ee` names the end-effector frame.
    #[pyo3(signature = (q, qd=None, base_pose=None, ee="ee"))]
    fn free_floating_terms(
        &self,
        q: &Bound<'_, PyAny>,
        qd: Option<&Bound<'_, PyAny>>,
        base_pose: Option<&Bound<'_, PyAny>>,
        ee: &str,
    ) -> PyResult<FreeFloatingTerms> {
        let n = self.model.nq();
        let q = vector(q, "q", n)?;
        let qd = vector_or_zeros(qd, "qd", n)?;
        let base = self::base_pose(base_pose, "base_pose")?;
        let ee = self.frame(ee)?;
        let mut data = self.data();
        free_floating_terms(&self.model, &mut data, &base, &q, &qd, ee).or_raise()?;
        Ok(FreeFloatingTerms {
            ff: data.ff.clone(),
            base,
        })
    }

    /// The analytical derivatives of `ffsm inspect --derivatives` at this state, as a dict
    /// with its JSON keys: the reduced ones (`dtau_star_dq`, `dtau_star_dqd` at joint
    /// accelerations `qdd`; `dqdd_star_dq`, `dqdd_star_dqd`, `dqdd_star_dtau` at joint forces
    /// `tau`; `dbase_twist_dq`), the floating-base RNEA (`drnea_dq`, `drnea_dv`, at `qdd` and
    /// the base acceleration `rnea_base_acc` of zero base wrench) and ABA (`daba_dq`,
    /// `daba_dv`, `daba_dtau`, at `tau`); docs/conventions.md, "Derivatives".
    #[pyo3(signature = (q, qd=None, qdd=None, tau=None, base_pose=None))]
    fn derivatives<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: Option<&Bound<'py, PyAny>>,
        qdd: Option<&Bound<'py, PyAny>>,
        tau: Option<&Bound<'py, PyAny>>,
        base_pose: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let n = self.model.nq();
        let q = vector(q, "q", n)?;
        let qd = vector_or_zeros(qd, "qd", n)?;
        let qdd = vector_or_zeros(qdd, "qdd", n)?;
        let tau = vector_or_zeros(tau, "tau", n)?;
        let base = self::base_pose(base_pose, "base_pose")?;
        let d = state_derivatives(&self.model, &mut self.data(), &base, &q, &qd, &qdd, &tau)
            .or_raise()?;
        let out = PyDict::new(py);
        for (key, m) in d.matrices() {
            out.set_item(key, from_nalgebra(py, m))?;
        }
        out.set_item("rnea_base_acc", vector_from_nalgebra(py, &d.rnea_base_acc))?;
        Ok(out)
    }

    fn __repr__(&self) -> String {
        format!(
            "Model({:?}, nq={}, total_mass={}, payload={})",
            self.model.name(),
            self.model.nq(),
            self.model.total_mass(),
            self.model
                .payload()
                .map_or("None".to_string(), |p| format!("{} kg", p.mass))
        )
    }
}

/// The free-floating terms at one state (docs/conventions.md): each attribute is a new float64
/// array, matrices row-major (row = output), twists, wrenches and momenta linear first in Σ_I.
#[pyclass(frozen, module = "ffsm")]
pub struct FreeFloatingTerms {
    ff: ffsm_dynamics::FreeFloatingTerms,
    base: Transform,
}

#[pymethods]
impl FreeFloatingTerms {
    /// H_b (6×6): the system's composite inertia about the base origin, Σ_I axes (eq. 1).
    #[getter(H_b)]
    fn h_b<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        from_nalgebra(py, &self.ff.h_b)
    }
    /// H_bm (6×n): the base-arm coupling inertia (eq. 1).
    #[getter(H_bm)]
    fn h_bm<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        from_nalgebra(py, &self.ff.h_bm)
    }
    /// H_m (n×n): the arm's joint-space inertia (eq. 1).
    #[getter(H_m)]
    fn h_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        from_nalgebra(py, &self.ff.h_m)
    }
    /// c_b (6): the base rows of the velocity-dependent forces at the zero-momentum twist.
    #[getter]
    fn c_b<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector_from_nalgebra(py, &self.ff.c_b)
    }
    /// c_m (n): the joint rows of the velocity-dependent forces.
    #[getter]
    fn c_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector_from_nalgebra(py, &self.ff.c_m)
    }
    /// J_b (6×6): the end-effector twist's base part (eq. 3).
    #[getter(J_b)]
    fn j_b<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        from_nalgebra(py, &self.ff.j_b)
    }
    /// J_m (6×n): the end-effector twist's joint part (eq. 3).
    #[getter(J_m)]
    fn j_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        from_nalgebra(py, &self.ff.j_m)
    }
    /// J_bm (6×n) = −H_b⁻¹ H_bm: the base twist of zero momentum is J_bm q̇ (eq. 4).
    #[getter(J_bm)]
    fn j_bm<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        from_nalgebra(py, &self.ff.j_bm)
    }
    /// J_float (6×n) = J_m + J_b J_bm: the generalized Jacobian (eq. 4).
    #[getter(J_float)]
    fn j_float<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        from_nalgebra(py, &self.ff.j_float)
    }
    /// H* (n×n) = H_m + H_bmᵀ J_bm: the reduced inertia (eq. 5).
    #[getter(H_star)]
    fn h_star<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        from_nalgebra(py, &self.ff.h_star)
    }
    /// c* (n) = c_m + J_bmᵀ c_b: the reduced velocity-dependent forces (eq. 5).
    #[getter]
    fn c_star<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector_from_nalgebra(py, &self.ff.c_star)
    }
    /// The total momentum [p; L] about the Σ_I origin (6; zero up to rounding).
    #[getter]
    fn momentum<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector_from_nalgebra(py, &self.ff.momentum.to_vector())
    }
    /// The base twist [v_o; ω] of zero momentum, J_bm q̇ (6, Σ_I).
    #[getter]
    fn base_twist<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector_from_nalgebra(py, &self.ff.base_twist.to_vector())
    }
    /// The end-effector twist [v; ω] (6, Σ_I; v of the frame's origin).
    #[getter]
    fn ee_twist<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector_from_nalgebra(py, &self.ff.ee_twist.to_vector())
    }
    /// The end-effector position in Σ_I (3).
    #[getter]
    fn ee_position<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector_from_nalgebra(py, &self.ff.ee_pose.trans)
    }
    /// The end-effector orientation ᴵR_ee (3×3).
    #[getter]
    fn ee_rotation<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        from_nalgebra(py, &self.ff.ee_pose.rot)
    }
    /// The end-effector orientation as a unit quaternion [w, x, y, z] with w ≥ 0.
    #[getter]
    fn ee_quaternion_wxyz<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let q = quat::canonical(&quat::from_matrix(&self.ff.ee_pose.rot));
        PyArray1::from_slice(py, &quat::to_wxyz(&q))
    }
    /// The base pose's rotation ᴵR_b (3×3) the terms were computed at.
    #[getter]
    fn base_rotation<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        from_nalgebra(py, &self.base.rot)
    }
    /// The system's centre of mass in Σ_I (3).
    #[getter]
    fn com<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector_from_nalgebra(py, &self.ff.com)
    }
    /// The kinetic energy (J).
    #[getter]
    fn kinetic_energy(&self) -> f64 {
        self.ff.kinetic_energy
    }

    /// Every array above in a dict, keyed as in `ffsm inspect --json` where it has the key.
    fn as_dict<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyDict>> {
        let py = slf.py();
        let s = slf.get();
        let d = PyDict::new(py);
        d.set_item("H_b", s.h_b(py))?;
        d.set_item("H_bm", s.h_bm(py))?;
        d.set_item("H_m", s.h_m(py))?;
        d.set_item("c_b", s.c_b(py))?;
        d.set_item("c_m", s.c_m(py))?;
        d.set_item("J_b", s.j_b(py))?;
        d.set_item("J_m", s.j_m(py))?;
        d.set_item("J_bm", s.j_bm(py))?;
        d.set_item("J_float", s.j_float(py))?;
        d.set_item("H_star", s.h_star(py))?;
        d.set_item("c_star", s.c_star(py))?;
        d.set_item("momentum", s.momentum(py))?;
        d.set_item("base_twist", s.base_twist(py))?;
        d.set_item("ee_twist", s.ee_twist(py))?;
        d.set_item("com", s.com(py))?;
        d.set_item("kinetic_energy", s.kinetic_energy())?;
        Ok(d)
    }
}
