#!/usr/bin/env python3
"""Reference time-optimal parameterisation from toppra (an independent TOPP-RA implementation) for
tests/topp.rs.

Usage: pip install toppra==0.6.10 pin==4.1.0 && python3 scripts/make_toppra_fixture.py
Writes tests/fixtures/toppra_lwr4.json: a joint path of the LWR IV (a cubic spline through four joint-space
waypoints, toppra's SplineInterpolator over s in [0, 1]) sampled at 101 grid points (q, dq/ds, d2q/ds2), and
toppra's rest-to-rest solution at the URDF's effort and velocity limits: the squared path speed x = sd^2 at the
grid points, the controllable sets K and the traversal time of the discrete profile, sum 2 ds / (sd_i +
sd_{i+1}). Torques come from Pinocchio's RNEA (toppra's JointTorqueConstraint, collocation; no friction),
velocities from JointVelocityConstraint, the LPs from toppra's seidel solver. Gravity is read from the tsbench
<gravity> element (Pinocchio ignores it).
"""
import json, os, re
import numpy as np
import pinocchio as pin
import toppra as ta
import toppra.algorithm as algo
import toppra.constraint as constraint

root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
urdf = os.path.join(root, "experiments", "robots", "lwr4.urdf")
text = open(urdf).read()
model = pin.buildModelFromXML(text)
m = re.search(r'<gravity\s+xyz="([^"]+)"', text)
model.gravity.linear = np.array([float(x) for x in m.group(1).split()])
data = model.createData()
names = [model.names[i] for i in range(1, model.njoints)]

waypoints = np.radians(
    [
        [-25.0, -30.0, 0.0, 75.0, 0.0, -75.0, 0.0],
        [10.0, 20.0, 30.0, 60.0, -40.0, -30.0, 45.0],
        [60.0, 40.0, -20.0, 90.0, 30.0, 20.0, -30.0],
        [90.0, -10.0, 10.0, 45.0, 10.0, -60.0, 20.0],
    ]
)
path = ta.SplineInterpolator(np.linspace(0.0, 1.0, len(waypoints)), waypoints)
grid = np.linspace(0.0, 1.0, 101)


def inv_dyn(q, v, a):
    return pin.rnea(model, data, q, v, a)


tau = model.effortLimit
vel = model.velocityLimit
torque = constraint.JointTorqueConstraint(
    inv_dyn,
    np.vstack([-tau, tau]).T,
    np.zeros(model.nv),
    discretization_scheme=constraint.DiscretizationType.Collocation,
)
velocity = constraint.JointVelocityConstraint(np.vstack([-vel, vel]).T)
instance = algo.TOPPRA([velocity, torque], path, gridpoints=grid, solver_wrapper="seidel")
sdd, sd, _, K = instance.compute_parameterization(0.0, 0.0, return_data=True)
duration = float(np.sum(2.0 * np.diff(grid) / (sd[:-1] + sd[1:])))

out = {
    "generator": f"toppra {ta.__dict__.get('__version__', '0.6.10')}, pinocchio {pin.__version__}, scripts/make_toppra_fixture.py",
    "joint_names": names,
    "s": grid.tolist(),
    "q": path(grid).tolist(),
    "dq": path(grid, 1).tolist(),
    "ddq": path(grid, 2).tolist(),
    "x": (sd**2).tolist(),
    "controllable_sets": K.tolist(),
    "duration": duration,
}
target = os.path.join(root, "tests", "fixtures", "toppra_lwr4.json")
with open(target, "w") as f:
    json.dump(out, f, indent=1)
print(f"wrote {target}: duration {duration:.6f} s")
