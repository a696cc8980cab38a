# ffsm.care and ffsm.lyapunov: known solutions, residuals checked in numpy, a CARE on the paper robot's H*, and the errors of bad or unstabilizable input.
import numpy as np
import pytest

import ffsm
from conftest import ROBOTS, assert_close


def care_residual(a, b, q, r, x):
    g = b @ np.linalg.solve(r, b.T)
    res = a.T @ x + x @ a - x @ g @ x + q
    return np.abs(res).sum(axis=0).max() / (
        np.abs(q).sum(axis=0).max() + np.abs(a.T @ x + x @ a).sum(axis=0).max()
        + np.abs(x @ g @ x).sum(axis=0).max())


def test_double_integrator_has_the_known_solution():
    s = ffsm.care([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], np.eye(2), [[1.0]])
    r3 = np.sqrt(3.0)
    assert_close(s.x, [[r3, 1.0], [1.0, r3]], "X")
    assert s.relative_residual < 1e-14
    assert s.closed_loop_max_real < 0
    assert s.method in ("sda", "schur")
    np.testing.assert_array_equal(s.x, s.x.T)


def test_care_on_the_paper_robot_linearization():
    model = ffsm.Model.from_urdf(ROBOTS / "ffsm7.urdf", ROBOTS / "ffsm7.payload.ron")
    q_ini = np.radians([-20.0, 0.0, -10.0, -140.0, 110.0, 155.0, 70.0])
    h = model.free_floating_terms(q_ini).H_star
    n = model.nq
    a = np.block([[np.zeros((n, n)), np.eye(n)], [np.zeros((n, n)), np.zeros((n, n))]])
    b = np.vstack([np.zeros((n, n)), np.linalg.inv(h)])
    q = np.diag([1e6] * n + [1e3] * n)
    r = np.eye(n)
    s = ffsm.care(a, b, q, r)
    assert care_residual(a, b, q, r, s.x) < 1e-10
    assert s.relative_residual < 1e-10
    closed = a - b @ np.linalg.solve(r, b.T) @ s.x
    assert np.max(np.linalg.eigvals(closed).real) < 0
    assert_close(np.max(np.linalg.eigvals(closed).real), s.closed_loop_max_real, "max Re", rtol=1e-6)


def test_lyapunov_residual():
    rng = np.random.default_rng(7)
    a = rng.standard_normal((5, 5)) - 6.0 * np.eye(5)
    m = rng.standard_normal((5, 5))
    q = m @ m.T
    x = ffsm.lyapunov(a, q)
    assert np.abs(a.T @ x + x @ a + q).max() <= 1e-12 * np.abs(q).max()
    # a transposed (Fortran-ordered, non-C-contiguous) view gives the same answer
    x2 = ffsm.lyapunov(np.ascontiguousarray(a.T).T, q)
    np.testing.assert_allclose(x2, x, rtol=0, atol=1e-15 * np.abs(x).max())


def test_riccati_errors():
    a = np.eye(2)  # unstable, and B cannot reach the second state
    with pytest.raises(ffsm.RiccatiError, match="stabiliz"):
        ffsm.care(a, [[1.0], [0.0]], np.eye(2), [[1.0]])
    with pytest.raises(ffsm.RiccatiError, match="dimension mismatch"):
        ffsm.care(np.zeros((2, 2)), np.zeros((3, 1)), np.eye(2), [[1.0]])
    with pytest.raises(ffsm.RiccatiError):
        ffsm.care([[np.nan, 0.0], [0.0, 0.0]], [[0.0], [1.0]], np.eye(2), [[1.0]])
    with pytest.raises(ffsm.InputError, match="a has shape"):
        ffsm.care(np.zeros(4), [[0.0], [1.0]], np.eye(2), [[1.0]])
    with pytest.raises(ffsm.RiccatiError):
        ffsm.lyapunov(np.zeros((2, 3)), np.eye(2))
