# Type stubs of the ffsm extension module (shipped in the wheel with py.typed): signatures and docs for IDEs and type checkers.
"""ffsm: free-floating space manipulators from Python (Rust inside), numpy float64 in and out.

Arrays: every argument accepts any array-like of real numbers (lists, integer arrays,
non-contiguous views); shapes are checked and a wrong one raises InputError. Every returned
array is a new C-ordered float64 array. Conventions (docs/conventions.md): twists, wrenches and
momenta linear first, [v; w] / [f; m] / [p; L], in the inertial frame Sigma_I; joint order = the
URDF's depth-first body order (Model.joint_names); matrices row = output, column = input.
"""

import pathlib
from os import PathLike
from typing import Any, Callable, Dict, List, Optional, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

ArrayLike = npt.ArrayLike
FloatArray = npt.NDArray[np.float64]
StrPath = Union[str, PathLike]
ProgressCallback = Callable[[Dict[str, Any]], Any]

class FfsmError(Exception):
    """Base class of every error the ffsm module raises; str(e) is the Rust error's message."""

class InputError(FfsmError):
    """An argument refused before any computation: not numbers, a wrong shape, an unknown frame,
    a base-pose quaternion that is not unit length, a bad torque schedule row."""

class ModelError(FfsmError):
    """A URDF or payload RON that cannot be read or is invalid (file and element named)."""

class DynamicsError(FfsmError):
    """A dynamics algorithm refused its input (NaN / infinite entries, bad time step or
    duration) or met a non-positive-definite inertia."""

class RiccatiError(FfsmError):
    """A CARE or Lyapunov solve failed: shapes, non-finite entries, no stabilizing solution."""

class PlanError(FfsmError):
    """A scenario that cannot be read or validated, or a planning / capacity run that failed."""

class ReportError(FfsmError):
    """The report directory could not be written."""

class Model:
    """A robot: a URDF whose root link is the free-floating base, with an optional payload
    merged onto a link or frame. Immutable."""

    @staticmethod
    def from_urdf(urdf: StrPath, payload: Optional[StrPath] = None) -> "Model":
        """Loads a URDF and, if given, a payload RON (raises ModelError naming file and element)."""
    def with_payload_mass(self, mass: float) -> "Model":
        """The same robot with the payload mass set to `mass` kg, its rotational inertia scaled
        with it (inertia proportional to mass at fixed geometry); validated like a file."""
    @property
    def name(self) -> str:
        """The URDF's robot name."""
    @property
    def nq(self) -> int:
        """Number of actuated joints n."""
    @property
    def joint_names(self) -> List[str]:
        """The joints' names in q order."""
    @property
    def total_mass(self) -> float:
        """Total mass (kg), the payload included."""
    @property
    def frames(self) -> List[str]:
        """Every frame name (each URDF link is one)."""
    @property
    def payload(self) -> Optional[Dict[str, Any]]:
        """The merged payload: link, attached_to, mass, com (3,), inertia (3, 3) in the link
        frame about the centre of mass; None without a payload."""
    def free_floating_terms(
        self,
        q: ArrayLike,
        qd: Optional[ArrayLike] = None,
        base_pose: Optional[ArrayLike] = None,
        ee: str = "ee",
    ) -> "FreeFloatingTerms":
        """The terms of paper eq. 1-5 at q (n,), qd (n,, default 0) and base_pose
        [x, y, z, qw, qx, qy, qz] (default the origin), the base twist making the momentum zero;
        `ee` is the end-effector frame."""
    def derivatives(
        self,
        q: ArrayLike,
        qd: Optional[ArrayLike] = None,
        qdd: Optional[ArrayLike] = None,
        tau: Optional[ArrayLike] = None,
        base_pose: Optional[ArrayLike] = None,
    ) -> Dict[str, FloatArray]:
        """The analytical derivatives of `ffsm inspect --derivatives` with its JSON keys:
        dtau_star_dq, dtau_star_dqd (at qdd), dqdd_star_dq, dqdd_star_dqd, dqdd_star_dtau (at tau),
        dbase_twist_dq (6, n), drnea_dq, drnea_dv (6+n square, at qdd and rnea_base_acc),
        rnea_base_acc (6,), daba_dq, daba_dv, daba_dtau (6+n square, at tau)."""

class FreeFloatingTerms:
    """The free-floating terms at one state; each attribute is a new float64 array."""

    @property
    def H_b(self) -> FloatArray:
        """(6, 6) composite inertia of the system about the base origin, Sigma_I axes."""
    @property
    def H_bm(self) -> FloatArray:
        """(6, n) base-arm coupling inertia."""
    @property
    def H_m(self) -> FloatArray:
        """(n, n) joint-space inertia of the arm."""
    @property
    def c_b(self) -> FloatArray:
        """(6,) base rows of the velocity-dependent forces."""
    @property
    def c_m(self) -> FloatArray:
        """(n,) joint rows of the velocity-dependent forces."""
    @property
    def J_b(self) -> FloatArray:
        """(6, 6) base part of the end-effector twist (eq. 3)."""
    @property
    def J_m(self) -> FloatArray:
        """(6, n) joint part of the end-effector twist (eq. 3)."""
    @property
    def J_bm(self) -> FloatArray:
        """(6, n) = -H_b^-1 H_bm; the zero-momentum base twist is J_bm qd (eq. 4)."""
    @property
    def J_float(self) -> FloatArray:
        """(6, n) = J_m + J_b J_bm, the generalized Jacobian (eq. 4)."""
    @property
    def H_star(self) -> FloatArray:
        """(n, n) = H_m + H_bm^T J_bm, the reduced inertia (eq. 5)."""
    @property
    def c_star(self) -> FloatArray:
        """(n,) = c_m + J_bm^T c_b, the reduced velocity-dependent forces (eq. 5)."""
    @property
    def momentum(self) -> FloatArray:
        """(6,) total momentum [p; L] about the Sigma_I origin (zero up to rounding)."""
    @property
    def base_twist(self) -> FloatArray:
        """(6,) the zero-momentum base twist [v_o; w] = J_bm qd."""
    @property
    def ee_twist(self) -> FloatArray:
        """(6,) end-effector twist [v; w] (v of the frame's origin)."""
    @property
    def ee_position(self) -> FloatArray:
        """(3,) end-effector position in Sigma_I."""
    @property
    def ee_rotation(self) -> FloatArray:
        """(3, 3) end-effector orientation."""
    @property
    def ee_quaternion_wxyz(self) -> FloatArray:
        """(4,) end-effector orientation as a unit quaternion [w, x, y, z], w >= 0."""
    @property
    def base_rotation(self) -> FloatArray:
        """(3, 3) the base orientation the terms were computed at."""
    @property
    def com(self) -> FloatArray:
        """(3,) centre of mass of the system in Sigma_I."""
    @property
    def kinetic_energy(self) -> float:
        """Kinetic energy (J)."""
    def as_dict(self) -> Dict[str, Any]:
        """The arrays above keyed as in `ffsm inspect --json`."""

class CareResult:
    """A stabilizing CARE solution and its diagnostics."""

    @property
    def x(self) -> FloatArray:
        """(n, n) the stabilizing solution X, exactly symmetric."""
    @property
    def relative_residual(self) -> float:
        """|A^T X + X A - X G X + Q|_1 / (|Q|_1 + |A^T X + X A|_1 + |X G X|_1), G = B R^-1 B^T."""
    @property
    def closed_loop_max_real(self) -> float:
        """max Re eig(A - B R^-1 B^T X), negative."""
    @property
    def condition_estimate(self) -> float:
        """Reciprocal condition number of the stable-subspace basis' U11 block."""
    @property
    def refinement_steps(self) -> int:
        """Newton-Kleinman refinement steps taken."""
    @property
    def method(self) -> str:
        """"sda" or "schur" (the checked fallback)."""

def care(a: ArrayLike, b: ArrayLike, q: ArrayLike, r: ArrayLike) -> CareResult:
    """Stabilizing solution of A^T X + X A - X B R^-1 B^T X + Q = 0 (raises RiccatiError)."""

def lyapunov(a: ArrayLike, q: ArrayLike) -> FloatArray:
    """Solution X of A^T X + X A + Q = 0 (raises RiccatiError)."""

def traj_columns(n: int) -> List[str]:
    """The traj.csv columns for n joints: t, px..pz, qw..qz, q1..qn, vx..wz, qd1..qdn, p_x..L_z."""

def simulate(
    model: Model,
    q0: ArrayLike,
    torques: ArrayLike,
    dt: float,
    duration: float,
    qd0: Optional[ArrayLike] = None,
    base_pose: Optional[ArrayLike] = None,
) -> FloatArray:
    """Open-loop full free-floating simulation (`ffsm simulate`): torques rows [t, tau1..taun]
    (first at t = 0, times increasing, each held to the next); duration a whole number of
    steps of dt. Returns (steps + 1, 20 + 2n) in the traj.csv layout (traj_columns(n))."""

class PlanResult:
    """The result of ffsm.plan."""

    @property
    def summary(self) -> Dict[str, Any]:
        """summary.json as a dict (keys: docs/conventions.md)."""
    @property
    def trajectory(self) -> FloatArray:
        """The actual trajectory in the traj.csv layout (trajectory_columns)."""
    @property
    def torques(self) -> FloatArray:
        """The applied torques in the torques.csv layout (torques_columns)."""
    @property
    def trajectory_columns(self) -> List[str]: ...
    @property
    def torques_columns(self) -> List[str]: ...
    @property
    def feasible(self) -> bool:
        """Whether the returned plan satisfies every constraint."""
    @property
    def report_dir(self) -> Optional[pathlib.Path]:
        """The report directory when out= was given."""
    @property
    def files(self) -> List[str]:
        """The report files written (names)."""

def plan(
    scenario: StrPath,
    out: Optional[StrPath] = None,
    payload_mass: Optional[float] = None,
    torque_limit: Optional[float] = None,
    progress: Optional[ProgressCallback] = None,
) -> PlanResult:
    """The planning loop of paper Fig. 2 on a scenario RON (`ffsm plan`), GIL released; with
    out=, writes the report directory. progress(event) gets dicts with kind "stage" /
    "iteration_done" (message) or "step" (iteration, k, of). Raises PlanError / ReportError."""

class CapacityResult:
    """One capacity search (`ffsm capacity`)."""

    @property
    def torque_limit(self) -> Optional[float]: ...
    @property
    def capacity(self) -> Optional[float]:
        """Largest mass evaluated feasible (kg)."""
    @property
    def infeasible_at(self) -> Optional[float]:
        """Smallest mass evaluated infeasible above capacity (kg)."""
    @property
    def status(self) -> str:
        """"bracketed", "at_least_range_max" or "below_range_min"."""
    @property
    def evaluations(self) -> int: ...
    @property
    def rounds(self) -> int: ...
    @property
    def non_monotone_rounds(self) -> int: ...
    @property
    def limiting(self) -> List[str]:
        """Constraints violated at infeasible_at."""
    @property
    def failures(self) -> List[Tuple[float, str]]:
        """Planning runs that failed outright: (mass, reason)."""

def capacity(
    scenario: StrPath,
    mass_range: Tuple[float, float],
    tol: Optional[float] = None,
    points: Optional[int] = None,
    torque_limit: Optional[float] = None,
    progress: Optional[ProgressCallback] = None,
) -> CapacityResult:
    """Largest feasible payload mass in mass_range by parallel k-section (`ffsm capacity`);
    tol default 1 % of the range, points default the core count (>= 2); GIL released;
    progress(event) gets {"kind": "round", "round", "of", "lo", "hi"}."""

def _rust_free_floating_terms_time(
    model: Model, q: ArrayLike, qd: Optional[ArrayLike] = None, ee: str = "ee", calls: int = 10000
) -> float:
    """Seconds per call of the Rust free_floating_terms itself (for bench/overhead.py)."""
