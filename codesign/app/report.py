"""One self-contained HTML page of a results file: what ``codesign report`` writes.

The page is for a colleague who opens it offline, in any browser: the figures
are embedded as base64 PNG data URIs, the style is inline, there is no script
and nothing is fetched (a Content-Security-Policy in the page forbids it). It
holds, in order:

- the study name and the run's status — an incomplete run (``running`` or
  ``failed: ...``) is announced in a banner at the top;
- a summary and the file's provenance (codesign version, git hash, creation time);
- the designs table: object, success, certified, criterion margin, decay rate
  [1/s], every dimension and gain with its unit;
- the verification of each design: rebuilt from the file alone by
  :func:`codesign.app.stored.design_point` (which checks the stored ``D``,
  ``Kp``, ``Kd`` and equilibrium residual against a rebuilt model), the decay
  rate and criterion margin recomputed from the stored matrices
  (:func:`codesign.stability.decay_rate`, :func:`codesign.stability.criterion`)
  and compared with the stored ones, and the stored nonlinear simulation;
- feasibility statistics per object (combinations × cells, work units stored,
  feasible, certified, IPOPT status counts) and per dimension cell;
- the stored maps and the figures of :func:`codesign.app.figures.write_figures`
  (maps, grasps, sweeps, coverage, grasp regions);
- the timings [s] and the verbatim study TOML.

Every string read from the file is HTML-escaped: the file may come from
someone else.

Import convention::

    import codesign as cds
    page = cds.app.report.write_report("results/whole_arm_ellipse.h5")
"""

from __future__ import annotations

import base64
import datetime
import html
import math
import os
import struct
import tempfile
import warnings
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from codesign import plots
from codesign import results as cres
from codesign.app import figures as app_figures
from codesign.app.show import printable
from codesign.app.stored import design_point
from codesign.errors import CodesignError
from codesign.maps import gain_units
from codesign.stability import criterion, decay_rate

__all__ = ["write_report"]

_DPI = 120
"""Resolution of the embedded figures [dots per inch]."""
_REL_TOL = 1e-6
"""Relative tolerance of a recomputed decay rate or margin against the stored one [-]."""
_CHECK_ERRORS = (CodesignError, ValueError)
"""What a check of a stored design or a figure may raise on a file it cannot use: reported on
the page, not raised (the library's numeric checks raise plain ValueError on bad matrices)."""
_MAX_CELL_ROWS = 64
"""Dimension cells listed one per row up to this many (the coverage figure shows the rest)."""


# ---------------------------------------------------------------------------
# HTML pieces: everything from the file passes through _e
# ---------------------------------------------------------------------------


class _Html(str):
    """Text that is already HTML (built here from escaped parts); :func:`_e` leaves it alone."""


class _Num(_Html):
    """An escaped number, right-aligned in a table cell."""


MAX_HTML_TEXT = 10_000
"""Longest string from the file a report shows in one place [characters] (then cut)."""
MAX_HTML_STUDY = 200_000
"""Longest study TOML a report shows [characters] (then cut)."""


def _e(value, limit: int = MAX_HTML_TEXT) -> _Html:
    """``value`` as HTML: escaped unless it already is HTML.

    Control characters become visible escapes (``\\x1b``, as the terminal shows them:
    :func:`codesign.app.show.printable`) and the text is cut at ``limit`` characters.
    """
    if isinstance(value, _Html):
        return value
    return _Html(html.escape(printable(value, limit), quote=True))


def _e_lines(text: str, limit: int) -> _Html:
    """Multi-line text as HTML: each line as :func:`_e`, the whole cut at ``limit``."""
    more = max(0, len(text) - limit)
    lines = [printable(line, None) for line in text[:limit].split("\n")]
    tail = f"\n... [{more} more characters]" if more else ""
    return _Html(html.escape("\n".join(lines) + tail, quote=True))


def _num(value, fmt: str = ".4g") -> _Num:
    """A number for a table cell; NaN (not stored) is a dash."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        return _Num(_e(value))
    if math.isnan(x):
        return _Num("–")
    if math.isinf(x):
        return _Num("∞" if x > 0 else "−∞")
    return _Num(_e(format(x, fmt).replace("-", "−")))


def _int(value) -> _Num:
    """A count for a table cell."""
    return _Num(_e(int(value)))


def _index(value) -> _Num:
    """A row index (combination, cell); -1 (none) is a dash."""
    return _int(value) if int(value) >= 0 else _Num("–")


def _text_num(text: str) -> _Num:
    """Escaped text right-aligned like a number (``"56 × 2"``, ``"38 / 112"``)."""
    return _Num(_e(text))


def _snap(value: float) -> float:
    """A dimension rounded to 1e-9 of its unit (a solver's −4e−18 m reads as 0)."""
    x = float(value)
    return round(x, 9) + 0.0 if math.isfinite(x) else x


def _unit(unit: str) -> str:
    """A unit for reading: ``N*m/rad`` → ``N·m/rad``, ``kg*m^2`` → ``kg·m²``; ``1`` → ``-``.

    An empty unit is one the file does not tell (a design whose model could not be
    rebuilt and that no map describes): ``?``.
    """
    text = plots.unit_text(unit)
    return "-" if text == "1" else (text or "?")


def _head(name: str, unit: str | None = None) -> _Html:
    """A column header with its unit in brackets."""
    if unit is None:
        return _e(name)
    return _Html(f"{_e(name)} <span class=unit>[{_e(_unit(unit))}]</span>")


def _badge(ok: bool | None, text: str) -> _Html:
    kind = "na" if ok is None else ("ok" if ok else "bad")
    return _Html(f'<span class="badge {kind}">{_e(text)}</span>')


def _yes(flag) -> _Html:
    return _badge(bool(flag), "yes" if flag else "no")


def _table(headers: Sequence, rows: Iterable[Sequence], caption: str | None = None) -> str:
    """A table; cells are escaped unless they are HTML, numbers are right-aligned."""

    def cell(tag: str, value) -> str:
        cls = " class=num" if isinstance(value, _Num) else ""
        return f"<{tag}{cls}>{_e(value)}</{tag}>"

    body = "\n".join("<tr>" + "".join(cell("td", v) for v in row) + "</tr>" for row in rows)
    cap = f"<caption>{_e(caption)}</caption>" if caption else ""
    head = "<tr>" + "".join(cell("th", h) for h in headers) + "</tr>"
    return (f'<div class=scroll><table>{cap}<thead>{head}</thead>\n<tbody>\n{body}\n'
            f"</tbody></table></div>")  # fmt: skip


def _section(anchor: str, title: str, body: str) -> str:
    return f'<section id="{anchor}">\n<h2>{_e(title)}</h2>\n{body}\n</section>'


def _p(text, cls: str | None = None) -> str:
    return f"<p{f' class={cls}' if cls else ''}>{_e(text)}</p>"


# ---------------------------------------------------------------------------
# the verification of a design
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class _Check:
    """The verification of one stored design (see :func:`_verify`)."""

    rebuilt: bool
    rebuild_message: str
    decay_rate: float  # from the stored D, Kp, Kd [1/s]
    eig_decay_rate: float  # from the stored eigenvalues [1/s]
    margin: float  # the criterion recomputed from the stored D, Kp, Kd [-]
    certified: bool | None
    matrix_message: str  # why the matrices could not be checked ("" if they were)
    dimension_units: tuple[str, ...]
    gain_units: tuple[str, ...]

    def agrees(self, stored: float, recomputed: float) -> bool:
        if math.isnan(stored) and math.isnan(recomputed):
            return True
        return bool(abs(recomputed - stored) <= _REL_TOL * max(1.0, abs(stored)))

    def problems(self, d: cres.DesignView) -> list[str]:
        """What does not check out (empty: verified)."""
        out = []
        if not self.rebuilt:
            out.append("not rebuilt from the file")
        if self.matrix_message:
            out.append("stored matrices not checked")
        else:
            if not self.agrees(float(d.decay_rate), self.decay_rate):
                out.append("stored decay rate ≠ eigenvalues of the stored D, Kp, Kd")
            if not self.agrees(self.eig_decay_rate, self.decay_rate):
                out.append("stored eigenvalues ≠ eigenvalues of the stored D, Kp, Kd")
            if not self.agrees(float(d.margin), self.margin):
                out.append("stored margin ≠ criterion of the stored D, Kp, Kd")
            if self.certified is not None and bool(d.certified) != self.certified:
                out.append("stored 'certified' ≠ criterion of the stored D, Kp, Kd")
        return out


def _units_from_maps(res: cres.ResultsFile, design_id: str, names) -> tuple[str, ...] | None:
    for view in res.maps.values():
        a = view.attrs
        if view.design == design_id and "gain_names" in a and "gain_units" in a:
            if tuple(a["gain_names"]) == tuple(names):
                return tuple(str(u) for u in a["gain_units"])
    return None


def _verify(res: cres.ResultsFile, design_id: str, study_dir) -> _Check:
    """Rebuild a design from the file, and recompute its stability from the stored matrices."""
    d = res.designs[design_id]
    model = None
    try:
        model, _point, _shape = design_point(res, design_id, study_dir=study_dir)
        rebuilt, message = True, "verified"
    except _CHECK_ERRORS as exc:
        rebuilt, message = False, " ".join(str(exc).split()) or type(exc).__name__
        try:  # the units need the model only, not a matching linearisation
            model, _point, _shape = design_point(res, design_id, study_dir=study_dir, check=False)
        except _CHECK_ERRORS:
            model = None
    if model is not None:
        dim_units = tuple(x.unit for x in model.topology.dimensions)
        g_units = tuple(gain_units(model))
    else:
        feas = res.feasibility
        same = feas is not None and tuple(feas.dimension_names) == tuple(d.dimension_names)
        dim_units = tuple(feas.dimension_units) if same else ("",) * len(d.dimension_names)
        g_units = _units_from_maps(res, design_id, d.gain_names) or ("",) * len(d.gain_names)
    eig = np.asarray(d.eigenvalues)
    eig_rate = -float(np.max(np.real(eig))) if eig.size else math.nan
    try:
        sigma = float(decay_rate(d.D, d.Kp, d.Kd))
        c = criterion(d.D, d.Kp, d.Kd)
        margin, certified, why = float(c.margin), bool(c.certified), ""
    except _CHECK_ERRORS as exc:
        sigma, margin, certified, why = math.nan, math.nan, None, " ".join(str(exc).split())
    return _Check(rebuilt, message, sigma, eig_rate, margin, certified, why, dim_units, g_units)


# ---------------------------------------------------------------------------
# sections
# ---------------------------------------------------------------------------


def _columns(designs, checks, names_of: str, units_of: str) -> list[tuple[str, str]]:
    """The (name, unit) columns over all designs, in first-seen order."""
    cols: dict[str, str] = {}
    for did, d in designs.items():
        for name, unit in zip(getattr(d, names_of), getattr(checks[did], units_of), strict=True):
            cols.setdefault(name, unit)
    return list(cols.items())


def _designs_section(res, checks, complete: bool) -> str:
    designs = res.designs
    if not designs:
        return _section("designs", "Designs", _p(
            "No designs are stored" + ("." if complete else " (yet: the run is incomplete)."),
            cls="empty"))  # fmt: skip
    headers = [_head("design"), _head("object"), _head("success"), _head("certified"),
               _head("criterion margin", "-"), _head("decay rate", "1/s"),
               _head("solver status"), _head("combination"), _head("cell")]  # fmt: skip
    rows = [[did, d.scenario or "–", _yes(d.success), _yes(d.certified), _num(d.margin),
             _num(d.decay_rate), d.status, _index(d.combination), _index(d.cell)]
            for did, d in designs.items()]  # fmt: skip
    parts = [_table(headers, rows, caption="Outcome and stability")]
    dims = _columns(designs, checks, "dimension_names", "dimension_units")
    rows = []
    for did, d in designs.items():
        dim = dict(zip(d.dimension_names, d.dims, strict=True))
        rows.append([did, *(_num(_snap(dim.get(n, math.nan))) for n, _ in dims)])
    parts.append(_table(["design", *(_head(n, u) for n, u in dims)], rows,
                        caption="Dimensions"))  # fmt: skip
    gains = _columns(designs, checks, "gain_names", "gain_units")
    if gains:
        rows = []
        for did, d in designs.items():
            gain = dict(zip(d.gain_names, d.gains, strict=True))
            rows.append([did, d.controller, *(_num(gain.get(n, math.nan)) for n, _ in gains)])
        parts.append(_table(["design", "controller", *(_head(n, u) for n, u in gains)], rows,
                            caption="Controller gains"))  # fmt: skip
    else:
        parts.append(_p("These designs have no controller gains."))
    parts.append(_p("Criterion margin: the dimensionless margin of the sufficient stability "
                    "criterion (> 0: certified). Decay rate: −max Re λ(A) of the linearised "
                    "grasp (> 0: asymptotically stable). Combination and cell: the pair "
                    "the design was refined from.", cls="note"))  # fmt: skip
    return _section("designs", "Designs", "\n".join(parts))


def _refinement_section(res) -> str:
    """``/refinement``: what one gripper serves, object by object, and why not."""
    ref = res.refinement
    if ref is None:
        return ""
    a = ref.attrs
    served = int(np.sum(np.asarray(ref.success, dtype=bool)))
    headers = [_head("object"), _head("served"), _head("criterion margin", "-"),
               _head("decay rate", "1/s"), _head("combination"), _head("design"),
               _head("why not served")]  # fmt: skip
    rows = [[str(o), _yes(ok), _num(m) if ok else "–", _num(r) if ok else "–", _index(c),
             str(d) or "–", str(why) or "–"]
            for o, ok, m, r, c, d, why in zip(ref.object, ref.success, ref.margin,
                                              ref.decay_rate, ref.combination, ref.design,
                                              ref.message, strict=True)]  # fmt: skip
    parts = [_p(f"Method: {a.get('method', '')} (status {a.get('status', '')}), cell "
                f"{a.get('cell', '')}: serves {served} of {len(ref.object)} objects, worst "
                f"criterion margin {float(a.get('worst_margin', math.nan)):.4g}.")]  # fmt: skip
    if a.get("objective"):
        parts.append(_p(f"Objective: {a['objective']}."))
    if a.get("active_terms"):
        parts.append(_p(f"Decided by: {a['active_terms']}."))
    if a.get("message"):
        parts.append(_p(f"Note: {a['message']}", cls="note"))
    parts.append(_table(headers, rows, caption="Each object with the refined gripper"))
    return _section("refinement", "One gripper for every object (refinement)", "\n".join(parts))


def _verification_section(res, checks) -> str:
    designs = res.designs
    if not designs:
        return _section("verification", "Verification", _p("No designs to verify.", cls="empty"))
    headers = [_head("design"), _head("verdict"), _head("rebuilt from the file"),
               _head("decay rate, stored", "1/s"),
               _head("decay rate from the stored D, Kp, Kd", "1/s"),
               _head("criterion margin, stored", "-"),
               _head("criterion margin from the stored D, Kp, Kd", "-"),
               _head("nonlinear simulation")]  # fmt: skip
    rows = []
    for did, d in designs.items():
        c = checks[did]
        problems = c.problems(d)
        verdict = _badge(not problems, "verified" if not problems else "; ".join(problems))
        rebuild = _badge(True, "verified")
        if not c.rebuilt:
            message = f"<span class=msg>{_e(c.rebuild_message)}</span>"
            rebuild = _Html(f"{_badge(False, 'failed')} {message}")
        recomputed = (_num(c.decay_rate) if not c.matrix_message
                      else _Html(f"<span class=msg>{_e(c.matrix_message)}</span>"))  # fmt: skip
        s = d.simulation
        if s is None:
            sim = _badge(None, "not run")
        else:
            # inconclusive: neither a confirmation nor a refutation, and why
            ok = None if s.verdict == "inconclusive" else s.verdict == "decays"
            why = f" <span class=msg>{_e(s.reason)}</span>" if ok is None and s.reason else ""
            sim = _Html(f"{_badge(ok, s.verdict)} fitted rate {_num(s.rate)} 1/s "
                        f"(linear {_num(s.predicted_rate)} 1/s){why}")  # fmt: skip
        rows.append([did, verdict, rebuild, _num(d.decay_rate), recomputed, _num(d.margin),
                     _num(c.margin), sim])  # fmt: skip
    note = _p(
        "Rebuilt from the file: the model is rebuilt from the stored study TOML and the design "
        "group alone, linearised, and its D, Kp, Kd and equilibrium residual compared with the "
        "stored ones (relative tolerance 1e-8). The decay rate and the criterion margin are "
        f"recomputed from the stored matrices and must agree to {_REL_TOL:g} (relative).",
        cls="note",
    )
    return _section("verification", "Verification of each design", _table(headers, rows) + note)


def _status_counts(statuses: np.ndarray) -> str:
    if statuses.size == 0:
        return "–"
    names, counts = np.unique(np.asarray(statuses, dtype=str), return_counts=True)
    order = sorted(zip(counts.tolist(), names.tolist(), strict=True), key=lambda x: (-x[0], x[1]))
    return ", ".join(f"{name or '(none)'} × {count}" for count, name in order)


def _feasibility_section(res) -> str:
    feas = res.feasibility
    combos = res.combinations
    if feas is None or not feas.tables:
        body = _p("No feasibility stage was started: there are no pairs.", cls="empty")
        if combos:
            rows = [[n, _int(len(c.indices)), _int(np.sum(c.preselected)),
                     _int(np.sum(c.force_feasible))] for n, c in combos.items()]  # fmt: skip
            body += _table(["object", "combinations", "preselected", "force-feasible"], rows)
        return _section("feasibility", "Feasibility", body)
    n_cells = feas.n_cells
    headers = ["object", "combinations × cells", "preselected", "force-feasible",
               "pairs stored", "feasible", "certified", _head("NLP solve time, total", "s"),
               "solver status of the stored units"]  # fmt: skip
    rows = []
    for name, t in feas.tables.items():
        m = int(t.feasible.shape[0])
        done = np.asarray(t.done, dtype=bool)
        c = combos.get(name)
        rows.append([
            name, _text_num(f"{m} × {n_cells}"),
            _int(np.sum(c.preselected)) if c is not None else _num(math.nan),
            _int(np.sum(c.force_feasible)) if c is not None else _num(math.nan),
            _text_num(f"{int(done.sum())} / {done.size}"),
            _int(np.sum(np.asarray(t.feasible) & done)),
            _int(np.sum(np.asarray(t.certified) & done)),
            _num(float(np.nansum(np.where(done, t.solve_time, 0.0))), ".3g"),
            _status_counts(np.asarray(t.status)[done]),
        ])  # fmt: skip
    body = _table(headers, rows)
    body += _p("A pair is one (combination, dimension cell): one co-design NLP. A work unit "
               "is the batch of pairs one worker solves and the file stores at once. "
               "Preselected and force-feasible count combinations.", cls="note")  # fmt: skip
    body += _cells_table(feas)
    return _section("feasibility", "Feasibility", body)


def _cells_table(feas) -> str:
    n = feas.n_cells
    shape = tuple(int(c) for c in np.asarray(feas.cells).reshape(-1))
    varying = [i for i, c in enumerate(shape) if c > 1] or list(range(len(shape)))
    if n > _MAX_CELL_ROWS:
        return _p(f"{n} dimension cells: see the coverage figures for the feasible "
                  "combinations per cell.", cls="note")  # fmt: skip
    names, units = feas.dimension_names, feas.dimension_units
    headers = ["cell", *(_head(names[i], units[i]) for i in varying)]
    headers += [f"feasible: {name}" for name in feas.tables]
    rows = []
    for cell in range(n):
        row = [_int(cell)]
        for i in varying:
            lo, hi = float(feas.cell_lower[cell, i]), float(feas.cell_upper[cell, i])
            row.append(_Num(f"{_num(lo)} … {_num(hi)}"))
        for t in feas.tables.values():
            done = np.asarray(t.done[:, cell], dtype=bool)
            ok = int(np.sum(np.asarray(t.feasible[:, cell]) & done))
            row.append(_Num(f"{ok} / {int(done.sum())}"))
        rows.append(row)
    fixed = [f"{names[i]} {_num(feas.cell_lower[0, i])} … {_num(feas.cell_upper[0, i])}"
             f" {_unit(units[i])}" for i in range(len(shape)) if i not in varying]  # fmt: skip
    table = _table(headers, rows, caption="Dimension cells: feasible / stored combinations")
    return table + (_p("The same in every cell: " + ", ".join(fixed) + ".", cls="note")
                    if fixed else "")  # fmt: skip


def _maps_table(res) -> str:
    parts = []
    if res.maps:
        rows = []
        for name, v in res.maps.items():
            axes = ", ".join(f"{a} [{_unit(v.units.get(a, ''))}]" for a in v.axes)
            cert = np.asarray(v.certified, dtype=bool)
            rate = np.asarray(v.decay_rate, dtype=float)
            grid = _text_num(" × ".join(map(str, cert.shape)))
            share = [
                _num(100.0 * np.mean(x) if x.size else math.nan, ".3g") for x in (cert, rate > 0)
            ]
            rows.append([name, v.design or "–", axes, grid, *share])
        parts.append(_table(["map", "design", "axes", "grid", _head("certified", "%"),
                             _head("exactly stable", "%")], rows,
                            caption="Stability maps (/maps)"))  # fmt: skip
    if res.regions:
        rows = []
        for name, v in res.regions.items():
            f = np.asarray(v.feasible, dtype=bool)
            rows.append([name, _text_num(" × ".join(map(str, f.shape))),
                         _num(100.0 * f.mean() if f.size else math.nan, ".3g")])  # fmt: skip
        parts.append(_table(["region map", "grid (s₁ × s₂)", _head("feasible", "%")], rows,
                            caption="Grasp-region maps (/regions)"))  # fmt: skip
    if not parts:
        parts.append(_p("No stability maps (/maps) or grasp-region maps (/regions) are stored; "
                        "the figures below are drawn from the designs and the feasibility "
                        "tables.", cls="empty"))  # fmt: skip
    return "\n".join(parts)


def _timings_section(res) -> str:
    t = res.timings
    if not t:
        return _section("timings", "Timings", _p("No timings are stored.", cls="empty"))
    rows = [[name, _num(value, ".3g")] for name, value in t.items()]
    return _section("timings", "Timings", _table(["stage", _head("wall time", "s")], rows))


def _study_section(res) -> str:
    text = res.study_toml
    text = text if isinstance(text, str) else ""
    body = (f"<pre class=toml>{_e_lines(text, MAX_HTML_STUDY)}</pre>" if text.strip()
            else _p("The file stores no study TOML.", cls="empty"))  # fmt: skip
    return _section("study", "Study file (verbatim, as stored in the results file)", body)


# ---------------------------------------------------------------------------
# figures
# ---------------------------------------------------------------------------

_GROUPS = (
    ("map", "Stability maps"),
    ("design", "Designs"),
    ("regions", "Grasp regions"),
    ("coverage", "Coverage of the dimension cells"),
)


def _png_size(data: bytes) -> tuple[int, int] | None:
    if data[:8] != b"\x89PNG\r\n\x1a\n" or data[12:16] != b"IHDR":
        return None
    return struct.unpack(">II", data[16:24])


def _figures_section(path, res, study_dir) -> str:
    """The figures of :func:`codesign.app.figures.figure_items`, captioned with their titles.

    When a design's figures cannot be drawn (its model cannot be rebuilt), the
    figures that need no design are drawn instead, each skipped with its reason
    when it cannot be drawn either.
    """
    notes: list[str] = []
    with tempfile.TemporaryDirectory(prefix="codesign-report-") as tmp:
        out = Path(tmp)
        try:
            files = app_figures.draw_figures(path, out, formats=("png",), dpi=_DPI,
                                             study_dir=study_dir)  # fmt: skip
        except _CHECK_ERRORS as exc:
            for old in out.iterdir():
                old.unlink()
            notes.append("The figures of the designs could not be drawn: "
                         + " ".join(str(exc).split()))  # fmt: skip
            skipped: list[str] = []
            files = app_figures.draw_figures(path, out, formats=("png",), dpi=_DPI,
                                             designs=False, skipped=skipped,
                                             warn=False)  # fmt: skip
            notes += [f"Not drawn: {s}" for s in skipped]
        blobs = [(f.stem, title, f.read_bytes()) for f, title in files]
    groups: dict[str, list[str]] = {prefix: [] for prefix, _ in _GROUPS}
    for stem, title, data in blobs:
        size = _png_size(data)
        wh = f' width="{size[0]}" height="{size[1]}"' if size else ""
        uri = "data:image/png;base64," + base64.b64encode(data).decode("ascii")
        caption = "; ".join(title.splitlines())
        prefix = stem.split("_", 1)[0]
        groups.setdefault(prefix, []).append(
            f'<figure><img src="{uri}" alt="{_e(caption)}"{wh}>'
            f"<figcaption>{_e(caption)}</figcaption></figure>"
        )
    body = [_maps_table(res)]
    body += [_p(n, cls="warn") for n in notes]
    titles = dict(_GROUPS)
    for prefix, items in groups.items():
        if items:
            body.append(f"<h3>{_e(titles.get(prefix, prefix))}</h3>\n<div class=figures>\n"
                        + "\n".join(items) + "\n</div>")  # fmt: skip
    if not blobs:
        body.append(_p("Nothing to draw: the file stores no maps, designs or dimension "
                       "cells with results.", cls="empty"))  # fmt: skip
    return _section("figures", "Maps and figures", "\n".join(body))


# ---------------------------------------------------------------------------
# the page
# ---------------------------------------------------------------------------

_CSS = """
:root { color-scheme: light; }
body { font: 15px/1.45 system-ui, -apple-system, "Segoe UI", Roboto, "DejaVu Sans", sans-serif;
       color: #1d232a; background: #fff; margin: 0; }
main { max-width: 1180px; margin: 0 auto; padding: 1.2rem 1.6rem 3rem; }
h1 { font-size: 1.65rem; margin: 0.4rem 0 0.3rem; }
h2 { font-size: 1.25rem; margin: 2.2rem 0 0.6rem; padding-bottom: 0.2rem;
     border-bottom: 2px solid #d8dee4; }
h3 { font-size: 1.05rem; margin: 1.4rem 0 0.5rem; }
code, pre, .mono { font-family: ui-monospace, "DejaVu Sans Mono", Menlo, Consolas, monospace; }
nav { font-size: 0.92rem; margin: 0.6rem 0 0.4rem; }
nav a { margin-right: 1rem; color: #0b5cad; text-decoration: none; }
a:hover { text-decoration: underline; }
dl.meta { display: grid; grid-template-columns: max-content 1fr; gap: 0.15rem 1rem;
          font-size: 0.92rem; margin: 0.6rem 0; }
dl.meta dt { color: #57606a; } dl.meta dd { margin: 0; overflow-wrap: anywhere; }
.banner { border: 2px solid #b42318; background: #fef3f2; color: #7a271a; padding: 0.7rem 1rem;
          border-radius: 6px; margin: 0.8rem 0; font-weight: 600; }
.scroll { overflow-x: auto; margin: 0.4rem 0 0.6rem; }
table { border-collapse: collapse; font-size: 0.9rem; }
caption { text-align: left; font-weight: 600; padding: 0.3rem 0; white-space: nowrap; }
th, td { border: 1px solid #d0d7de; padding: 0.28rem 0.55rem; vertical-align: top; }
th { background: #f3f5f7; text-align: left; font-weight: 600; }
tbody tr:nth-child(even) td { background: #fafbfc; }
td.num, th.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
.unit { color: #57606a; font-weight: 400; white-space: nowrap; }
.badge { display: inline-block; padding: 0 0.45rem; border-radius: 9px; font-size: 0.82rem;
         font-weight: 600; white-space: nowrap; }
.badge.ok { background: #dafbe1; color: #116329; }
.badge.bad { background: #ffebe9; color: #a40e26; white-space: normal; }
.badge.na { background: #eaeef2; color: #424a53; }
.msg { font-size: 0.82rem; color: #6e2a1f; overflow-wrap: anywhere; }
p.note { font-size: 0.86rem; color: #57606a; max-width: 60rem; }
p.warn { color: #7a271a; background: #fff8f1; border-left: 4px solid #d97706;
         padding: 0.4rem 0.7rem; }
p.empty { color: #57606a; font-style: italic; }
.figures { display: grid; grid-template-columns: repeat(auto-fill, minmax(480px, 1fr));
           gap: 1rem; }
figure { margin: 0; border: 1px solid #d0d7de; border-radius: 6px; padding: 0.5rem;
         background: #fff; break-inside: avoid; }
figure img { display: block; max-width: 100%; height: auto; margin: 0 auto; }
figcaption { font-size: 0.85rem; color: #424a53; margin-top: 0.3rem; text-align: center; }
pre.toml { background: #f6f8fa; border: 1px solid #d0d7de; border-radius: 6px; padding: 0.8rem;
           font-size: 0.84rem; overflow: auto; max-height: 36rem; white-space: pre; }
footer { margin-top: 2.5rem; font-size: 0.82rem; color: #57606a; }
@media print { .figures { display: block; } figure { margin-bottom: 1rem; }
               pre.toml { max-height: none; white-space: pre-wrap; } nav { display: none; } }
"""

_CSP = (
    "default-src 'none'; img-src data:; style-src 'unsafe-inline'; base-uri 'none'; "
    "form-action 'none'"
)
"""Nothing but the page itself: inline style, data-URI images, no script, no fetch."""


def _header(path: Path, res, n_designs: int) -> str:
    status = str(res.status)
    complete = bool(res.complete)
    parts = [f"<h1>codesign report: {_e(res.study_name)}</h1>",
             f"<p>Status: {_badge(complete, status)}</p>"]  # fmt: skip
    if not complete:
        what = ("the run failed" if status.startswith("failed")
                else "the run is still running or was interrupted")  # fmt: skip
        parts.append(
            f"<div class=banner role=alert>Incomplete results: the status of this file is "
            f"“{_e(status)}” — {_e(what)}. Every table and figure below shows only what the "
            "file stored so far; missing pairs are not counted as infeasible.</div>"
        )
    feas = res.feasibility
    units = "–"
    if feas is not None and feas.tables:
        done = sum(int(np.sum(t.done)) for t in feas.tables.values())
        total = sum(int(np.size(t.done)) for t in feas.tables.values())
        units = f"{done} of {total} stored"
    meta = [
        ("results file", path.name),
        ("objects", ", ".join(res.objects) or "–"),
        ("designs", str(n_designs)),
        ("(combination, cell) pairs", units),
        ("maps", str(len(res.maps) + len(res.regions))),
        ("written by", f"codesign {res.version} (git {res.git_hash}), file format "
                       f"{res.format_version}"),
        ("created", str(res.created)),
        ("report written", datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M:%S UTC")),
    ]  # fmt: skip
    parts.append("<dl class=meta>" + "".join(f"<dt>{_e(k)}</dt><dd>{_e(v)}</dd>" for k, v in meta)
                 + "</dl>")  # fmt: skip
    links = [("designs", "Designs"), ("verification", "Verification"),
             ("feasibility", "Feasibility"), ("figures", "Maps and figures"),
             ("timings", "Timings"), ("study", "Study file")]  # fmt: skip
    parts.append("<nav>" + "".join(f'<a href="#{a}">{_e(t)}</a>' for a, t in links) + "</nav>")
    return "<header>\n" + "\n".join(parts) + "\n</header>"


def write_report(path, out=None, *, study_dir=None) -> Path:
    """Write one self-contained HTML page describing a results file.

    Parameters
    ----------
    path : str or Path
        The results file (an incomplete one is reported too, and says so).
    out : str or Path, optional
        The page to write; default ``<results stem>_report.html`` next to the file.
    study_dir : path-like, optional
        Where the study's relative paths are resolved when its designs are
        rebuilt (see :func:`codesign.app.stored.design_point`).

    Returns
    -------
    Path
        The page written.

    Raises
    ------
    FileNotFoundError
        No such results file.
    codesign.errors.ResultsError
        Not a codesign results file.
    """
    path = Path(path)
    target = path.with_name(f"{path.stem}_report.html") if out is None else Path(out)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", cres.IncompleteResultsWarning)
        with cres.open(path, warn=False) as res:
            checks = {did: _verify(res, did, study_dir) for did in res.designs}
            sections = [s for s in (
                _header(path, res, len(checks)),
                _designs_section(res, checks, bool(res.complete)),
                _refinement_section(res),
                _verification_section(res, checks),
                _feasibility_section(res),
                _figures_section(path, res, study_dir),
                _timings_section(res),
                _study_section(res),
            ) if s]  # fmt: skip
            title = f"{res.study_name} ({res.status}) — codesign report"
    page = (
        "<!DOCTYPE html>\n<html lang=en>\n<head>\n<meta charset=utf-8>\n"
        f'<meta http-equiv="Content-Security-Policy" content="{_CSP}">\n'
        '<meta name=viewport content="width=device-width, initial-scale=1">\n'
        f"<title>{_e(title)}</title>\n<style>{_CSS}</style>\n</head>\n<body>\n<main>\n"
        + "\n".join(sections)
        + "\n<footer>Written by codesign report from the results file alone; every value "
        "above is read from it or recomputed from it.</footer>\n</main>\n</body>\n</html>\n"
    )
    target.parent.mkdir(parents=True, exist_ok=True)
    partial = target.with_name(target.name + ".part")
    partial.write_text(page, encoding="utf-8")
    os.replace(partial, target)
    return target
