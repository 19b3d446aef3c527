"""
Your first study, and its figures
=================================

Run the shipped whole-arm study (``studies/whole_arm_ellipse.toml``, Algorithm
6.1) at a reduced size — 8 boundary samples instead of 16, coarser maps — then
print what ``codesign show`` says and draw the figures ``codesign plot`` writes.
:doc:`/guide/results` explains each figure and each verdict.

The same from a shell::

    codesign run studies/whole_arm_ellipse.toml --set search.samples=8 --set maps.resolution=25
    codesign show results/whole_arm_ellipse.h5
    codesign plot results/whole_arm_ellipse.h5 --out results/whole_arm_ellipse_figures
"""

import subprocess
import sys
from pathlib import Path

import codesign

root = Path(codesign.__file__).resolve().parents[1]  # the clone: studies/, docs/
results = root / "docs" / "_build" / "example_results"  # shared with the next examples
results.mkdir(parents=True, exist_ok=True)
path = results / "whole_arm_ellipse.h5"
path.unlink(missing_ok=True)  # results files are never replaced: start afresh
run = [sys.executable, "-m", "codesign", "run", str(root / "studies" / "whole_arm_ellipse.toml"),
       "--set", "search.samples=8", "--set", "maps.resolution=25",
       "--output", str(path), "--workers", "2", "--quiet"]  # fmt: skip
subprocess.run(run, check=True)
show = subprocess.run([sys.executable, "-m", "codesign", "show", str(path)],
                      check=True, capture_output=True, text=True)  # fmt: skip
print(show.stdout.replace(str(results) + "/", ""))

# %%
# The design's grasp
# ------------------
# To scale: the object at its pose, the finger's links and pads, the contact
# forces on the object. The title gives the criterion margin and the decay rate.
import codesign as cds
from codesign import plots
from codesign.app.figures import gain_map_from_view, map_colour, sweep_values
from codesign.app.stored import design_point
from codesign.maps import affine_gains, sweep

res = cds.results.open(path)
design = res.designs["design0"]
model, point, shape = design_point(res, "design0")
fig = plots.plot_grasp(model, point, shape)
fig.axes[0].set_title(f"design0: margin {design.margin:.3g}, decay rate "
                      f"{design.decay_rate:.3g} 1/s", fontsize="medium")  # fmt: skip

# %%
# The certified region in the anti-symmetric gains
# ------------------------------------------------
# A cross-section of the gain space through the design's gains, framed on the
# region the criterion certifies; the dashed box is the study's gain bounds.
view = res.maps["design0_kpas_kdas"]
gmap = gain_map_from_view(view)
fig = plots.plot_gain_section(gmap, show_robustness=len(gmap.robustness) == 2,
                              colour=map_colour(view))  # fmt: skip

# %%
# The exactly stable region
# -------------------------
# The same section framed on the region where every eigenvalue has a negative
# real part: far wider than the certified one.
view = res.maps["design0_kpas_kdas_stable"]
fig = plots.plot_gain_section(gain_map_from_view(view), colour=map_colour(view))

# %%
# Margin and decay rate along one gain
# ------------------------------------
# The criterion margin and the exact decay rate as ``kpas`` varies, all other
# gains held: where each says "stable".
aff = affine_gains(model, point)
fig = plots.plot_sweep(sweep(aff, None, "kpas", sweep_values(aff, None, "kpas")))

# %%
# The nonlinear simulation
# ------------------------
# From a perturbation along the least-damped mode; the fitted rate is compared
# with the eigenvalues' prediction.
import numpy as np

sim = design.simulation
names = [f"{n}" for n in design.coordinate_names]
fig = plots.plot_simulation(sim.t, np.asarray(sim.q) - np.asarray(design.q), names, sim.rate,
                            sim.predicted_rate, sim.verdict)  # fmt: skip
res.close()
