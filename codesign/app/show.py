"""Text reports of results files: what ``codesign show`` and ``codesign simulate`` print.

Import convention::

    import codesign as cds
    print(cds.app.show.summary("results/whole_arm_ellipse.h5"))
    print(cds.app.show.design_summary("results/whole_arm_ellipse.h5", "design0"))
"""

from __future__ import annotations

import numpy as np

from codesign import results as results_io
from codesign.errors import ResultsError

__all__ = ["design_summary", "simulation_report", "summary"]


def summary(path) -> str:
    """A text summary of a results file: study, status, counts, best designs, timings."""
    lines = []
    with results_io.open(path, warn=False) as f:
        lines.append(f"{path}: study {f.study_name!r}, status {f.status}, codesign {f.version}")
        feas = f.feasibility
        for name in f.objects:
            if feas is None:
                break
            table = feas[name]
            n_ok = int(np.count_nonzero(table.feasible))
            m, n_cells = table.feasible.shape
            per_cell = np.count_nonzero(table.feasible, axis=0)
            lines.append(f"  object {name!r}: {m} combinations x {n_cells} cells, {n_ok} feasible;"
                         f" feasible per cell {per_cell.tolist()}")  # fmt: skip
            statuses, counts = np.unique(np.asarray(table.status, dtype=str), return_counts=True)
            top = sorted(zip(counts.tolist(), statuses.tolist(), strict=True), reverse=True)[:4]
            lines.append("    statuses: " + ", ".join(f"{s} x {c}" for c, s in top))
        for design_id, d in f.designs.items():
            lines.append(f"  {design_id}: margin {d.margin:.4g}, certified {bool(d.certified)},"
                         f" decay rate {d.decay_rate:.4g} 1/s,"
                         f" success {bool(d.success)}")  # fmt: skip
        if f.maps:
            lines.append("  maps: " + ", ".join(f.maps))
        if f.timings:
            lines.append(
                "  timings [s]: " + ", ".join(f"{k} {v:.2f}" for k, v in f.timings.items())
            )
    return "\n".join(lines)


def design_summary(path, design_id: str) -> str:
    """A text description of one stored design."""
    with results_io.open(path, warn=False) as f:
        if design_id not in f.designs:
            raise ResultsError(f"{path}: no design {design_id!r}; stored: {list(f.designs)}")
        d = f.designs[design_id]
        lines = [f"{design_id} of {f.study_name!r} ({d.status}): success {bool(d.success)}"]
        lines.append("  dimensions [m]: " + ", ".join(
            f"{n} = {v:.4f}" for n, v in zip(d.dimension_names, d.dims, strict=True)))  # fmt: skip
        lines.append("  gains: " + ", ".join(
            f"{n} = {v:.4g}" for n, v in zip(d.gain_names, d.gains, strict=True)))  # fmt: skip
        lines.append(f"  q = {np.round(d.q, 5).tolist()}")
        lines.append(f"  alpha {d.alpha:.4g}, beta {d.beta:.4g}, gamma {d.gamma:.4g},"
                     f" delta {d.delta:.4g}, margin {d.margin:.4g},"
                     f" certified {bool(d.certified)}")  # fmt: skip
        lines.append(f"  decay rate {d.decay_rate:.4g} 1/s; eigenvalues (max real part)"
                     f" {np.max(np.real(d.eigenvalues)):.4g}")  # fmt: skip
        c = d.contacts
        lines.append(f"  contacts: f_n {np.round(c.f_n, 4).tolist()} N, f_t"
                     f" {np.round(c.f_t, 4).tolist()} N,"
                     f" dn {np.round(c.dn * 1e3, 4).tolist()} mm")  # fmt: skip
        if d.simulation is not None:
            s = d.simulation
            lines.append(f"  simulation: {s.verdict}, rate {s.rate:.4g} 1/s"
                         f" (eigenvalues {s.predicted_rate:.4g} 1/s)")  # fmt: skip
    return "\n".join(lines)


def simulation_report(design_id: str, sim) -> str:
    """One paragraph on a nonlinear simulation (:class:`codesign.stability.SimulationResult`)."""
    return (f"{design_id}: {sim.verdict}; fitted rate {sim.rate:.4g} 1/s"
            f" vs {sim.predicted_rate:.4g}"
            f" 1/s from the eigenvalues; {sim.t[-1]:.3g} s simulated in {sim.wall_time:.2f} s;"
            f" integrator: {sim.message}")  # fmt: skip
