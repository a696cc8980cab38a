# Model loading, free-floating terms and their derivatives against `ffsm inspect --json` (ffsm7, sat6, dual6), strided and list inputs, and the errors of bad input.
import numpy as np
import pytest

import ffsm
from conftest import ROBOTS, assert_close

# (robot, payload, q, qd, qdd, tau, base pose, ee): states away from zero in every argument.
CASES = {
    "ffsm7": (
        "ffsm7.urdf",
        "ffsm7.payload.ron",
        [-0.35, 0.0, -0.17, -2.44, 1.92, 2.71, 1.22],
        [0.01, -0.02, 0.03, 0.0, 0.05, -0.01, 0.02],
        [0.1, 0.0, -0.2, 0.0, 0.3, 0.0, 0.1],
        [5.0, 0.0, -3.0, 1.0, 0.0, 2.0, 0.5],
        [1.0, -2.0, 0.5, 0.9238795325112867, 0.0, 0.3826834323650898, 0.0],
        "ee",
    ),
    "sat6": (
        "sat6.urdf",
        "sat6.payload.ron",
        [0.0, -1.0, 1.0, 0.0, 1.0, 0.0],
        [0.1, 0.2, -0.1, 0.3, 0.0, -0.2],
        [0.5, -0.5, 0.2, 0.0, 0.1, 0.3],
        [10.0, -5.0, 3.0, 1.0, 0.5, -0.2],
        [0.1, 0.2, 0.3, 0.8, 0.0, 0.6, 0.0],
        "ee",
    ),
    "dual6": (
        "dual6.urdf",
        "dual6.payload.ron",
        [0.1, -0.9, 1.2, 0.0, 0.8, 0.1, -0.2, -1.1, 0.9, 0.3, 0.6, -0.1],
        [0.1, 0.0, -0.1, 0.2, 0.0, 0.1, -0.1, 0.2, 0.0, 0.1, -0.2, 0.0],
        [0.2, 0.1, 0.0, -0.3, 0.0, 0.1, 0.0, 0.2, -0.1, 0.0, 0.1, 0.3],
        [3.0, -2.0, 1.0, 0.5, 0.0, 0.2, -1.0, 2.0, 0.0, 0.5, 0.1, 0.0],
        [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
        "ee_right",
    ),
}

MATRICES = ["H_b", "H_bm", "H_m", "c_b", "c_m", "J_b", "J_m", "J_bm", "J_float", "H_star", "c_star",
            "momentum", "base_twist", "ee_twist", "com"]
DERIVATIVES = ["dtau_star_dq", "dtau_star_dqd", "dqdd_star_dq", "dqdd_star_dqd", "dqdd_star_dtau",
               "dbase_twist_dq", "drnea_dq", "drnea_dv", "rnea_base_acc", "daba_dq", "daba_dv",
               "daba_dtau"]


def csv(v):
    return ",".join(repr(float(x)) for x in v)


@pytest.fixture(scope="module", params=sorted(CASES))
def case(request, cli_json):
    urdf, payload, q, qd, qdd, tau, pose, ee = CASES[request.param]
    doc = cli_json(
        "inspect", "--robot", ROBOTS / urdf, "--payload", ROBOTS / payload,
        f"--q={csv(q)}", f"--qd={csv(qd)}", f"--base-pose={csv(pose)}", "--ee", ee,
        "--derivatives", f"--qdd={csv(qdd)}", f"--tau={csv(tau)}",
    )
    model = ffsm.Model.from_urdf(ROBOTS / urdf, payload=str(ROBOTS / payload))
    return request.param, model, (q, qd, qdd, tau, pose, ee), doc


def test_model_matches_cli(case):
    _, model, (q, *_), doc = case
    assert model.nq == doc["n"] == len(q)
    assert model.joint_names == doc["joint_names"]
    assert_close(model.total_mass, doc["total_mass"], "total_mass")
    p = model.payload
    assert p["link"] == doc["payload"]["link"]
    assert_close(p["mass"], doc["payload"]["mass"], "payload mass")
    assert_close(p["com"], doc["payload"]["com"], "payload com")
    assert_close(p["inertia"], doc["payload"]["inertia"], "payload inertia")
    assert "ee" in model.frames


def test_free_floating_terms_match_cli(case):
    name, model, (q, qd, _, _, pose, ee), doc = case
    t = model.free_floating_terms(np.array(q), qd=np.array(qd), base_pose=np.array(pose), ee=ee)
    d = t.as_dict()
    for key in MATRICES:
        assert_close(getattr(t, key), doc[key], f"{name} {key}")
        assert_close(d[key], doc[key], f"{name} as_dict {key}")
    assert_close(t.kinetic_energy, doc["kinetic_energy"], f"{name} kinetic_energy")
    assert_close(t.ee_position, doc["ee_pose"]["position"], f"{name} ee position")
    assert_close(t.ee_quaternion_wxyz, doc["ee_pose"]["quaternion_wxyz"], f"{name} ee quaternion")
    assert t.H_star.flags["C_CONTIGUOUS"] and t.H_star.dtype == np.float64
    # The identities of paper eq. 4-5 on the returned arrays.
    assert_close(t.H_star, t.H_m + t.H_bm.T @ t.J_bm, f"{name} H* = H_m + H_bm^T J_bm", rtol=1e-10)
    assert_close(t.J_float, t.J_m + t.J_b @ t.J_bm, f"{name} J_float", rtol=1e-10)


def test_derivatives_match_cli(case):
    name, model, (q, qd, qdd, tau, pose, _), doc = case
    d = model.derivatives(q, qd, qdd=qdd, tau=tau, base_pose=pose)
    assert sorted(d) == sorted(DERIVATIVES)
    for key in DERIVATIVES:
        assert_close(d[key], doc[key], f"{name} {key}")
    n = model.nq
    assert d["drnea_dq"].shape == (6 + n, 6 + n) and d["dbase_twist_dq"].shape == (6, n)


def test_strided_lists_and_integers_give_the_same_terms():
    model = ffsm.Model.from_urdf(ROBOTS / "sat6.urdf", ROBOTS / "sat6.payload.ron")
    q = np.array([0.0, -1.0, 1.0, 0.0, 1.0, 0.0])
    ref = model.free_floating_terms(q).H_star
    wide = np.zeros((6, 3))
    wide[:, 1] = q  # a column of a C-ordered array: stride 24 bytes
    strided = wide[:, 1]
    assert not strided.flags["C_CONTIGUOUS"]
    reversed_view = q[::-1].copy()[::-1]
    assert reversed_view.strides[0] < 0
    for x in (strided, reversed_view, list(q), np.asfortranarray(q), q.astype(np.float32).astype(np.float64)):
        np.testing.assert_array_equal(model.free_floating_terms(x).H_star, ref)
    ints = model.free_floating_terms([0, -1, 1, 0, 1, 0]).H_star
    np.testing.assert_array_equal(ints, ref)


def test_with_payload_mass_is_the_validated_builder(cli_json):
    model = ffsm.Model.from_urdf(ROBOTS / "sat6.urdf", ROBOTS / "sat6.payload.ron")
    heavy = model.with_payload_mass(600.0)
    assert heavy.payload["mass"] == 600.0
    assert_close(heavy.total_mass, model.total_mass + 300.0, "total mass")
    assert_close(heavy.payload["inertia"], 2.0 * model.payload["inertia"], "inertia scaled with mass")
    assert model.payload["mass"] == 300.0  # the original is unchanged
    for bad in (0.0, -5.0, float("nan"), float("inf")):
        with pytest.raises(ffsm.ModelError):
            model.with_payload_mass(bad)
    with pytest.raises(ffsm.InputError, match="no payload"):
        ffsm.Model.from_urdf(ROBOTS / "sat6.urdf").with_payload_mass(10.0)


def test_bad_input_raises_typed_errors(tmp_path):
    model = ffsm.Model.from_urdf(ROBOTS / "ffsm7.urdf", ROBOTS / "ffsm7.payload.ron")
    q = np.zeros(7)
    with pytest.raises(ffsm.InputError, match=r"q has shape \(6,\), expected \(7,\)"):
        model.free_floating_terms(np.zeros(6))
    with pytest.raises(ffsm.InputError, match=r"q has shape \(7, 1\)"):
        model.free_floating_terms(np.zeros((7, 1)))
    with pytest.raises(ffsm.InputError, match="qd has shape"):
        model.free_floating_terms(q, qd=np.zeros(8))
    with pytest.raises(ffsm.InputError, match="expected an array of real numbers"):
        model.free_floating_terms(["a"] * 7)
    with pytest.raises(ffsm.DynamicsError, match="q is not finite"):
        model.free_floating_terms(np.full(7, np.nan))
    with pytest.raises(ffsm.DynamicsError, match="qd is not finite"):
        model.free_floating_terms(q, qd=[0, 0, np.inf, 0, 0, 0, 0])
    with pytest.raises(ffsm.DynamicsError, match="tau is not finite"):
        model.derivatives(q, tau=[0, 0, 0, np.nan, 0, 0, 0])
    with pytest.raises(ffsm.InputError, match="unit length"):
        model.free_floating_terms(q, base_pose=[0, 0, 0, 2, 0, 0, 0])
    with pytest.raises(ffsm.InputError, match='no frame "hand"'):
        model.free_floating_terms(q, ee="hand")
    with pytest.raises(ffsm.InputError, match="tau has shape"):
        model.derivatives(q, tau=np.zeros(3))
    with pytest.raises(ffsm.ModelError, match="cannot read"):
        ffsm.Model.from_urdf(tmp_path / "missing.urdf")
    with pytest.raises(ffsm.ModelError, match="cannot read"):
        ffsm.Model.from_urdf(ROBOTS / "ffsm7.urdf", tmp_path / "missing.payload.ron")
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'/><joint name='j' type='revolute'>")
    with pytest.raises(ffsm.ModelError, match="bad.urdf"):
        ffsm.Model.from_urdf(bad)
    for cls in (ffsm.InputError, ffsm.ModelError, ffsm.DynamicsError, ffsm.RiccatiError,
                ffsm.PlanError, ffsm.ReportError):
        assert issubclass(cls, ffsm.FfsmError)
