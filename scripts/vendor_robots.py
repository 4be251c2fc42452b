#!/usr/bin/env python3
"""Vendor real arms from the `example-robot-data` package into experiments/robots/ (run by hand, not by CI).

Usage: python3 -m venv .venv-pinocchio && .venv-pinocchio/bin/pip install pin==4.1.0 example-robot-data==6.0.0
       .venv-pinocchio/bin/python scripts/vendor_robots.py

For each robot: the URDF with its <visual> and <collision> elements removed (tsbench reads kinematics and inertia
only; the meshes are not vendored), an <!-- provenance --> comment naming the package, its version, the upstream
and the licence, and the licence text or notice next to it. Kinematics, inertial parameters and limits are copied
unchanged.
"""
import importlib.metadata
import os
import re
import shutil
import sys

root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
prefix = os.path.join(sys.prefix, "lib", f"python{sys.version_info.major}.{sys.version_info.minor}",
                      "site-packages", "cmeel.prefix", "share", "example-robot-data", "robots")
version = importlib.metadata.version("example-robot-data")

# name in tsbench: (URDF inside the package, package folder, licence, licence file in the package or None)
ROBOTS = {
    "panda": ("panda_description/urdf/panda.urdf", "panda_description", "Apache-2.0",
              "panda_description/LICENSE"),
    "xarm7": ("xarm_description/urdf/xarm7.urdf", "xarm_description", "BSD-3-Clause", None),
    "ur5": ("ur_description/urdf/ur5_robot.urdf", "ur_description", "BSD-3-Clause", None),
}

out_dir = os.path.join(root, "experiments", "robots")
for name, (urdf, package, licence, licence_file) in ROBOTS.items():
    text = open(os.path.join(prefix, urdf)).read()
    readme = open(os.path.join(prefix, package, "README.md")).read()
    upstream = re.search(r"upstream:\s*(\S+)", readme).group(1)
    text = re.sub(r"<visual>.*?</visual>", "", text, flags=re.S)
    text = re.sub(r"<collision>.*?</collision>", "", text, flags=re.S)
    text = re.sub(r"\n\s*\n+", "\n", text)
    note = (f"<!-- provenance: example-robot-data {version} (PyPI), robots/{urdf}; upstream {upstream}; "
            f"licence {licence} (experiments/robots/LICENSES/{name}.txt). Visual and collision elements removed; "
            f"kinematics, inertias and limits unchanged. Regenerate with scripts/vendor_robots.py. -->\n")
    text = re.sub(r"(<\?xml[^>]*\?>\s*)?", lambda m: (m.group(0) or "") + note, text, count=1)
    with open(os.path.join(out_dir, f"{name}.urdf"), "w") as f:
        f.write(text)
    os.makedirs(os.path.join(out_dir, "LICENSES"), exist_ok=True)
    dest = os.path.join(out_dir, "LICENSES", f"{name}.txt")
    if licence_file:
        shutil.copy(os.path.join(prefix, licence_file), dest)
    else:
        with open(dest, "w") as f:
            f.write(f"{name}: from example-robot-data {version}, robots/{package}.\n"
                    f"Upstream: {upstream}\nLicence declared by the package: {licence}.\n\n"
                    f"The package's README.md:\n\n{readme}")
    print("wrote", os.path.join(out_dir, f"{name}.urdf"))
