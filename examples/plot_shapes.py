"""
Every object shape
==================

The five shapes an ``[object]`` table can have, drawn by the package's own shape
code (:mod:`codesign.objects`) exactly as a study builds them, each with the
TOML keys that describe it. Dots are the boundary samples a study would use
(``[search] samples``); arrows the outward normals; crosses the samples that
cannot carry a contact (sharp corners, concave points). The catalogue of keys is
in :doc:`/guide/objects`.
"""

import tempfile
import tomllib
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from codesign.study import ObjectSpec

csv = Path(tempfile.mkdtemp()) / "pear.csv"  # a contour measured as x, y in metres
angle = np.linspace(0, 2 * np.pi, 24, endpoint=False)
radius = 0.04 * (1 + 0.25 * np.sin(angle) - 0.08 * np.cos(2 * angle))
np.savetxt(csv, np.c_[radius * np.cos(angle), radius * np.sin(angle)], delimiter=",",
           header="x,y", comments="")  # fmt: skip

TRAPEZOID = "vertices = [[-0.05, -0.03], [0.05, -0.03], [0.02, 0.04], [-0.03, 0.04]]"
tables = [  # each as it is written in a study's [object] table (lengths in metres)
    'shape = "circle"\nr = 0.04',
    'shape = "ellipse"\na = 0.06\nb = 0.04',
    'shape = "superellipse"\na = 0.05\nb = 0.04\np = 4.0',
    f'shape = "polygon"\n{TRAPEZOID}',
    f'shape = "polygon"\n{TRAPEZOID}\ncorner_radius = 0.01',
    f'shape = "spline"\ncsv = "{csv}"',
]
fig, axes = plt.subplots(2, 3, figsize=(10, 7.2), layout="constrained")
for ax, text in zip(axes.flat, tables, strict=True):
    spec = ObjectSpec(**tomllib.loads(text), density=950.0, thickness=0.05)  # checked as in a study
    shape = spec.build_shape()
    outline = shape.sample(400)
    ax.fill(*outline.points.T, color="0.85", edgecolor="0.3")
    samples = shape.sample(24)
    ok = np.zeros(len(samples.points), bool)
    ok[samples.candidates] = True  # indices of the samples that can carry a contact
    ax.plot(*samples.points[ok].T, "o", ms=3, color="C0")
    ax.quiver(*samples.points[ok].T, *samples.normals[ok].T, color="C0", scale=40, width=0.005)
    ax.plot(*samples.points[~ok].T, "x", color="C3", ms=6)
    c = spec.mass_properties().centroid
    ax.plot(*c, "+", color="k", ms=10)
    title = text.replace(TRAPEZOID, "vertices = [[-0.05, -0.03], …]").replace(str(csv), "pear.csv")
    ax.set_title(title, fontsize="small", family="monospace")
    ax.set_aspect("equal")
    ax.set_xlim(-0.075, 0.075)
    ax.set_ylim(-0.065, 0.065)
    ax.tick_params(labelsize="x-small")
fig.suptitle("object shapes: boundary, 24 samples with outward normals, × no contact, + centroid")
