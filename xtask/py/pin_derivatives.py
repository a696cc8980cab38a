#!/usr/bin/env python3
"""Pinocchio side of the derivatives part of `cargo xtask crosscheck`: ffsm-dynamics'
`rnea_derivatives` / `aba_derivatives` against Pinocchio's `computeRNEADerivatives` /
`computeABADerivatives` (free-flyer root), mapped into ffsm's conventions.

Usage:
    pin_derivatives.py REQUEST.json   -> prints one JSON object (the measured errors)

REQUEST.json: {"urdf", "ee", "joint_names", "payload" (as in pin_inspect.py),
               "fd_step_q": h_q, "fd_step_v": h_v,
               "states": [{"base_pose": {"position": [3], "quaternion_wxyz": [4]},
                           "base_twist": [v_o; w] (6, Sigma_I), "base_acc": [a_o; wdot] (6),
                           "q", "qd", "qdd", "tau" (n each), "base_wrench": [f; m] (6),
                           "ffsm": {"rnea": [F_b; tau] (6+n), "aba": [xdd_b; qdd] (6+n),
                                    "drnea_dq", "drnea_dv", "mass",
                                    "daba_dq", "daba_dv", "daba_dtau": (6+n) x (6+n)}}]}

ffsm's matrices: rows are output components, columns input components; configuration
columns [dp; dtheta; q] (left tangent of the base pose in Sigma_I: p <- p + dp,
R <- exp([dtheta]x) R), velocity columns [v_o; w; qd] (Sigma_I), accelerations
xdd_b = d/dt [v_o; w], forces [F_b; tau] (base wrench at the base origin, Sigma_I axes).

The map from ffsm's variables to Pinocchio's (base rows first, joints in ffsm order; the
permutation to Pinocchio's velocity indices is pin_inspect.Robot.perm):

    D = blockdiag(R, R, I_n)
    v_pin = [R^T v_o; R^T w; qd] = D^T xd
    a_pin = [R^T a_o - w_l x v_l; R^T wdot; qdd]      (v_l = R^T v_o, w_l = R^T w)
    tau_pin = D^T [F_b; tau]
    configuration tangent: q_pin (+) [rho; phi; dq] = (p + R rho, R exp([phi]x), q + dq) to
    first order, so rho = R^T dp, phi = R^T dtheta.

Inverse dynamics, f(x) = D(R) rnea_pin(q_pin, v_pin, a_pin); the chain rule gives

    d f/d x_c = D (dtau_dq D^T + dtau_dv dv_pin/dx_c + M da_pin/dx_c) + dD/dx_c tau_pin
    d f/d xd  = D (dtau_dv D^T + M da_pin/dxd)
    d f/d xdd = D M D^T

with, in the dtheta columns (all other configuration columns zero),
    dv_pin/dtheta = [R^T [v_o]x; R^T [w]x; 0],
    da_pin/dtheta = [R^T [a_o + v_o x w]x; R^T [wdot]x; 0],
    dD/dtheta tau_pin = [-[F_b,lin]x; -[F_b,ang]x; 0],
and in the base velocity columns da_pin/d[v_o, w] = [[-R^T [w]x, R^T [v_o]x]; 0; 0].

Forward dynamics, g(x) = D(R) (aba_pin(q_pin, v_pin, tau_pin) + b(v_pin)) with
b = [w_l x v_l; 0; 0] (so that xdd_b = [R (a_l + w_l x v_l); R wdot_l]):

    d g/d x_c = D (ddq_dq D^T + (ddq_dv + db/dv) dv_pin/dx_c + Minv dtau_pin/dx_c)
                + dD/dx_c (a_pin + b)
    d g/d xd  = D (ddq_dv + db/dv) D^T
    d g/d [F_b; tau] = D Minv D^T

with db/d[v_l, w_l] = [[w_l]x, -[v_l]x] in the linear base rows,
dtau_pin/dtheta = [R^T [F_b,lin]x; R^T [F_b,ang]x; 0] and
dD/dtheta (a_pin + b) = [-[xdd_b,lin]x; -[xdd_b,ang]x; 0].  docs/crosscheck.md derives each
piece.

Glue self-check: the same functions f and g, built from Pinocchio's plain `rnea` and `aba`
in ffsm's variables, are differentiated by fourth-order central differences along ffsm's
own perturbations (left exponential of the base attitude, every other input directly);
the mapped analytical matrices must match them to the looser glue tolerance, so that a
disagreement with ffsm is attributable to ffsm and not to the mapping.

Output: {"n", "quantities": {name: {"per_state": [...], "scale": [...],
"worst": {"state", "row", "col", "ffsm", "pin"}, "glue_per_state": [...] | null}}}, where
per_state is max|ffsm - pin| / max|pin| in each state and glue_per_state is
max|pin mapped - central differences| / max|pin mapped|.
"""

import json
import sys

import numpy as np
import pinocchio as pin

from pin_inspect import Robot, skew

MATRICES = ["drnea_dq", "drnea_dv", "mass", "daba_dq", "daba_dv", "daba_dtau"]
VALUES = ["rnea", "aba"]


def sym(m):
    """The full symmetric matrix from Pinocchio's (possibly upper-triangular) storage."""
    m = np.array(m, float)
    return np.triu(m) + np.triu(m, 1).T


class Glue:
    """ffsm's variables <-> Pinocchio's, for one robot (rows/columns in ffsm's joint order)."""

    def __init__(self, robot):
        self.r = robot
        self.m = robot.model
        self.d = robot.data
        self.P = robot.perm()
        self.N = 6 + robot.n
        self.ix = np.ix_(self.P, self.P)

    def q_pin(self, pos, R, q):
        qp = self.r.q_pin(q, pos, [1.0, 0.0, 0.0, 0.0])
        qp[3:7] = pin.Quaternion(R).coeffs()
        qp[3:7] /= np.linalg.norm(qp[3:7])
        return qp

    def to_pin(self, x):
        """An ffsm-ordered (6+n) vector scattered to Pinocchio's velocity indices."""
        out = np.zeros(self.m.nv)
        out[self.P] = x
        return out

    def D(self, R):
        d = np.eye(self.N)
        d[:3, :3] = R
        d[3:6, 3:6] = R
        return d

    def v_a_pin(self, R, xd, qd, xdd, qdd):
        """Pinocchio's (v, a) in ffsm order from ffsm's base twist and acceleration."""
        vl, wl = R.T @ xd[:3], R.T @ xd[3:]
        v = np.concatenate([vl, wl, qd])
        a = np.concatenate([R.T @ xdd[:3] - np.cross(wl, vl), R.T @ xdd[3:], qdd])
        return v, a

    # --- the two functions in ffsm's variables, from Pinocchio's plain algorithms ----------
    def rnea(self, pos, R, q, xd, qd, xdd, qdd):
        v, a = self.v_a_pin(R, xd, qd, xdd, qdd)
        tau = pin.rnea(self.m, self.d, self.q_pin(pos, R, q), self.to_pin(v), self.to_pin(a))
        return self.D(R) @ np.asarray(tau)[self.P]

    def aba(self, pos, R, q, xd, qd, tau, fb):
        D = self.D(R)
        v, _ = self.v_a_pin(R, xd, qd, np.zeros(6), np.zeros(self.r.n))
        tp = D.T @ np.concatenate([fb, tau])
        a = np.asarray(pin.aba(self.m, self.d, self.q_pin(pos, R, q), self.to_pin(v),
                               self.to_pin(tp)))[self.P].copy()
        a[:3] += np.cross(v[3:6], v[:3])
        return D @ a

    # --- Pinocchio's analytical derivatives mapped to ffsm's conventions -------------------
    def rnea_derivatives(self, pos, R, q, xd, qd, xdd, qdd):
        N, ix, Rt = self.N, self.ix, R.T
        D = self.D(R)
        vo, w, ao, wd = xd[:3], xd[3:], xdd[:3], xdd[3:]
        v, a = self.v_a_pin(R, xd, qd, xdd, qdd)
        qp, vp, ap = self.q_pin(pos, R, q), self.to_pin(v), self.to_pin(a)
        dq, dv, M = pin.computeRNEADerivatives(self.m, self.d, qp, vp, ap)
        dq, dv, M = np.array(dq)[ix], np.array(dv)[ix], sym(M)[ix]
        tau = D @ np.asarray(pin.rnea(self.m, self.d, qp, vp, ap))[self.P]

        dv_dxc = np.zeros((N, N))
        dv_dxc[:3, 3:6] = Rt @ skew(vo)
        dv_dxc[3:6, 3:6] = Rt @ skew(w)
        da_dxc = np.zeros((N, N))
        da_dxc[:3, 3:6] = Rt @ skew(ao + np.cross(vo, w))
        da_dxc[3:6, 3:6] = Rt @ skew(wd)
        dD_tau = np.zeros((N, N))
        dD_tau[:3, 3:6] = -skew(tau[:3])
        dD_tau[3:6, 3:6] = -skew(tau[3:6])
        da_dxd = np.zeros((N, N))
        da_dxd[:3, :3] = -Rt @ skew(w)
        da_dxd[:3, 3:6] = Rt @ skew(vo)

        return tau, {
            "drnea_dq": D @ (dq @ D.T + dv @ dv_dxc + M @ da_dxc) + dD_tau,
            "drnea_dv": D @ (dv @ D.T + M @ da_dxd),
            "mass": D @ M @ D.T,
        }

    def aba_derivatives(self, pos, R, q, xd, qd, tau, fb):
        N, ix, Rt = self.N, self.ix, R.T
        D = self.D(R)
        vo, w = xd[:3], xd[3:]
        v, _ = self.v_a_pin(R, xd, qd, np.zeros(6), np.zeros(self.r.n))
        vl, wl = v[:3], v[3:6]
        force = np.concatenate([fb, tau])
        qp, vp, tp = self.q_pin(pos, R, q), self.to_pin(v), self.to_pin(D.T @ force)
        dq, dv, Minv = pin.computeABADerivatives(self.m, self.d, qp, vp, tp)
        dq, dv, Minv = np.array(dq)[ix], np.array(dv)[ix], sym(Minv)[ix]
        a = np.asarray(pin.aba(self.m, self.d, qp, vp, tp))[self.P].copy()
        a[:3] += np.cross(wl, vl)
        xdd = D @ a

        db_dv = np.zeros((N, N))
        db_dv[:3, :3] = skew(wl)
        db_dv[:3, 3:6] = -skew(vl)
        dv_dxc = np.zeros((N, N))
        dv_dxc[:3, 3:6] = Rt @ skew(vo)
        dv_dxc[3:6, 3:6] = Rt @ skew(w)
        dtau_dxc = np.zeros((N, N))
        dtau_dxc[:3, 3:6] = Rt @ skew(fb[:3])
        dtau_dxc[3:6, 3:6] = Rt @ skew(fb[3:])
        dD_acc = np.zeros((N, N))
        dD_acc[:3, 3:6] = -skew(xdd[:3])
        dD_acc[3:6, 3:6] = -skew(xdd[3:6])

        return xdd, {
            "daba_dq": D @ (dq @ D.T + (dv + db_dv) @ dv_dxc + Minv @ dtau_dxc) + dD_acc,
            "daba_dv": D @ (dv + db_dv) @ D.T,
            "daba_dtau": D @ Minv @ D.T,
        }


def central(f, cols, h):
    """Fourth-order central differences (8(f(h) - f(-h)) - (f(2h) - f(-2h))) / 12h of
    f(column, step), column by column."""
    out = []
    for c in range(cols):
        d1 = f(c, h) - f(c, -h)
        d2 = f(c, 2 * h) - f(c, -2 * h)
        out.append((8 * d1 - d2) / (12 * h))
    return np.array(out).T


def finite_differences(g, s, hq, hv):
    """The six matrices by central differences of g.rnea / g.aba in ffsm's variables: step hq
    along the configuration, hv along velocities, accelerations and forces (in which both
    functions are polynomials of degree at most two, so that the stencil is exact there and a
    long step only reduces rounding)."""
    N = g.N
    pos, R, q = s["pos"], s["R"], s["q"]
    xd, qd, xdd, qdd, tau, fb = s["xd"], s["qd"], s["xdd"], s["qdd"], s["tau"], s["fb"]

    def conf(c, e):
        """The configuration moved by e along column c of [dp; dtheta; q]."""
        p2, R2, q2 = pos.copy(), R, q.copy()
        if c < 3:
            p2[c] += e
        elif c < 6:
            R2 = pin.exp3(e * np.eye(3)[c - 3]) @ R
        else:
            q2[c - 6] += e
        return p2, R2, q2

    def bump(x, c, e, lo):
        """x moved by e in column c if c falls in [lo, lo + len(x))."""
        y = x.copy()
        if lo <= c < lo + len(x):
            y[c - lo] += e
        return y

    out = {}
    out["drnea_dq"] = central(lambda c, e: g.rnea(*conf(c, e), xd, qd, xdd, qdd), N, hq)
    out["drnea_dv"] = central(
        lambda c, e: g.rnea(pos, R, q, bump(xd, c, e, 0), bump(qd, c, e, 6), xdd, qdd), N, hv)
    out["mass"] = central(
        lambda c, e: g.rnea(pos, R, q, xd, qd, bump(xdd, c, e, 0), bump(qdd, c, e, 6)), N, hv)
    out["daba_dq"] = central(lambda c, e: g.aba(*conf(c, e), xd, qd, tau, fb), N, hq)
    out["daba_dv"] = central(
        lambda c, e: g.aba(pos, R, q, bump(xd, c, e, 0), bump(qd, c, e, 6), tau, fb), N, hv)
    out["daba_dtau"] = central(
        lambda c, e: g.aba(pos, R, q, xd, qd, bump(tau, c, e, 6), bump(fb, c, e, 0)), N, hv)
    return out


def rel(a, b):
    """max|a - b| / max|b| (b's scale 1 where b is zero) and b's scale."""
    scale = float(np.max(np.abs(b)))
    diff = float(np.max(np.abs(a - b)))
    return diff / (scale if scale > 0 else 1.0), scale


def main():
    if len(sys.argv) != 2:
        raise SystemExit(__doc__)
    with open(sys.argv[1]) as f:
        req = json.load(f)
    model = pin.buildModelFromUrdf(req["urdf"], pin.JointModelFreeFlyer())
    robot = Robot(model, req["joint_names"], req["ee"])
    robot.add_payload(req.get("payload"))
    g = Glue(robot)
    hq, hv = float(req["fd_step_q"]), float(req["fd_step_v"])
    names = VALUES + MATRICES
    res = {k: {"per_state": [], "scale": [], "glue_per_state": [] if k in MATRICES else None,
               "worst": None} for k in names}
    for i, st in enumerate(req["states"]):
        bp = st["base_pose"]
        wxyz = np.array(bp["quaternion_wxyz"], float)
        wxyz /= np.linalg.norm(wxyz)
        s = {
            "pos": np.array(bp["position"], float),
            "R": pin.Quaternion(np.array([wxyz[1], wxyz[2], wxyz[3], wxyz[0]])).toRotationMatrix(),
            "q": np.array(st["q"], float), "qd": np.array(st["qd"], float),
            "qdd": np.array(st["qdd"], float), "tau": np.array(st["tau"], float),
            "xd": np.array(st["base_twist"], float), "xdd": np.array(st["base_acc"], float),
            "fb": np.array(st["base_wrench"], float),
        }
        args_r = (s["pos"], s["R"], s["q"], s["xd"], s["qd"], s["xdd"], s["qdd"])
        args_a = (s["pos"], s["R"], s["q"], s["xd"], s["qd"], s["tau"], s["fb"])
        fr, mr = g.rnea_derivatives(*args_r)
        fa, ma = g.aba_derivatives(*args_a)
        pins = {"rnea": fr, "aba": fa, **mr, **ma}
        fd = finite_differences(g, s, hq, hv)
        ours = st["ffsm"]
        for k in names:
            a = np.array(ours[k], float)
            b = pins[k]
            if a.shape != b.shape:
                raise SystemExit(f"pin_derivatives: {k}: ffsm {a.shape}, pinocchio {b.shape}")
            e, scale = rel(a, b)
            r = res[k]
            if r["worst"] is None or not e <= max(r["per_state"]):
                flat = int(np.argmax(np.abs(a - b)))
                row, col = np.unravel_index(flat, a.shape) if a.ndim == 2 else (flat, None)
                r["worst"] = {"state": i, "row": int(row),
                              "col": None if col is None else int(col),
                              "ffsm": float(a.flat[flat]), "pin": float(b.flat[flat])}
            r["per_state"].append(e)
            r["scale"].append(scale)
            if k in MATRICES:
                r["glue_per_state"].append(rel(fd[k], b)[0])
    json.dump({"n": robot.n, "quantities": res}, sys.stdout)


if __name__ == "__main__":
    main()
