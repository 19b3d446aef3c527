"""Every shipped study, run end to end, and every verb on its output, asserting on content.

Each study runs as shipped except for a documented ``--set`` override that makes it
smaller while keeping its meaning (fewer boundary samples, coarser maps):
:data:`REDUCED`. The checks are independent of the code that wrote the file: a
stored design is rebuilt from the study TOML and must reproduce its stored
matrices (``design_point``), its eigenvalues are recomputed here with numpy, the
certified share of a stored map is counted from its cells, and the grasp-region
map must contain the design's own grasp. (``thresholds`` on the trapezoid study is
tested in ``test_app_thresholds.py``.)
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest
from matplotlib.image import imread

from codesign import results
from codesign.app import stored
from codesign.cli import main

STUDIES = Path(__file__).resolve().parents[1] / "studies"

REDUCED = {
    "whole_arm_ellipse": ["search.samples=10", "maps.resolution=31"],
    "fruit_parallel_jaw": ["search.samples=10", "search.refine_per_object=1", "maps.resolution=21"],
    "fixture_coin_snapping": ["search.samples=16"],
    # 4 of the 20 items (2 ovals, 2 boxes: the first members of each family)
    "family_parallel_jaw": [
        "family.ell.count=2",
        "family.box.count=2",
        "search.samples=8",
        "maps.resolution=21",
    ],
    "two_finger_trapezoid": ["search.samples=24"],
    "plan_parallel_jaw": ["search.samples=12"],
    "table1_three_finger": ["search.samples=12"],
}
"""The ``--set`` overrides of each study's test run (same study, fewer samples)."""

PLANNED = ("plan_parallel_jaw", "table1_three_finger")
"""Studies of a given gripper: ``codesign plan`` (Algorithm 6.2), not ``run``."""


def test_every_shipped_study_has_a_test_run():
    assert sorted(p.stem for p in STUDIES.glob("*.toml")) == sorted(REDUCED)


def _sets(name: str) -> list[str]:
    return [a for s in REDUCED[name] for a in ("--set", s)]


@pytest.fixture(  # each study's tests on one worker, the studies spread over the workers
    scope="module",
    params=[pytest.param(n, marks=pytest.mark.xdist_group(f"study_{n}")) for n in sorted(REDUCED)],
)
def run(request, tmp_path_factory):
    name = request.param
    out = tmp_path_factory.mktemp(name) / f"{name}.h5"
    verb = "plan" if name in PLANNED else "run"
    extra = [] if verb == "plan" else ["--workers", "2"]
    code = main([verb, str(STUDIES / f"{name}.toml"), "--quiet", "--output", str(out),
                 *extra, *_sets(name)])  # fmt: skip
    assert out.exists(), f"{verb} {name} wrote no results file (exit {code})"
    return name, out, code


def _designs(path):
    with results.open(path, warn=False) as f:
        return dict(f.designs)


@pytest.mark.slow
def test_a_study_ends_with_a_complete_file_and_an_exit_code_that_matches_it(run):
    name, path, code = run
    with results.open(path, warn=False) as f:
        assert f.complete
        designs, refinement = dict(f.designs), f.refinement
    if name in PLANNED:
        assert code == 0 and designs
        return
    assert code in (0, 1)
    assert (code == 0) == bool(designs and (refinement is None or refinement.success.all()))
    if refinement is not None and not refinement.success.all():
        for obj, ok, why in zip(refinement.object, refinement.success, refinement.message,
                                strict=True):  # fmt: skip
            assert ok or why, f"{obj} not served without a reason"


@pytest.mark.slow
def test_every_stored_design_rebuilds_from_the_file_and_its_eigenvalues_decay(run):
    _, path, _ = run
    for design_id, d in _designs(path).items():
        stored.design_point(path, design_id)  # raises if the rebuilt D, Kp, Kd differ
        n = d.D.shape[0]
        a = np.block([[np.zeros((n, n)), np.eye(n)],
                      [-np.linalg.solve(d.D, d.Kp), -np.linalg.solve(d.D, d.Kd)]])  # fmt: skip
        sigma = -np.max(np.linalg.eigvals(a).real)
        assert d.success and sigma > 0, design_id
        np.testing.assert_allclose(sigma, d.decay_rate, rtol=1e-8)


@pytest.mark.slow
def test_certified_implies_feasible_in_every_table_and_design(run):
    _, path, _ = run
    with results.open(path, warn=False) as f:
        view = f.feasibility
        tables = [] if view is None else list(view.tables.values())
        designs = dict(f.designs)
    for table in tables:
        wrong = np.argwhere(table.certified & ~table.feasible)
        assert wrong.size == 0, f"{table.scenario}: certified but not feasible at {wrong[:5]}"
        failed = table.done & ~table.feasible
        assert not np.any(table.certified[failed])
    for design_id, d in designs.items():
        assert not d.certified or d.success, f"{design_id} is certified but not verified"


@pytest.mark.slow
def test_show_names_the_study_its_status_and_every_design(run, capsys):
    name, path, _ = run
    assert main(["show", str(path)]) == 0
    text = capsys.readouterr().out
    assert f"study {name!r}" in text and "status complete" in text
    for design_id in _designs(path):
        assert design_id in text
        assert main(["show", str(path), "--design", design_id]) == 0
        one = capsys.readouterr().out
        d = _designs(path)[design_id]
        for n in d.dimension_names:  # every dimension with its value and unit
            assert re.search(rf"{n} = \S+ m\b", one), (n, one)
        for n in d.gain_names:
            assert re.search(rf"{n} = \S+ N\S*/(rad|m)\b", one), (n, one)
        assert "decay rate" in one and "1/s" in one, one
        # pads are numbered from 1, as in the CSV's pad1, pad2 and the figures
        k = len(d.contacts.f_n)
        assert all(f"pad {i}: f_n = " in one for i in range(1, k + 1)) and "pad 0" not in one
    # run and plan name their designs alike, so `--design design0` works on every file
    assert all(re.fullmatch(r"design\d+", i) for i in _designs(path)), list(_designs(path))


@pytest.mark.slow
def test_simulate_reports_the_eigenvalue_rate_within_five_percent(run, capsys):
    _, path, _ = run
    for design_id, d in _designs(path).items():
        capsys.readouterr()
        assert main(["simulate", str(path), "--design", design_id]) == 0
        out = capsys.readouterr().out  # "design0: decays; fitted rate 12.3 1/s vs ..."
        found = re.search(rf"^{design_id}: (\w[\w ]*); fitted rate (\S+) 1/s", out, re.M)
        assert found, out
        verdict, rate = found[1], float(found[2])
        assert verdict == "decays", out
        assert math.isclose(rate, d.decay_rate, rel_tol=0.05), (rate, d.decay_rate)


@pytest.mark.slow
def test_stored_maps_frame_a_certified_region_that_covers_a_quarter_of_the_frame(run):
    _, path, _ = run
    with results.open(path, warn=False) as f:
        maps = dict(f.maps)
        designs = dict(f.designs)
    for design_id, d in designs.items():
        if not len(d.gains) or not d.certified:
            continue
        certified = [m for n, m in maps.items() if m.design == design_id and
                     not n.endswith(("_stable", "_auto"))]  # fmt: skip
        assert certified, f"no certified-frame map of {design_id}"
        for m in certified:
            share = float(np.mean(np.asarray(m.certified, dtype=bool)))
            assert share >= 0.25, (m.name, share)
            for ax in m.axes:  # the design's own gains lie inside the frame
                g = d.gains[list(d.gain_names).index(ax)]
                assert m.values[ax].min() <= g <= m.values[ax].max(), (m.name, ax)


@pytest.mark.slow
def test_map_verb_adds_a_gain_map_and_a_region_map_that_holds_the_designs_grasp(run, capsys):
    _, path, _ = run
    for design_id, d in _designs(path).items():
        if len(d.gain_names) >= 2:
            a, b = d.gain_names[0], d.gain_names[1]
            assert main(["map", str(path), "--design", design_id, "--axes", f"{a},{b}",
                         "--res", "11"]) == 0  # fmt: skip
        if len(d.contacts.pad_names) != 2:  # a grasp-region map is over (s1, s2): k = 2 only
            assert main(["map", str(path), "--design", design_id, "--axes", "s1,s2"]) == 2
            assert "k = 2 pads" in capsys.readouterr().err
            continue
        assert main(["map", str(path), "--design", design_id, "--axes", "s1,s2"]) == 0
        with results.open(path, warn=False) as f:
            region = f.regions[f"{design_id}_regions"]
            combos = f.combinations.get(d.scenario)
            plans = f.plans
        if combos is not None:
            i, j = np.asarray(combos.indices)[d.combination]
        else:  # a planned grasp: its boundary fractions
            s = plans[d.scenario].best_s
            i, j = (int(np.argmin(np.abs(region.s1 - v))) for v in s)
        assert region.feasible[i, j], f"{design_id}'s own grasp ({i}, {j}) is not in its region"
    capsys.readouterr()


@pytest.mark.slow
def test_plot_writes_figures_that_show_something(run, tmp_path, capsys):
    _, path, _ = run
    out = tmp_path / "figs"
    assert main(["plot", str(path), "--out", str(out), "--format", "png"]) == 0
    pngs = sorted(out.glob("*.png"))
    assert pngs and sorted(out.iterdir()) == pngs  # the format asked for, and only it
    with results.open(path, warn=False) as f:
        several = f.refinement is not None and len(f.refinement.object) > 1
    assert (out / "served_objects.png" in pngs) == several  # what one gripper serves
    for png in pngs:
        img = imread(png)
        assert img.std() > 0.02, f"{png.name} is blank"
    capsys.readouterr()


@pytest.mark.slow
def test_a_study_of_several_objects_reports_every_objects_verdict_with_the_one_gripper(
    run, tmp_path, capsys
):
    name, path, _ = run
    with results.open(path, warn=False) as f:
        ref, designs = f.refinement, dict(f.designs)
    if ref is None or len(ref.object) < 2:
        pytest.skip(f"{name} designs for one object")
    with results.open(path, warn=False) as f:
        objects = [str(o) for o in f.feasibility.tables]
    assert sorted(str(o) for o in ref.object) == sorted(objects)  # a verdict for every object
    for o, ok, did, why in zip(ref.object, ref.success, ref.design, ref.message, strict=True):
        if ok:  # served: a stored, certified design of that object
            d = designs[str(did)]
            assert d.scenario == str(o) and d.success and d.certified
            if name == "family_parallel_jaw":  # the shipped family: every item simulated
                assert d.simulation is not None and d.simulation.verdict == "decays", o
        else:
            assert str(why), f"{o} is not served and says not why"
    if name == "family_parallel_jaw":
        assert all(ref.success), list(ref.message)
    # the report's refinement section (the whole report draws every figure: see
    # tests/test_app_report.py) and the figure of the one list both verbs draw
    from codesign.app.figures import figure_items
    from codesign.app.report import _refinement_section

    with results.open(path, warn=False) as f:
        table = _refinement_section(f)
        items = {it.stem: it for it in figure_items(f, designs=False)}
        fig, title = items["served_objects"].draw()
    for o in objects:
        assert f"<td>{o}</td>" in table, o
    served = int(np.sum(np.asarray(ref.success)))
    assert f"serves {served} of {len(objects)} objects" in table
    assert title.startswith(f"one gripper for {len(objects)} objects: {served} served")
    assert [t.get_text() for t in fig.axes[0].get_yticklabels()] == [str(o) for o in ref.object]
    capsys.readouterr()


@pytest.mark.slow
def test_every_stored_grasp_holds_its_object_and_table1_touches_three_sides_of_the_cube(run):
    name, path, _ = run
    with results.open(path, warn=False) as f:
        designs, objects, plans = dict(f.designs), dict(f.objects), dict(f.plans)
    for design_id, d in designs.items():  # the contact forces balance weight and load
        obj = objects[d.scenario]
        load = obj.mass * np.asarray(obj.gravity) + np.asarray(obj.wrench)[:2]
        total = np.sum(d.contacts.force, axis=0)
        np.testing.assert_allclose(total, -load, atol=1e-6 * max(1.0, np.linalg.norm(load)),
                                   err_msg=design_id)  # fmt: skip
    if name == "table1_three_finger":
        best_s = plans["cube"].best_s
        assert len(best_s) == 3 and len(designs) == 1
        # the square starts at the middle of its bottom side; side i: s in ((2i-1)/8, (2i+1)/8)
        assert len({int(np.floor(4 * s + 0.5)) % 4 for s in best_s}) == 3, best_s
        (d,) = designs.values()
        assert objects["cube"].mass == pytest.approx(1.0, rel=1e-12)  # [kg] Riedel et al. (2010)
        assert np.all(np.linalg.norm(d.contacts.force, axis=1) <= 30.0 * (1 + 1e-6))  # f_max


def _groups(path) -> list[str]:
    import h5py

    names = ["/"]
    with h5py.File(path, "r") as f:
        f.visititems(lambda n, o: names.append(f"/{n}") if isinstance(o, h5py.Group) else None)
    return names


@pytest.mark.slow
def test_pint_xarray_quantifies_every_group_of_the_file(run):
    import pint_xarray  # noqa: F401  (registers the .pint accessor)
    import xarray as xr

    _, path, _ = run
    groups = _groups(path)
    assert "/designs" in groups and len(groups) > 8
    quantified = 0
    for group in groups:
        with xr.open_dataset(path, group=group, engine="h5netcdf") as ds:
            q = ds.pint.quantify()  # raised TypeError on per-entry unit arrays (layout 1.2)
            for name, var in ds.data_vars.items():
                units = var.attrs.get("units")
                if units not in (None, "") and var.dtype.kind == "f":
                    assert str(q[name].pint.units) != "None", (group, name)
                    quantified += 1
                if units is None:  # mixed units: per entry, broadcast over trailing axes
                    entry = np.asarray(var.attrs["entry_units"])
                    assert np.broadcast_shapes(entry.shape, var.shape) == var.shape
    assert quantified > 20
