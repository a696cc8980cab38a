# ffsm.plan and ffsm.capacity against `ffsm plan --json` / `ffsm capacity --json` on sat6 (summary, trajectory, torques, report files), a replay of the plan's torques through ffsm.simulate, the progress callback, and the errors.
import json

import numpy as np
import pytest

import ffsm
from conftest import ROBOTS, ROOT, assert_close

SCENARIO = ROOT / "robots" / "scenarios" / "sat6-move.ron"
# Measured times and the note naming the command differ between two runs of the same plan.
UNTIMED = {"wall_time_s", "controller_time_per_step_s", "front_wall_time_s"}


def strip_times(summary):
    s = {k: v for k, v in summary.items() if k not in UNTIMED}
    if s.get("replan"):
        s["replan"] = {k: v for k, v in s["replan"].items() if k != "wall_time_s"}
    return s


@pytest.fixture(scope="module")
def runs(cli_json, tmp_path_factory):
    cli_dir = tmp_path_factory.mktemp("cli")
    py_dir = tmp_path_factory.mktemp("py") / "report"
    doc = cli_json("plan", SCENARIO, "--out", cli_dir)
    events = []
    res = ffsm.plan(str(SCENARIO), out=py_dir, progress=events.append)
    return doc, cli_dir, res, py_dir, events


def test_plan_summary_matches_cli(runs):
    doc, _, res, py_dir, _ = runs
    assert isinstance(res.summary, dict)
    for key, value in strip_times(res.summary).items():
        assert key in doc, key
        if isinstance(value, float):
            assert_close(value, doc[key], key)
        else:
            assert value == doc[key], key
    assert res.feasible is True and res.summary["constraints_satisfied"] is True
    written = json.loads((py_dir / "summary.json").read_text())
    assert strip_times(written) == strip_times(res.summary)
    assert str(res.report_dir) == str(py_dir)
    assert {"report.md", "summary.json", "trajectory.csv", "torques.csv"} <= set(res.files)


def test_plan_arrays_match_the_cli_csvs(runs):
    _, cli_dir, res, _, _ = runs
    traj = np.loadtxt(cli_dir / "trajectory.csv", delimiter=",", skiprows=1)
    tau = np.loadtxt(cli_dir / "torques.csv", delimiter=",", skiprows=1)
    assert res.trajectory.shape == traj.shape
    assert res.trajectory_columns == (cli_dir / "trajectory.csv").read_text().split("\n")[0].split(",")
    assert res.torques_columns == (cli_dir / "torques.csv").read_text().split("\n")[0].split(",")
    n = (res.trajectory.shape[1] - 20) // 2
    # trajectory.csv holds 13 significant digits: 5e-13 relative at most
    for lo, hi in ((0, 8), (8, 8 + n), (8 + n, 14 + 2 * n)):
        assert_close(res.trajectory[:, lo:hi], traj[:, lo:hi], f"trajectory columns {lo}..{hi}")
    # torques.csv is in the shortest round-trip form: exactly the applied torques
    np.testing.assert_array_equal(res.torques, tau)


def test_plan_torques_replay_in_simulate(runs):
    _, _, res, _, _ = runs
    model = ffsm.Model.from_urdf(ROBOTS / "sat6.urdf", ROBOTS / "sat6.payload.ron")
    n = model.nq
    t = res.trajectory[:, 0]
    dt = t[1] - t[0]
    q0 = res.trajectory[0, 8:8 + n]
    qd0 = res.trajectory[0, 14 + n:14 + 2 * n]
    pose = res.trajectory[0, 1:8]
    steps = len(res.torques)
    replay = ffsm.simulate(model, q0, res.torques, dt, steps * dt, qd0=qd0, base_pose=pose)
    assert replay.shape == res.trajectory.shape
    assert_close(replay[:, 8:8 + n], res.trajectory[:, 8:8 + n], "replayed q", rtol=1e-9)


def test_plan_progress_events(runs):
    events = runs[4]
    kinds = {e["kind"] for e in events}
    assert {"stage", "iteration_done", "step"} <= kinds
    steps = [e for e in events if e["kind"] == "step"]
    assert all(0 <= e["k"] <= e["of"] for e in steps)
    assert any(e["k"] == e["of"] for e in steps)
    assert all(isinstance(e["message"], str) for e in events if e["kind"] != "step")


def test_plan_variants_and_errors(tmp_path):
    light = ffsm.plan(SCENARIO, payload_mass=100.0)
    assert light.report_dir is None and light.files == []
    assert light.summary["scenario"] == "sat6-move"
    with pytest.raises(ffsm.PlanError, match="cannot read"):
        ffsm.plan(tmp_path / "missing.ron")
    bad = tmp_path / "bad.ron"
    bad.write_text("(name: \"x\", robot: ")
    with pytest.raises(ffsm.PlanError, match="bad.ron"):
        ffsm.plan(bad)
    with pytest.raises(ffsm.PlanError, match="payload mass"):
        ffsm.plan(SCENARIO, payload_mass=-1.0)
    with pytest.raises(ffsm.PlanError, match="torque limit"):
        ffsm.plan(SCENARIO, torque_limit=0.0)

    def boom(_event):
        raise RuntimeError("stop here")

    with pytest.raises(RuntimeError, match="stop here"):
        ffsm.plan(SCENARIO, progress=boom)


def test_capacity_matches_cli(cli_json):
    doc = cli_json("capacity", SCENARIO, "--mass-range", "50..1500", "--tol", "100", "--points", "2")
    expected = doc["results"][0]
    rounds = []
    res = ffsm.capacity(SCENARIO, (50.0, 1500.0), tol=100.0, points=2, progress=rounds.append)
    for key in ("capacity", "infeasible_at", "status", "evaluations", "rounds",
                "non_monotone_rounds", "limiting", "torque_limit"):
        assert getattr(res, key) == expected[key], key
    assert res.failures == []
    assert rounds and all(e["kind"] == "round" and e["lo"] < e["hi"] for e in rounds)
    with pytest.raises(ffsm.PlanError, match="mass range"):
        ffsm.capacity(SCENARIO, (100.0, 50.0))
