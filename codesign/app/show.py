"""Text reports of results files: what ``codesign show`` and ``codesign simulate`` print.

Every line is passed through :func:`printable`: the strings a results file
holds (names, statuses, messages) reach the terminal escaped.

Import convention::

    import codesign as cds
    print(cds.app.show.summary("results/whole_arm_ellipse.h5"))
    print(cds.app.show.design_summary("results/whole_arm_ellipse.h5", "design0"))
"""

from __future__ import annotations

import math
import tomllib
import types

import numpy as np

from codesign import results as results_io
from codesign.app._text import printable
from codesign.errors import ResultsError

__all__ = ["design_summary", "printable", "simulation_report", "summary"]


def _lines(lines) -> str:
    """The report's lines, each escaped (every string in them may come from the file)."""
    return "\n".join(printable(line) for line in lines)


def _stability(res) -> str:
    """The study's ``[control] stability`` read from the stored TOML (no model built)."""
    try:
        return str(tomllib.loads(res.study_toml).get("control", {}).get("stability", "criterion"))
    except (tomllib.TOMLDecodeError, TypeError, AttributeError):
        return "criterion"


def summary(path) -> str:
    """A text summary of a results file: study, status, counts, best designs, timings."""
    lines = []
    with results_io.open(path, warn=False) as f:
        lines.append(
            f"{path}: study {printable(repr(f.study_name), 200)}, status "
            f"{printable(f.status, 200)}, codesign {printable(f.version, 200)}"
        )
        if f.topology_source is not None:
            lines.append(f"  topology module {printable(repr(f.topology_path))}: its source is "
                         "stored in the file (plot, report, simulate, map and export --linear "
                         "run it only with --trust)")  # fmt: skip
        feas = f.feasibility
        for name in f.objects:
            if feas is None:
                break
            if name not in feas.tables:  # a run killed before its tables, or a damaged file
                lines.append(f"  object {name!r}: no feasibility table")
                continue
            table = feas[name]
            n_ok = int(np.count_nonzero(table.feasible))
            m, n_cells = table.feasible.shape
            per_cell = np.count_nonzero(table.feasible, axis=0)
            lines.append(f"  object {name!r}: {m} combinations x {n_cells} cells, {n_ok} feasible;"
                         f" feasible per cell {per_cell.tolist()}")  # fmt: skip
            statuses, counts = np.unique(np.asarray(table.status, dtype=str), return_counts=True)
            top = sorted(zip(counts.tolist(), statuses.tolist(), strict=True), reverse=True)[:4]
            lines.append("    statuses: " + ", ".join(f"{s} x {c}" for c, s in top))
        stability = _stability(f)
        for design_id, d in f.designs.items():
            obj = f" ({d.scenario})" if d.scenario else ""
            verdict = "certified" if d.certified else "NOT certified"
            how = (f"Lyapunov-certified (exact mode), decay rate {d.decay_rate:.4g} 1/s"
                   if stability == "exact" else
                   f"criterion margin {d.margin:.4g} ({verdict}), decay rate "
                   f"{d.decay_rate:.4g} 1/s")  # fmt: skip
            lines.append(f"  {design_id}{obj}: {'verified' if d.success else 'NOT verified'}, "
                         f"{how}")  # fmt: skip
        ref = f.refinement
        if ref is not None:
            served = int(np.count_nonzero(ref.success))
            lines.append(f"  refinement ({ref.attrs.get('method', '?')}): serves {served} of "
                         f"{len(ref.success)} scenarios")  # fmt: skip
            for obj, ok, why in zip(ref.object, ref.success, ref.message, strict=True):
                if not ok:
                    lines.append(f"    not served: {obj}: {why}")
            if ref.attrs.get("objective"):
                lines.append(f"    objective: {printable(str(ref.attrs['objective']))}")
            if ref.attrs.get("active_terms"):
                lines.append(f"    decided by: {printable(str(ref.attrs['active_terms']))}")
        if f.maps:
            lines.append("  maps: " + ", ".join(f.maps))
        if f.regions:
            lines.append("  region maps: " + ", ".join(f.regions))
        if f.timings:
            lines.append(
                "  timings [s]: " + ", ".join(f"{k} {v:.2f}" for k, v in f.timings.items())
            )
    return _lines(lines)


def _file_units(res, d, name: str, n: int) -> list[str]:
    """Units of the ``n`` entries of ``/designs/<id>/<name>``, from its ``units`` attribute."""
    units = res.units(f"designs/{d.id}/{name}")
    units = [units] * n if isinstance(units, str) else [str(u) for u in units]
    if len(units) != n:
        raise ResultsError(f"{res.path}: designs/{d.id}/{name} has {n} entries, {len(units)} units")
    return units


def _control(res):
    """The study's ``[control]`` stability settings, parsed from the stored TOML (nothing built)."""
    try:
        control = tomllib.loads(res.study_toml).get("control", {})
    except (tomllib.TOMLDecodeError, TypeError, AttributeError):
        control = {}
    control = control if isinstance(control, dict) else {}

    def number(key: str) -> float:
        value = control.get(key, 0.0)
        return float(value) if isinstance(value, int | float) else float("nan")

    return types.SimpleNamespace(stability=str(control.get("stability", "criterion")),
                                 margin_min=number("margin_min"),
                                 sigma_min=number("sigma_min"))  # fmt: skip


def _units(res, d):
    """Units of a stored design's dimensions, gains and coordinates.

    Read from the datasets' ``units`` attributes (the file alone: nothing is
    imported, so an untrusted file shows too); from the model rebuilt from the
    stored study only for a file without them.
    """
    try:
        return (_file_units(res, d, "dims", len(d.dims)),
                _file_units(res, d, "gains", len(d.gains)),
                _file_units(res, d, "q", len(d.q)), _control(res))  # fmt: skip
    except ResultsError:
        pass
    from codesign.app.stored import load_study
    from codesign.maps import gain_units
    from codesign.model import GraspModel

    study = load_study(res)
    model = GraspModel(study.topology, study.contact.build_law(), d.controller)
    topo = model.topology
    joints = ["rad" if j.kind == "revolute" else "m" for j in topo.joints]
    return ([dim.unit for dim in topo.dimensions], list(gain_units(model)),
            ["m", "m", "rad", *joints], study.control)  # fmt: skip


NOISE = 1e-12
"""Relative size [-] below which a shown value is rounding noise of its scale, shown as 0."""


def _denoised(values, scale=None) -> np.ndarray:
    """``values`` with entries within :data:`NOISE` of ``scale`` (default: their largest
    magnitude) set to 0, for display: ``1.1e-20 m`` beside ``0.6 m`` is a rounded 0."""
    v = np.asarray(values, dtype=float)
    ref = np.nanmax(np.abs(v), initial=0.0) if scale is None else abs(float(scale))
    return np.where(np.abs(v) <= NOISE * ref, 0.0, v)


def _gains_shown(gains, units) -> np.ndarray:
    """The gains for display, each denoised against the gains of its own unit."""
    g, units = np.asarray(gains, dtype=float), np.asarray(units, dtype=object)
    out = g.copy()
    for unit in set(units.tolist()):
        same = units == unit
        out[same] = _denoised(g[same])
    return out


def _certificate(d, control) -> str:
    """How the design is certified, in the words of its stability mode."""
    if control.stability == "exact":
        return (
            f"certified by a Lyapunov certificate (exact mode): decay rate σ = "
            f"{d.decay_rate:.4g} 1/s >= sigma_min = {control.sigma_min:.4g} 1/s"
        )
    verdict = "certified" if d.certified else "NOT certified"
    alpha, gamma = _denoised([d.alpha, d.gamma])  # 1/s²: rounding noise of their scale is 0
    beta, delta = _denoised([d.beta, d.delta])  # 1/s
    return (
        f"{verdict} by the criterion α β² − β γ δ − γ² > 0: margin m = {d.margin:.4g} "
        f"(>= margin_min {control.margin_min:.3g}); α = {alpha:.4g} 1/s², β = "
        f"{beta:.4g} 1/s, γ = {gamma:.4g} 1/s², δ = {delta:.4g} 1/s"
    )


def design_summary(path, design_id: str) -> str:
    """A text description of one stored design, every number with its name and unit."""
    with results_io.open(path, warn=False) as f:
        if design_id not in f.designs:
            raise ResultsError(f"{path}: no design {design_id!r}; stored: {list(f.designs)}")
        d = f.designs[design_id]
        dim_units, gain_u, q_units, control = _units(f, d)
        obj = f" grasping {d.scenario!r}" if d.scenario else ""
        lines = [f"{design_id} of {f.study_name!r}{obj} ({d.status}): "
                 f"{'verified' if d.success else 'NOT verified'}"]  # fmt: skip
        lines.append("  dimensions: " + ", ".join(
            f"{n} = {v:.4g} {u}" for n, v, u in zip(d.dimension_names, _denoised(d.dims),
                                                   dim_units, strict=True)))  # fmt: skip
        if len(d.gains):
            lines.append("  gains: " + ", ".join(
                f"{n} = {v:.4g} {u}" for n, v, u in zip(d.gain_names, _gains_shown(d.gains, gain_u),
                                                       gain_u, strict=True)))  # fmt: skip
        lines.append("  configuration q*: " + ", ".join(
            f"{n} = {v:.5g} {u}" for n, v, u in zip(d.coordinate_names, _denoised(d.q),
                                                   q_units, strict=True)))  # fmt: skip
        lines.append("  " + _certificate(d, control))
        lines.append(f"  eigenvalues: decay rate −max Re λ = {d.decay_rate:.4g} 1/s "
                     f"({len(d.eigenvalues)} eigenvalues of the state matrix)")  # fmt: skip
        if d.force_closure is not None:
            closure = "yes" if d.force_closure else "no"
            lines.append(f"  grasp quality: force closure {closure}, Ferrari–Canny ε = "
                         f"{d.epsilon:.4g} (per unit total normal force)")  # fmt: skip
        c = d.contacts
        scale = np.nanmax(np.abs(np.concatenate([c.f_n, c.f_t])), initial=0.0)
        f_n, f_t = _denoised(c.f_n, scale), _denoised(c.f_t, scale)
        for i in range(len(c.f_n)):
            lines.append(f"  pad {i + 1}: f_n = {f_n[i]:.4g} N, f_t = {f_t[i]:.4g} N, "
                         f"overlap δn = {c.dn[i] * 1e3:.4g} mm")  # fmt: skip
        if d.simulation is not None:
            s = d.simulation
            lines.append(f"  nonlinear simulation: {s.verdict}, fitted rate {s.rate:.4g} 1/s "
                         f"(eigenvalues {s.predicted_rate:.4g} 1/s), {_horizon(s)}")  # fmt: skip
            if s.verdict == "inconclusive" and s.reason:
                lines.append(f"    not a confirmation: {s.reason}")
        if d.message:
            lines.append(f"  note: {d.message}")
    return _lines(lines)


def simulation_report(design_id: str, sim) -> str:
    """One paragraph on a nonlinear simulation (:class:`codesign.stability.SimulationResult`).

    An ``inconclusive`` verdict is followed by its reason (horizon reached against
    needed), so that it never reads as a confirmation.
    """
    why = f" ({sim.reason})" if sim.verdict == "inconclusive" and sim.reason else ""
    return printable(f"{design_id}: {sim.verdict}{why}; fitted rate {sim.rate:.4g} 1/s"
                     f" vs {sim.predicted_rate:.4g}"
                     f" 1/s from the eigenvalues; {_horizon(sim)} simulated in "
                     f"{sim.wall_time:.2f} s; integrator: {sim.message}")  # fmt: skip


def _horizon(sim) -> str:
    """``"16.7 s"``, or ``"0.068 s of the 16.7 s needed"`` for a run cut short [s]."""
    reached = float(sim.t[-1]) if len(sim.t) else 0.0
    needed = float(getattr(sim, "horizon_needed", math.nan))
    if math.isfinite(needed) and reached < needed * (1 - 1e-9):
        return f"{reached:.3g} s of the {needed:.3g} s needed"
    if math.isinf(needed):
        return f"{reached:.3g} s (the slowest mode neither decays nor grows)"
    return f"{reached:.3g} s"
