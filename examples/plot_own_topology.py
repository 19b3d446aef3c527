"""
Your own gripper topology
=========================

Load the annotated pincer module of :doc:`/guide/topologies` by its path, check
that it builds (first in a separate Python process, as ``codesign check`` does),
and draw it at its nominal dimensions and at a closed configuration: links, joint
origins, pads, and each pad's ``across`` offset from its link.
"""

import subprocess
import sys
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import codesign
import gripper_topologies
from codesign.kinematics import build_kinematics

module = Path(codesign.__file__).resolve().parents[1] / "docs" / "guide" / "pincer.py"
gripper_topologies.probe(module)  # imports it and calls build() in a child process
topology = gripper_topologies.load(module)  # then in this one
print(f"{topology.name}: {topology.n_joints} joints, {topology.n_pads} pads")
for d in topology.dimensions:
    print(f"  {d.name}: nominal {d.nominal} m in [{d.lower}, {d.upper}] ({d.doc})")

# %%
# Draw it
# -------
kin = build_kinematics(topology)
fig, axes = plt.subplots(1, 2, figsize=(9, 3.4), layout="constrained", sharey=True)
for ax, q, title in zip(axes, ([0.0, 0.0], [-0.35, 0.35]), ("nominal", "closed"), strict=True):
    pose = kin.pose(q_g=q)  # nominal dimensions
    for start, end in zip(pose.link_start.T, pose.link_end.T, strict=True):
        ax.plot(*np.c_[start, end], "-", lw=6, color="0.5", solid_capstyle="round")
    ax.plot(*pose.joint_origins, "ko", ms=7, label="revolute joint")
    for centre, r in zip(pose.pad_centres.T, pose.pad_radii, strict=True):
        ax.add_patch(plt.Circle(centre, r, color="C1", alpha=0.8))
    ax.plot([], [], "o", color="C1", label="pad")
    ax.set_title(f"{title}: q = {q} rad")
    ax.set_aspect("equal")
    ax.set_xlim(-0.15, 0.15)
    ax.set_xlabel("x [m]")
axes[0].set_ylabel("y [m]")
axes[0].legend(loc="lower center", fontsize="small")

# %%
# Check a study that uses it
# --------------------------
# A study names the module by its path, relative to the study file; ``codesign
# check`` validates the study and tries the module in a child process. It warns
# that the module is code it runs.
folder = Path(tempfile.mkdtemp())
(folder / "pincer.py").write_text(module.read_text())
(folder / "pincer_study.toml").write_text("""
[object]
shape = "circle"
r = 0.04
pose = [0.0, 0.11, 0.0]
mass = 0.2

[contact]
G = 0.5e6
nu = 0.47
mu = 0.8
f_min = 1.0
f_max = 20.0

[gripper]
topology = "pincer.py"
""")
check = [sys.executable, "-m", "codesign", "check", "pincer_study.toml"]
done = subprocess.run(check, cwd=folder, capture_output=True, text=True, check=False)
print(done.stdout + done.stderr, "exit status", done.returncode)
