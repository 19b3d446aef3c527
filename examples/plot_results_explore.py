"""
Exploring a results file
========================

A results file is plain HDF5 with named axes and a unit on every dataset, so the
tools you already use read it. This example opens the file of
:doc:`plot_first_study` (run that first) with the package's reader, with
xarray, with pandas, and lists it the way h5web or silx show it.
"""

from pathlib import Path

import h5py
import matplotlib.pyplot as plt
import pandas as pd
import xarray as xr

import codesign as cds

root = Path(cds.__file__).resolve().parents[1]  # the clone
path = root / "docs" / "_build" / "example_results" / "whole_arm_ellipse.h5"

# %%
# The package's reader
# --------------------
# ``codesign.results.open`` checks the layout and returns views of numpy arrays.
with cds.results.open(path) as res:
    best = res.designs["design0"]
    print("status:", res.status, "| design0 certified:", best.certified)
    print("gains:", dict(zip(best.gain_names, best.gains.round(3), strict=True)))
    print("units of q:", res.units("designs/design0/q"))
    print("eigenvalues [1/s]:", best.eigenvalues[:4].round(2), "...")

# %%
# xarray: every group opens as a Dataset with named axes
# ------------------------------------------------------
design = xr.open_dataset(path, group="designs/design0", engine="h5netcdf")
print(design.Kp.sel(generalised_force="theta", coordinate="shoulder").item(), "N*m/rad")
table = xr.open_dataset(path, group="feasibility/ellipse", engine="h5netcdf")
print(table)

# %%
# A gain map is a 2-D DataArray: plot it directly.
grid = xr.open_dataset(path, group="maps/design0_kpas_kdas_stable", engine="h5netcdf")
fig, ax = plt.subplots(figsize=(6, 4), layout="constrained")
grid.decay_rate.plot(ax=ax, x="kpas", cmap="viridis", vmin=0)
ax.set_title("exact decay rate σ [1/s] over (kpas, kdas)")

# %%
# pandas: the CSV export, one row per (object, combination, cell)
# ---------------------------------------------------------------
out = path.parent / "tables"
cds.results.export_csv(path, out)
rows = pd.read_csv(out / "whole_arm_ellipse_feasibility.csv")
print(rows.groupby("status").size().sort_values(ascending=False))
print(rows.loc[rows.feasible, ["combination", "cell", "margin [1]", "decay_rate [1/s]"]])

# %%
# h5py: the tree h5web and silx show
# -----------------------------------
# ``h5web`` (a VS Code / JupyterLab viewer) and ``silx view`` open the file as is;
# the maps are NeXus ``NXdata`` groups, which both plot with their axes.
with h5py.File(path, "r") as f:
    f.visit(lambda name: print(name) if name.count("/") < 2 else None)
    attrs = f["maps/design0_kpas_kdas"].attrs
    print({key: attrs[key] for key in ("NX_class", "signal", "axes", "auxiliary_signals")})
