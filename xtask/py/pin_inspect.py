#!/usr/bin/env python3
"""Pinocchio side of `cargo xtask crosscheck`: the `ffsm inspect` quantities computed
independently with Pinocchio (free-flyer root) and converted to ffsm's conventions.

Usage:
    pin_inspect.py REQUEST.json      -> prints a JSON list, one object per state
    pin_inspect.py --selftest        -> checks the convention conversion on small models

REQUEST.json: {"urdf": path, "ee": frame, "joint_names": [...],
               "payload": null | {"link", "mass", "com", "inertia"} (in the link frame),
               "states": [{"q": [...], "qd": [...],
                           "base_pose": {"position": [...], "quaternion_wxyz": [...]}}]}

Conventions (ffsm, docs/conventions.md) versus Pinocchio
--------------------------------------------------------
ffsm base twist xdot_b = [v_o; w], both in inertial coordinates (v_o: velocity of the
base origin).  Pinocchio's free-flyer velocity is the base twist in the LOCAL base frame:
v_pin_b = [R^T v_o; R^T w].  With T = blockdiag(R, R) and D = blockdiag(T, I_n):

    xdot = D v_pin,   D orthogonal, so D^-1 = D^T.

Kinetic energy is the same number in both coordinates:
    1/2 v_pin^T M v_pin = 1/2 xdot^T D^-T M D^-1 xdot  =>  H_ours = D M D^T.

Generalized forces (power pairing tau_ours . xdot = tau_pin . v_pin):
    tau_ours = D^-T tau_pin = D tau_pin.

Accelerations: ffsm's xddot_b is d/dt [v_o; w] in inertial coordinates.  Differentiating
xdot_b = T v_pin_b with R' = R [w_b]x (w_b = R^T w):
    xddot_b = T ([w_b x v_b; w_b x w_b] + vdot_pin_b) = T (vdot_pin_b + [w_b x v_b; 0]).
So xddot = 0 (the bias term's definition: H xddot + c = tau) corresponds to
    vdot_pin = a0 = [-(w_b x v_b); 0_3; 0_n],
and  c_ours = D * rnea(q, v_pin, a0)   (gravity set to zero: free floating in space).

Jacobians: Pinocchio's frame Jacobian in LOCAL_WORLD_ALIGNED maps v_pin to
[velocity of the frame origin; w], both in world axes, which is ffsm's xdot_e.
    xdot_e = J_lwa v_pin = J_lwa D^T xdot  =>  J_b = J_lwa[:, :6] T^T,  J_m = J_lwa[:, 6:].

Zero total momentum: the first six rows of M v_pin are the system's spatial momentum in the
base frame, so v_pin_b = -M_bb^-1 M_bm qd makes it zero.

Momentum about the inertial origin: computeCentroidalMomentum gives h_G = [p; L_G] about the
centre of mass G in world axes;  L_O = L_G + c x p.

Payload: a pin.Inertia(mass, com, I_com) in the link frame, mapped by that frame's placement
in its parent joint and added to the joint's inertia.

The selftest checks every conversion above against independent identities (finite
differences along an ABA trajectory, closed forms for a single free body, momentum
conservation).
"""

import json
import sys

import numpy as np
import pinocchio as pin


def skew(a):
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def quat_wxyz(R):
    qt = pin.Quaternion(R)
    q = np.array([qt.w, qt.x, qt.y, qt.z])
    return q if q[0] >= 0 else -q


class Robot:
    """A Pinocchio model with ffsm's joint order mapped onto Pinocchio's q/v indices."""

    def __init__(self, model, joint_names, ee):
        model.gravity = pin.Motion.Zero()
        self.model = model
        self.data = model.createData()
        self.n = len(joint_names)
        self.jids = []
        for name in joint_names:
            if not model.existJointName(name):
                raise SystemExit(f"pin_inspect: joint {name!r} not in the Pinocchio model")
            self.jids.append(model.getJointId(name))
        if model.nv != 6 + self.n:
            raise SystemExit(f"pin_inspect: Pinocchio model has nv = {model.nv}, expected {6 + self.n}")
        # velocity index in Pinocchio of ffsm joint i
        self.vidx = [model.joints[j].idx_v for j in self.jids]
        if not model.existFrame(ee):
            raise SystemExit(f"pin_inspect: frame {ee!r} not in the Pinocchio model")
        self.fid = model.getFrameId(ee)

    def add_payload(self, payload):
        if payload is None:
            return
        m = self.model
        fid = m.getFrameId(payload["link"])
        if fid >= len(m.frames):
            raise SystemExit(f"pin_inspect: payload link {payload['link']!r} not found")
        frame = m.frames[fid]
        inertia = pin.Inertia(float(payload["mass"]), np.array(payload["com"], float),
                              np.array(payload["inertia"], float))
        jid = frame.parentJoint
        m.inertias[jid] = m.inertias[jid] + frame.placement.act(inertia)
        self.data = m.createData()

    def q_pin(self, q, base_pos, base_quat_wxyz):
        m = self.model
        qp = pin.neutral(m)
        w, x, y, z = base_quat_wxyz
        qp[:3] = base_pos
        qp[3:7] = np.array([x, y, z, w]) / np.linalg.norm(base_quat_wxyz)
        for i, j in enumerate(self.jids):
            jm = m.joints[j]
            if jm.nq == 1:
                qp[jm.idx_q] = q[i]
            elif jm.nq == 2:  # continuous joint: (cos, sin)
                qp[jm.idx_q] = np.cos(q[i])
                qp[jm.idx_q + 1] = np.sin(q[i])
            else:
                raise SystemExit(f"pin_inspect: joint {j} has nq = {jm.nq}")
        return qp

    def v_pin(self, vb_local, qd):
        v = np.zeros(self.model.nv)
        v[:6] = vb_local
        v[self.vidx] = qd
        return v

    def perm(self):
        """Index list: ffsm generalized velocity order -> Pinocchio v indices."""
        return np.array(list(range(6)) + self.vidx)

    def terms(self, qp, vp):
        """Every ffsm inspect quantity at Pinocchio state (qp, vp), in ffsm's conventions."""
        m, d = self.model, self.data
        P = self.perm()
        pin.forwardKinematics(m, d, qp, vp)
        pin.updateFramePlacements(m, d)
        R = d.oMi[1].rotation  # joint 1 = the free flyer = the base frame
        T = np.zeros((6, 6))
        T[:3, :3] = R
        T[3:, 3:] = R
        D = np.eye(6 + self.n)
        D[:6, :6] = T

        M = pin.crba(m, d, qp)
        M = np.triu(M) + np.triu(M, 1).T
        M = M[np.ix_(P, P)]
        H = D @ M @ D.T

        vb = vp[:3]
        wb = vp[3:6]
        a0 = np.zeros(m.nv)
        a0[:3] = -np.cross(wb, vb)
        tau = pin.rnea(m, d, qp, vp, a0)[P]
        c = D @ tau

        J = pin.computeFrameJacobian(m, d, qp, self.fid, pin.LOCAL_WORLD_ALIGNED)[:, P]
        Jb = J[:, :6] @ T.T
        Jm = J[:, 6:]

        pin.forwardKinematics(m, d, qp, vp)
        pin.updateFramePlacements(m, d)
        oMf = d.oMf[self.fid]
        ee_twist = pin.getFrameVelocity(m, d, self.fid, pin.LOCAL_WORLD_ALIGNED).vector

        com = pin.centerOfMass(m, d, qp)
        hg = pin.computeCentroidalMomentum(m, d, qp, vp)
        p = hg.linear
        L = hg.angular + np.cross(com, p)
        ke = pin.computeKineticEnergy(m, d, qp, vp)

        n = self.n
        Hb, Hbm, Hm = H[:6, :6], H[:6, 6:], H[6:, 6:]
        cb, cm = c[:6], c[6:]
        Jbm = -np.linalg.solve(Hb, Hbm)
        out = {
            "n": n,
            "com": com.tolist(),
            "base_pose": {"position": d.oMi[1].translation.tolist(),
                          "quaternion_wxyz": quat_wxyz(R).tolist()},
            "ee_pose": {"position": oMf.translation.tolist(),
                        "quaternion_wxyz": quat_wxyz(oMf.rotation).tolist()},
            "base_twist": (T @ vp[:6]).tolist(),
            "ee_twist": ee_twist.tolist(),
            "H_b": Hb.tolist(), "H_bm": Hbm.reshape(6, n).tolist(), "H_m": Hm.reshape(n, n).tolist(),
            "c_b": cb.tolist(), "c_m": cm.tolist(),
            "J_b": Jb.tolist(), "J_m": Jm.reshape(6, n).tolist(),
            "J_bm": Jbm.reshape(6, n).tolist(),
            "J_float": (Jm + Jb @ Jbm).reshape(6, n).tolist(),
            "H_star": (Hm - Hbm.T @ np.linalg.solve(Hb, Hbm)).reshape(n, n).tolist(),
            "c_star": (cm - Hbm.T @ np.linalg.solve(Hb, cb)).tolist(),
            "momentum": np.concatenate([p, L]).tolist(),
            "kinetic_energy": float(ke),
            "total_mass": float(sum(I.mass for I in m.inertias)),
        }
        return out

    def zero_momentum_v(self, qp, qd):
        m, d = self.model, self.data
        P = self.perm()
        M = pin.crba(m, d, qp)
        M = np.triu(M) + np.triu(M, 1).T
        M = M[np.ix_(P, P)]
        vb = -np.linalg.solve(M[:6, :6], M[:6, 6:] @ np.asarray(qd, float))
        return self.v_pin(vb, qd)

    def state_terms(self, q, qd, base_pos, base_quat):
        qp = self.q_pin(q, base_pos, base_quat)
        vp = self.zero_momentum_v(qp, qd)
        out = self.terms(qp, vp)
        # scale for the (zero) momentum: the momentum of the joint motion with the base at rest
        hg = pin.computeCentroidalMomentum(self.model, self.data, qp, self.v_pin(np.zeros(6), qd))
        com = pin.centerOfMass(self.model, self.data, qp)
        h0 = np.concatenate([hg.linear, hg.angular + np.cross(com, hg.linear)])
        out["momentum_scale"] = float(np.max(np.abs(h0)))
        return out


def ours_velocity(robot, qp, vp):
    """xdot in ffsm order from a Pinocchio state."""
    pin.forwardKinematics(robot.model, robot.data, qp)
    R = robot.data.oMi[1].rotation
    x = np.zeros(6 + robot.n)
    x[:3] = R @ vp[:3]
    x[3:6] = R @ vp[3:6]
    x[6:] = vp[robot.vidx]
    return x


def selftest():
    rng = np.random.default_rng(7)
    worst = {}

    def check(name, err, tol):
        worst[name] = max(worst.get(name, 0.0), err)
        if not err <= tol:
            raise SystemExit(f"selftest FAILED: {name}: error {err:.3e} > {tol:.1e}")

    # --- 1. a single free body: closed forms -----------------------------------------
    m0 = pin.Model()
    j = m0.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "base")
    mass, cb = 3.0, np.array([0.3, -0.2, 0.5])
    A = rng.standard_normal((3, 3))
    Ic = A @ A.T + np.eye(3)
    m0.appendBodyToJoint(j, pin.Inertia(mass, cb, Ic), pin.SE3.Identity())
    m0.addFrame(pin.Frame("ee", j, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
    r0 = Robot(m0, [], "ee")
    for _ in range(5):
        qp = pin.randomConfiguration(r0.model, -np.ones(7), np.ones(7))
        qp[3:7] /= np.linalg.norm(qp[3:7])
        vp = rng.standard_normal(6)
        t = r0.terms(qp, vp)
        R = pin.Quaternion(qp[3:7]).toRotationMatrix()
        c = R @ cb
        Hexp = np.block([[mass * np.eye(3), -mass * skew(c)],
                         [mass * skew(c), R @ Ic @ R.T - mass * skew(c) @ skew(c)]])
        check("single body H_b closed form", np.max(np.abs(np.array(t["H_b"]) - Hexp)), 1e-12)
        # Newton-Euler with v_o' = 0, w' = 0: the force is p' = m w x (w x c); the moment
        # about the base origin o (a moving point) is L_o' + v_o x p.
        v, w = R @ vp[:3], R @ vp[3:]
        p = mass * (v + np.cross(w, c))
        f = mass * np.cross(w, np.cross(w, c))
        Iw = R @ Ic @ R.T
        # L_o = c x p + Iw w;  d/dt with c' = w x c, v' = 0, w' = 0, Iw' = [w]x Iw - Iw [w]x
        Lo_dot = np.cross(np.cross(w, c), p) + np.cross(c, f) + (skew(w) @ Iw - Iw @ skew(w)) @ w
        n = Lo_dot + np.cross(v, p)
        check("single body c_b closed form", np.max(np.abs(np.array(t["c_b"]) - np.concatenate([f, n]))),
              1e-10)

    # --- 2. a 2-link arm with an offset payload: finite differences -------------------
    m1 = pin.Model()
    jb = m1.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "base")
    m1.appendBodyToJoint(jb, pin.Inertia.Random(), pin.SE3.Identity())
    ax = rng.standard_normal(3)
    j1 = m1.addJoint(jb, pin.JointModelRevoluteUnaligned(ax / np.linalg.norm(ax)),
                     pin.SE3(pin.rpy.rpyToMatrix(0.3, -0.2, 0.9), np.array([0.2, 0.1, 0.5])), "j1")
    m1.appendBodyToJoint(j1, pin.Inertia.Random(), pin.SE3.Identity())
    j2 = m1.addJoint(j1, pin.JointModelRY(), pin.SE3(np.eye(3), np.array([0.0, 0.0, 1.0])), "j2")
    m1.appendBodyToJoint(j2, pin.Inertia.Random(), pin.SE3.Identity())
    m1.addFrame(pin.Frame("link2", j2, pin.SE3.Identity(), pin.FrameType.BODY))
    m1.addFrame(pin.Frame("ee", j2, pin.SE3(pin.rpy.rpyToMatrix(0.1, 0.2, 0.3),
                                            np.array([0.1, 0.0, 0.8])), pin.FrameType.OP_FRAME))
    r1 = Robot(m1, ["j1", "j2"], "ee")
    r1.add_payload({"link": "link2", "mass": 5.0, "com": [0.1, 0.2, 0.9],
                    "inertia": [[2.0, 0.1, 0.0], [0.1, 1.0, 0.0], [0.0, 0.0, 1.5]]})
    tau_j = np.array([0.7, -0.4])
    h = 1e-5
    for _ in range(5):
        qp = pin.randomConfiguration(r1.model, -np.ones(r1.model.nq), np.ones(r1.model.nq))
        qp[3:7] /= np.linalg.norm(qp[3:7])
        vp = rng.standard_normal(r1.model.nv)
        t = r1.terms(qp, vp)
        H = np.block([[np.array(t["H_b"]), np.array(t["H_bm"])],
                      [np.array(t["H_bm"]).T, np.array(t["H_m"])]])
        c = np.array(t["c_b"] + t["c_m"])
        xd = ours_velocity(r1, qp, vp)
        # kinetic energy identity
        check("KE = 1/2 xdot^T H xdot", abs(0.5 * xd @ H @ xd - t["kinetic_energy"]) /
              t["kinetic_energy"], 1e-12)
        # free-floating motion under joint torques: ABA in Pinocchio, then
        # H xddot + c = [0; tau] with xddot by central differences of ours_velocity
        tau_pin = np.zeros(r1.model.nv)
        tau_pin[r1.vidx] = tau_j

        def flow(qp0, vp0, dt):
            # one RK4 step of Pinocchio's dynamics (enough accuracy for a central difference)
            def f(qq, vv):
                return vv, pin.aba(r1.model, r1.data, qq, vv, tau_pin).copy()
            k1v, k1a = f(qp0, vp0)
            k2v, k2a = f(pin.integrate(r1.model, qp0, k1v * dt / 2), vp0 + k1a * dt / 2)
            k3v, k3a = f(pin.integrate(r1.model, qp0, k2v * dt / 2), vp0 + k2a * dt / 2)
            k4v, k4a = f(pin.integrate(r1.model, qp0, k3v * dt), vp0 + k3a * dt)
            return (pin.integrate(r1.model, qp0, (k1v + 2 * k2v + 2 * k3v + k4v) * dt / 6),
                    vp0 + (k1a + 2 * k2a + 2 * k3a + k4a) * dt / 6)

        qf, vf = flow(qp, vp, h)
        qb, vb = flow(qp, vp, -h)
        xdd = (ours_velocity(r1, qf, vf) - ours_velocity(r1, qb, vb)) / (2 * h)
        res = H @ xdd + c - np.concatenate([np.zeros(6), tau_j])
        check("H xddot + c = [0; tau] (finite differences)", np.max(np.abs(res)) /
              max(np.max(np.abs(c)), 1.0), 1e-7)
        # J_b, J_m against finite differences of the ee pose along the same flow
        pin.forwardKinematics(r1.model, r1.data, qf)
        pin.updateFramePlacements(r1.model, r1.data)
        Mf = pin.SE3(r1.data.oMf[r1.fid])
        pin.forwardKinematics(r1.model, r1.data, qb)
        pin.updateFramePlacements(r1.model, r1.data)
        Mb = pin.SE3(r1.data.oMf[r1.fid])
        vlin = (Mf.translation - Mb.translation) / (2 * h)
        # world-frame angular velocity: log(R_f R_b^T) / 2h
        wv = pin.log3(Mf.rotation @ Mb.rotation.T) / (2 * h)
        J = np.hstack([np.array(t["J_b"]), np.array(t["J_m"])])
        check("xdot_e = J_b xdot_b + J_m qdot (finite differences)",
              np.max(np.abs(J @ xd - np.concatenate([vlin, wv]))), 1e-7)
        check("ee_twist = J xdot", np.max(np.abs(J @ xd - np.array(t["ee_twist"]))), 1e-12)
        # momentum about O: p = m * d(com)/dt, and conservation along the free flow
        pin.centerOfMass(r1.model, r1.data, qf)
        cf = r1.data.com[0].copy()
        pin.centerOfMass(r1.model, r1.data, qb)
        cbk = r1.data.com[0].copy()
        mt = t["total_mass"]
        check("p = m dcom/dt", np.max(np.abs(mt * (cf - cbk) / (2 * h) - np.array(t["momentum"][:3]))), 1e-7)
        tf = r1.terms(qf, vf)
        tb = r1.terms(qb, vb)
        check("momentum about O conserved (joint torques are internal)",
              np.max(np.abs(np.array(tf["momentum"]) - np.array(tb["momentum"]))), 1e-9)
        # momentum = [[H_b, H_bm]] xdot expressed about O: the base rows of H give the momentum
        # about the base origin in world axes; shift it to O
        hb = np.hstack([np.array(t["H_b"]), np.array(t["H_bm"])]) @ xd
        po = qp[:3]
        hO = np.concatenate([hb[:3], hb[3:] + np.cross(po, hb[:3])])
        check("[H_b H_bm] xdot shifted to O = momentum", np.max(np.abs(hO - np.array(t["momentum"]))), 1e-10)
        # zero-momentum base twist
        z = r1.state_terms([0.3, -0.5], [0.4, 0.9], qp[:3], [qp[6], qp[3], qp[4], qp[5]])
        check("zero momentum", np.max(np.abs(np.array(z["momentum"]))) / z["momentum_scale"], 1e-12)
    for k, v in worst.items():
        print(f"  {k:<58} worst {v:.3e}")
    print("selftest passed")


def main():
    if len(sys.argv) == 2 and sys.argv[1] == "--selftest":
        selftest()
        return
    if len(sys.argv) != 2:
        raise SystemExit(__doc__)
    with open(sys.argv[1]) as f:
        req = json.load(f)
    model = pin.buildModelFromUrdf(req["urdf"], pin.JointModelFreeFlyer())
    robot = Robot(model, req["joint_names"], req["ee"])
    robot.add_payload(req.get("payload"))
    out = []
    for s in req["states"]:
        bp = s["base_pose"]
        out.append(robot.state_terms(np.array(s["q"], float), np.array(s["qd"], float),
                                     np.array(bp["position"], float), np.array(bp["quaternion_wxyz"], float)))
    json.dump(out, sys.stdout)


if __name__ == "__main__":
    main()
