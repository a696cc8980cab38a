# Quick start of the ffsm Python bindings (the README's example): the paper's robot, H* at its initial joint angles, a CARE on the linearized reduced dynamics, and a plan of the sat6 scenario.
#
# Run from anywhere after `python -m pip install ./crates/ffsm-py`:
#     python examples/python/quickstart.py
import json
import pathlib

import numpy as np

import ffsm

root = pathlib.Path(__file__).resolve().parents[2]

# The paper's 7-DOF arm on a 75 t base with its 25 t payload.
model = ffsm.Model.from_urdf(root / "robots/ffsm7.urdf", payload=root / "robots/ffsm7.payload.ron")
q_ini = np.radians([-20.0, 0.0, -10.0, -140.0, 110.0, 155.0, 70.0])  # robots/scenarios/paper-7dof.ron
terms = model.free_floating_terms(q_ini)  # base at the origin, at rest, zero momentum
print(f"{model.name}: n = {model.nq}, total mass {model.total_mass} kg")
print("H_star at q_ini =", json.dumps(terms.H_star.tolist()))

# A CARE on the reduced dynamics linearized at rest: x = [q; qd], qdd = H*^-1 tau.
n = model.nq
a = np.block([[np.zeros((n, n)), np.eye(n)], [np.zeros((n, n)), np.zeros((n, n))]])
b = np.vstack([np.zeros((n, n)), np.linalg.inv(terms.H_star)])
sol = ffsm.care(a, b, np.diag([1e6] * n + [1e3] * n), np.eye(n))
print(f"CARE: relative residual {sol.relative_residual:.3e}, closed loop max Re {sol.closed_loop_max_real:.6e}")

# A plan: sat6 swinging a 300 kg payload (about a tenth of a second).
res = ffsm.plan(root / "robots/scenarios/sat6-move.ron")
keys = ["constraints_satisfied", "iterations", "max_torque_actual", "max_ee_position_error"]
print("plan summary:", json.dumps({k: res.summary[k] for k in keys}))
print(f"trajectory {res.trajectory.shape} (columns {res.trajectory_columns[:4]}...), torques {res.torques.shape}")
