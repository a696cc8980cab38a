# ffsm.simulate against `ffsm simulate` (same traj.csv numbers), and its errors on bad schedules, steps and durations.
import numpy as np
import pytest

import ffsm
from conftest import ROBOTS, assert_close


def test_simulate_matches_cli(cli, tmp_path):
    model = ffsm.Model.from_urdf(ROBOTS / "sat6.urdf", ROBOTS / "sat6.payload.ron")
    n = model.nq
    q0 = [0.0, -1.0, 1.0, 0.0, 1.0, 0.0]
    qd0 = [0.1, 0.0, -0.1, 0.0, 0.2, 0.0]
    pose = [0.5, 0.0, -0.2, 0.8, 0.6, 0.0, 0.0]
    torques = np.array([[0.0, 20.0, -10.0, 5.0, 1.0, 0.5, 0.2],
                        [0.25, -15.0, 10.0, 0.0, -1.0, 0.0, 0.1]])
    csv_in = tmp_path / "torques.csv"
    csv_in.write_text("t," + ",".join(f"tau{i + 1}" for i in range(n)) + "\n"
                      + "".join(",".join(repr(float(x)) for x in row) + "\n" for row in torques))
    out = tmp_path / "traj.csv"
    cli("simulate", "--robot", ROBOTS / "sat6.urdf", "--payload", ROBOTS / "sat6.payload.ron",
        "--q0=" + ",".join(map(repr, q0)), "--qd0=" + ",".join(map(repr, qd0)),
        "--base-pose=" + ",".join(map(repr, pose)), "--torques", csv_in,
        "--dt", "0.01", "--duration", "0.5", "--out", out)
    header = out.read_text().splitlines()[0].split(",")
    expected = np.loadtxt(out, delimiter=",", skiprows=1)
    traj = ffsm.simulate(model, np.array(q0), torques, 0.01, 0.5, qd0=qd0, base_pose=pose)
    assert header == ffsm.traj_columns(n)
    assert traj.shape == (51, 20 + 2 * n)
    assert_close(traj, expected, "traj")
    # every column group on its own scale (momentum is rounding-level)
    for lo, hi in ((0, 1), (1, 8), (8, 8 + n), (8 + n, 14 + n), (14 + n, 14 + 2 * n)):
        assert_close(traj[:, lo:hi], expected[:, lo:hi], f"columns {header[lo]}..{header[hi - 1]}")
    # strided torques (every other column of a wider array) give the same run
    wide = np.zeros((2, 2 * (n + 1)))
    wide[:, ::2] = torques
    np.testing.assert_array_equal(
        ffsm.simulate(model, q0, wide[:, ::2], 0.01, 0.5, qd0=qd0, base_pose=pose), traj)


def test_simulate_errors():
    model = ffsm.Model.from_urdf(ROBOTS / "sat6.urdf")
    q0 = np.zeros(6)
    ok = np.zeros((1, 7))
    with pytest.raises(ffsm.InputError, match=r"torques has shape \(1, 6\), expected \(rows, 7\)"):
        ffsm.simulate(model, q0, np.zeros((1, 6)), 0.01, 0.1)
    with pytest.raises(ffsm.InputError, match="row 0: the first row must be at t = 0"):
        ffsm.simulate(model, q0, [[0.1] + [0.0] * 6], 0.01, 0.1)
    with pytest.raises(ffsm.InputError, match="row 1: times must increase strictly"):
        ffsm.simulate(model, q0, [[0.0] * 7, [0.0] * 7], 0.01, 0.1)
    with pytest.raises(ffsm.InputError, match="not finite"):
        ffsm.simulate(model, q0, [[0.0, np.nan] + [0.0] * 5], 0.01, 0.1)
    with pytest.raises(ffsm.DynamicsError, match="time step"):
        ffsm.simulate(model, q0, ok, 0.0, 0.1)
    with pytest.raises(ffsm.DynamicsError, match="whole number of steps"):
        ffsm.simulate(model, q0, ok, 0.03, 0.1)
    with pytest.raises(ffsm.DynamicsError, match="q0 is not finite|q is not finite"):
        ffsm.simulate(model, [np.nan] * 6, ok, 0.01, 0.1)
    with pytest.raises(ffsm.InputError, match="q0 has shape"):
        ffsm.simulate(model, np.zeros(5), ok, 0.01, 0.1)
