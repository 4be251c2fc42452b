#!/usr/bin/env python3
"""Reference dynamics from Pinocchio (an independent rigid-body library) for tests/pinocchio_reference.rs.

Usage: pip install pin==4.1.0 && python3 scripts/make_pinocchio_fixtures.py
Writes tests/fixtures/pinocchio_<robot>.json for lwr4, planar4r, tests/fixtures/skewed_tree.urdf and
tests/fixtures/prismatic_tree.urdf: at seeded
random states, M (CRBA), g, C(q,q̇)q̇ + g, RNEA τ(q,q̇,q̈), the LOCAL_WORLD_ALIGNED Jacobian of frame `ee`, its
classical acceleration at q̈ = 0 (J̇q̇), the placement of `ee` and the reflected mass along +x from M and J. Joint values are listed in Pinocchio's joint
order with joint names, so the test can map them; continuous joints use Pinocchio's (cos, sin) coordinates here
and a plain angle in the fixture. Gravity is read from the tsbench <gravity> element (Pinocchio ignores it).
"""
import json, os, re
import numpy as np
import pinocchio as pin

root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
robots = {
    "lwr4": os.path.join(root, "experiments", "robots", "lwr4.urdf"),
    "planar4r": os.path.join(root, "experiments", "robots", "planar4r.urdf"),
    "skewed_tree": os.path.join(root, "tests", "fixtures", "skewed_tree.urdf"),
    "prismatic_tree": os.path.join(root, "tests", "fixtures", "prismatic_tree.urdf"),
    "panda": os.path.join(root, "experiments", "robots", "panda.urdf"),
    "xarm7": os.path.join(root, "experiments", "robots", "xarm7.urdf"),
    "ur5": os.path.join(root, "experiments", "robots", "ur5.urdf"),
}
# the frame whose Jacobian is compared (default `ee`) and joints held fixed at a value, as `locked_joints` does
frames = {"panda": "panda_hand_tcp", "xarm7": "link_eef", "ur5": "tool0"}
locked = {"panda": {"panda_finger_joint1": 0.02, "panda_finger_joint2": 0.02}}
rng = np.random.default_rng(20261213)


def gravity_of(text):
    m = re.search(r'<gravity\s+xyz="([^"]+)"', text)
    return np.array([float(x) for x in m.group(1).split()]) if m else np.array([0.0, 0.0, -9.81])


for name, path in robots.items():
    text = open(path).read()
    model = pin.buildModelFromXML(text)
    if name in locked:
        q_ref = pin.neutral(model)
        ids = []
        for joint, value in locked[name].items():
            jid = model.getJointId(joint)
            q_ref[model.joints[jid].idx_q] = value
            ids.append(jid)
        model = pin.buildReducedModel(model, ids, q_ref)
    model.gravity.linear = gravity_of(text)
    data = model.createData()
    frame = frames.get(name, "ee")
    fid = model.getFrameId(frame)
    joints = [model.names[j] for j in range(1, model.njoints)]
    states = []
    for k in range(6):
        theta = rng.uniform(-1.5, 1.5, model.nv)
        qd = rng.uniform(-1.0, 1.0, model.nv)
        qdd = rng.uniform(-2.0, 2.0, model.nv)
        q = pin.neutral(model)
        for j in range(1, model.njoints):
            jm = model.joints[j]
            if jm.nq == 2:
                q[jm.idx_q] = np.cos(theta[jm.idx_v])
                q[jm.idx_q + 1] = np.sin(theta[jm.idx_v])
            else:
                q[jm.idx_q] = theta[jm.idx_v]
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        g = pin.computeGeneralizedGravity(model, data, q).copy()
        nle = pin.nonLinearEffects(model, data, q, qd).copy()
        tau = pin.rnea(model, data, q, qd, qdd).copy()
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        J = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
        pin.forwardKinematics(model, data, q, qd, np.zeros(model.nv))
        pin.updateFramePlacements(model, data)
        acc = pin.getFrameClassicalAcceleration(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
        oMf = data.oMf[fid]
        # reflected mass along +x from Pinocchio's M and J: m_x = 1 / (e_xᵀ J_v M⁻¹ J_vᵀ e_x)
        jv = J[:3, :]
        m_x = 1.0 / (jv @ np.linalg.solve(M, jv.T))[0, 0]
        states.append({
            "q": theta.tolist(), "qd": qd.tolist(), "qdd": qdd.tolist(),
            "mass_matrix": M.tolist(), "gravity": g.tolist(), "nonlinear_effects": nle.tolist(), "rnea": tau.tolist(),
            "jacobian": J.tolist(), "jdot_qdot": np.concatenate([acc.linear, acc.angular]).tolist(),
            "ee_position": oMf.translation.tolist(), "ee_rotation": oMf.rotation.tolist(),
            "reflected_mass_x": m_x,
        })
    out = {"generator": f"pinocchio {pin.__version__}", "robot": name, "joints": joints, "states": states}
    if name in frames:
        out["frame"] = frame
    if name in locked:
        out["locked_joints"] = locked[name]
    dest = os.path.join(root, "tests", "fixtures", f"pinocchio_{name}.json")
    with open(dest, "w") as f:
        json.dump(out, f, indent=1, sort_keys=True)
        f.write("\n")
    print("wrote", dest)
