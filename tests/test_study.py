"""Tests of codesign.study: the shipped studies load, defaults are real, bad files are named.

The malformed studies are variations of one minimal valid study; each must raise a
StudyError naming the dotted key, and the CLI must turn it into exit code 2 with a
single stderr line naming the key.
"""

from __future__ import annotations

import dataclasses
import math
import pickle
import tomllib
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import gripper_topologies
from codesign import study
from codesign.app import compose
from codesign.cli import main
from codesign.contact import HertzCoulomb, HertzWalton, LinearSpring
from codesign.errors import StudyError
from codesign.objects import Circle, Ellipse, Polygon, SplineShape

ROOT = Path(__file__).resolve().parents[1]
STUDIES = sorted((ROOT / "studies").glob("*.toml"))

MINIMAL = """\
name = "minimal"

[object]
shape = "circle"
r = 0.04
pose = [0.0, 0.12, 0.0]
density = 850.0
thickness = 0.05

[contact]
G = 1e6
nu = 0.45
mu = 0.6
f_min = 1.0
f_max = 20.0

[gripper]
topology = "parallel_jaw"
"""


def _write(tmp_path: Path, text: str, name: str = "case.toml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


# ---- the shipped studies ----


def test_the_studies_folder_holds_the_five_documented_studies():
    names = {p.stem for p in STUDIES}
    assert names >= {
        "whole_arm_ellipse",
        "two_finger_trapezoid",
        "fixture_coin_snapping",
        "fruit_parallel_jaw",
        "plan_parallel_jaw",
    }


@pytest.mark.parametrize("path", STUDIES, ids=lambda p: p.stem)
def test_every_shipped_study_loads_and_round_trips_through_dumps(path):
    s = study.load(path)
    assert s.source_text == path.read_text(encoding="utf-8")
    assert s.path == path
    assert s.name == path.stem  # each file names itself after its file
    again = study.loads(study.dumps(s))
    assert again == s
    assert study.dumps(again) == study.dumps(s)


def test_whole_arm_study_matches_the_seed_000_example():
    s = study.load(ROOT / "studies" / "whole_arm_ellipse.toml")
    (obj,) = s.objects
    assert (obj.shape, obj.a, obj.b, obj.pose) == ("ellipse", 0.12, 0.08, (0.02, 0.17, 0.0))
    # mass of a uniform elliptic prism, closed form ρ·t·π·a·b
    np.testing.assert_allclose(obj.mass_properties().mass, 950 * 0.06 * math.pi * 0.12 * 0.08)
    assert s.topology.name == "whole_arm_2r"
    np.testing.assert_allclose([p.radius for p in s.topology.pads], [0.03, 0.03])
    link1 = s.gripper.dimension("link1_length")
    assert (link1.lower, link1.upper, link1.cells) == (0.45, 0.8, 2)
    assert link1.edges == (0.45, 0.625, 0.8)
    assert s.control.structure == "scalar" and s.loads.gravity
    assert s.loads.gravity_vector == (0.0, -9.81)
    assert (s.contact.G, s.contact.nu, s.contact.mu, s.contact.b_n) == (0.5e6, 0.47, 0.8, 100.0)
    assert s.maps.sections == (("kpas", "kdas"), ("kps", "kds"))


def test_trapezoid_study_uses_the_seed_001_aluminium():
    s = study.load(ROOT / "studies" / "two_finger_trapezoid.toml")
    law = s.contact.build_law()
    assert isinstance(law, HertzWalton)
    assert (law.G, law.nu, law.b_n, law.b_t) == (25.86e9, 0.33, 1.0, 0.01)
    assert s.topology.n_joints == 0 and s.gain_names == () and s.maps.sections == ()
    np.testing.assert_allclose([p.radius for p in s.topology.pads], [0.01, 0.01])
    # trapezoid 60/40 mm wide, 40 mm high: area (0.06 + 0.04)/2 · 0.04 = 2e-3 m²
    np.testing.assert_allclose(s.objects[0].mass_properties().mass, 2700 * 0.01 * 2e-3)


def test_fruit_study_designs_one_gripper_for_three_objects():
    s = study.load(ROOT / "studies" / "fruit_parallel_jaw.toml")
    assert [o.name for o in s.objects] == ["apple_small", "apple_medium", "apple_large"]
    for o in s.objects[:2]:  # a slice 4r/3 thick weighs as much as the sphere
        np.testing.assert_allclose(
            o.mass_properties().mass, 850 * 4 / 3 * math.pi * o.r**3, rtol=1e-5
        )
    assert s.gripper.n_cells == 4


def test_plan_study_fixes_every_dimension():
    s = study.load(ROOT / "studies" / "plan_parallel_jaw.toml")
    assert s.gripper.free_dimensions == ()
    dims = {d.name: (d.lower, d.upper, d.nominal) for d in s.gripper.dimensions}
    assert dims["finger_length"] == (0.1, 0.1, 0.1)
    np.testing.assert_allclose(s.topology.dimension_nominal, [0.0, 0.02, 0.1, 0.012])


# ---- defaults and resolution ----


def test_minimal_study_fills_in_real_defaults():
    s = study.loads(MINIMAL)
    c = s.contact
    assert (c.law, c.b_n, c.b_t, c.damping, c.pairing, c.friction_margin) == (
        "hertz-walton",
        0.0,
        0.0,
        "linear",
        "elastic-rigid",
        0.9,
    )
    ctl = s.control
    assert (ctl.structure, ctl.stability, ctl.margin_min, ctl.sigma_min) == (
        "scalar",
        "criterion",
        0.0,
        0.0,
    )
    assert (ctl.kp_min, ctl.kp_max, ctl.kpas_max) == (0.0, 1e4, 1e4)
    assert (ctl.kd_min, ctl.kd_max, ctl.kdas_max, ctl.omega0) == (0.0, 100.0, 100.0, None)
    assert s.loads == study.LoadsSpec(
        force=(0.0, 0.0), moment=0.0, gravity=False, gravity_direction=(0.0, -1.0), g=9.81
    )
    se = s.search
    assert (se.samples, se.k, se.preselect, se.first_feasible, se.mode) == (
        64,
        2,
        True,
        False,
        "discrete",
    )
    assert (se.multistart, se.max_combinations, se.seed) == (1, None, 0)
    assert s.solver.nlpsol_options() == {}
    assert s.maps == study.MapsSpec(
        sections=(("kpas", "kdas"), ("kps", "kds")), resolution=61, span=2.0, full_grid=False
    )
    assert s.output.path == Path("results/minimal.h5")
    assert s.output.figures == Path("results/minimal_figures")
    assert s.output.chunk_size == 16
    assert s.gripper.clearance == 0.01


def test_unlisted_dimensions_and_limits_are_the_topologys_own():
    s = study.loads(MINIMAL)
    topo = gripper_topologies.load("parallel_jaw")  # built independently of the study
    g = s.gripper
    assert [d.name for d in g.dimensions] == list(topo.dimension_names)
    np.testing.assert_array_equal([d.lower for d in g.dimensions], topo.dimension_lower)
    np.testing.assert_array_equal([d.upper for d in g.dimensions], topo.dimension_upper)
    np.testing.assert_array_equal([d.nominal for d in g.dimensions], topo.dimension_nominal)
    assert all(d.cells == 1 for d in g.dimensions) and g.n_cells == 1
    np.testing.assert_array_equal(g.torque_limits, topo.torque_limits)
    np.testing.assert_array_equal(g.joint_lower, topo.joint_lower)
    np.testing.assert_array_equal(g.joint_upper, topo.joint_upper)


def test_unlisted_nominal_fixes_the_other_dimensions_at_the_topology_nominal():
    text = MINIMAL + 'unlisted = "nominal"\n[gripper.dimensions.tip_radius]\nlower = 0.005\n'
    s = study.loads(text + "upper = 0.02\ncells = 3\n")
    assert s.gripper.free_dimensions == ("tip_radius",)
    assert s.gripper.dimension("finger_length").lower == 0.08  # the topology's nominal
    assert s.gripper.n_cells == 3


def test_overrides_reach_the_effective_topology():
    text = MINIMAL + (
        "torque_limits = [30.0, inf]\njoint_upper = [0.08, 0.09]\n"
        "[gripper.dimensions.finger_length]\nlower = 0.05\nupper = 0.07\n"
        "[gripper.fixed]\npalm_x = 0.01\n"
    )
    topo = study.loads(text).topology
    np.testing.assert_array_equal(topo.torque_limits, [30.0, math.inf])
    np.testing.assert_array_equal(topo.joint_upper, [0.08, 0.09])
    d = topo.dimension("finger_length")
    # the topology's nominal 0.08 m is clipped into the study's bounds
    assert (d.lower, d.upper, d.nominal) == (0.05, 0.07, 0.07)
    assert (topo.dimension("palm_x").lower, topo.dimension("palm_x").upper) == (0.01, 0.01)


def test_default_map_sections_follow_the_controller_structure():
    s = study.loads(MINIMAL + '[control]\nstructure = "diagonal"\n')
    assert s.gain_names == ("kp_0", "kp_1", "kd_0", "kd_1")
    assert s.maps.sections == (("kp_0", "kd_0"),)
    fixture = study.loads(MINIMAL.replace('"parallel_jaw"', '"fixture"'))
    assert fixture.gain_names == () and fixture.maps.sections == ()


def test_hertz_coulomb_stick_stiffness_defaults_to_1e6():
    s = study.loads(MINIMAL.replace("f_max = 20.0", 'f_max = 20.0\nlaw = "hertz-coulomb"'))
    assert s.contact.k_stick == 1e6 and s.contact.build_law().k_stick == 1e6


def test_gravity_direction_is_normalised():
    s = study.loads(MINIMAL + "[loads]\ngravity = true\ngravity_direction = [3, -4]\ng = 10\n")
    assert s.loads.gravity_direction == (0.6, -0.8)
    np.testing.assert_allclose(s.loads.gravity_vector, (6.0, -8.0))


def test_build_shape_returns_the_objects_shapes():
    base = 'name = "x"\npose = [0, 0, 0]\nmass = 0.2\n'
    cases = {
        'shape = "circle"\nr = 0.05': Circle(0.05),
        'shape = "ellipse"\na = 0.05\nb = 0.03': Ellipse(0.05, 0.03),
        'shape = "polygon"\nvertices = [[0, 0], [0.04, 0], [0, 0.03]]': None,
    }
    for body, expected in cases.items():
        text = MINIMAL.replace(
            'shape = "circle"\nr = 0.04\npose = [0.0, 0.12, 0.0]\ndensity = 850.0\n'
            "thickness = 0.05",
            base + body,
        )
        shape = study.loads(text).objects[0].build_shape()
        if expected is None:
            assert isinstance(shape, Polygon)
            np.testing.assert_allclose(shape.area, 0.5 * 0.04 * 0.03)  # right triangle
        else:
            assert shape == expected


def test_mass_given_gives_the_uniform_disk_inertia():
    text = MINIMAL.replace("density = 850.0\nthickness = 0.05", "mass = 0.3")
    props = study.loads(text).objects[0].mass_properties()
    np.testing.assert_allclose(props.mass, 0.3)
    np.testing.assert_allclose(props.inertia, 0.5 * 0.3 * 0.04**2)  # ½ m r²


def test_spline_csv_and_topology_module_resolve_relative_to_the_study_file(tmp_path, monkeypatch):
    folder = tmp_path / "project"
    folder.mkdir()
    t = np.linspace(0, 2 * np.pi, 24, endpoint=False)
    rows = "\n".join(f"{0.05 * np.cos(a):.9f},{0.03 * np.sin(a):.9f}" for a in t)
    (folder / "contour.csv").write_text("x,y\n" + rows + "\n")
    (folder / "my_fixture.py").write_text(
        "from gripper_topologies.fixture import build as _build\n\n"
        "def build(**options):\n    return _build(k=3, **options)\n"
    )
    text = (
        MINIMAL.replace('shape = "circle"\nr = 0.04', 'shape = "spline"\ncsv = "contour.csv"')
        .replace('topology = "parallel_jaw"', 'topology = "my_fixture.py"')
        .replace('name = "minimal"', 'name = "relative"')
    )
    path = _write(folder, text, "relative.toml")
    monkeypatch.chdir(tmp_path)  # a different current directory
    s = study.load(Path("project") / "relative.toml")
    assert s.objects[0].csv == folder / "contour.csv"
    assert isinstance(s.objects[0].build_shape(), SplineShape)
    assert Path(s.gripper.topology) == folder / "my_fixture.py"
    assert s.topology.n_pads == 3 and s.search.k == 3
    assert study.loads(study.dumps(s)) == s
    assert path.exists()


@pytest.mark.parametrize(
    ("body", "cls"),
    [
        ("", HertzWalton),
        ('law = "hertz-coulomb"\nk_stick = 2e6', HertzCoulomb),
    ],
)
def test_build_law_returns_the_configured_hertz_law(body, cls):
    s = study.loads(MINIMAL.replace("f_max = 20.0", "f_max = 20.0\n" + body))
    law = s.contact.build_law()
    assert isinstance(law, cls)
    assert (law.G, law.nu, law.mu) == (1e6, 0.45, 0.6)


def test_build_law_returns_linear_springs():
    text = MINIMAL.replace("G = 1e6\nnu = 0.45", 'law = "linear"\nk_n = 2e4\nk_t = 1e4')
    law = study.loads(text).contact.build_law()
    assert isinstance(law, LinearSpring) and (law.k_n, law.k_t) == (2e4, 1e4)


def test_solver_options_pass_through_verbatim():
    text = MINIMAL + '[solver]\n"ipopt.max_iter" = 200\n"ipopt.mu_strategy" = "adaptive"\n'
    s = study.loads(text + "print_time = false\n")
    assert s.solver.nlpsol_options() == {
        "ipopt.max_iter": 200,
        "ipopt.mu_strategy": "adaptive",
        "print_time": False,
    }


def test_attempt_policy_keys_set_the_policy_and_leave_ipopts_options_alone():
    text = MINIMAL + ('[solver]\nattempts = [150, 80, 40]\nretry_on = ["Stalled"]\n'
                      'screen = false\nstall_window = 0\n"ipopt.tol" = 1e-7\n')  # fmt: skip
    s = study.loads(text)
    assert s.solver.nlpsol_options() == {"ipopt.tol": 1e-7}
    policy = compose.solve_policy(s)
    assert policy.max_iter == (150, 80, 40) and policy.retry_on == ("Stalled",)
    assert not policy.screen and policy.stall_window == 0
    # IPOPT's own cap follows the largest attempt or extension unless the study sets it
    assert policy.extend_to == 3000  # the default: promising attempts may go on to 3000
    assert dict(compose.nlp_options(s).ipopt)["max_iter"] == 3000
    no_extension = study.loads(text + "extend_to = 0\n")
    assert compose.solve_policy(no_extension).extend_to == 0
    assert dict(compose.nlp_options(no_extension).ipopt)["max_iter"] == 150
    capped = study.loads(text + '"ipopt.max_iter" = 60\n')
    assert dict(compose.nlp_options(capped).ipopt)["max_iter"] == 60
    assert compose.solve_policy(study.loads(MINIMAL)).max_iter == (200, 100)  # the default


def test_a_hand_built_study_equals_the_loaded_one():
    built = study.Study(
        name="minimal",
        objects=(
            study.ObjectSpec(
                shape="circle", r=0.04, pose=(0, 0.12, 0), density=850, thickness=0.05
            ),
        ),
        contact=study.ContactSpec(G=1e6, nu=0.45, mu=0.6, f_min=1, f_max=20),
        gripper=study.GripperSpec(topology="parallel_jaw"),
    )
    assert built == study.loads(MINIMAL)


def test_minimal_study_round_trips_and_dumps_is_valid_toml():
    s = study.loads(MINIMAL)
    text = study.dumps(s)
    data = tomllib.loads(text)  # the standard parser accepts it
    assert data["contact"]["friction_margin"] == 0.9  # defaults are written out
    assert set(data["gripper"]["dimensions"]) == set(s.topology.dimension_names)
    assert study.loads(text) == s


@settings(max_examples=25, deadline=None)
@given(
    r=st.floats(1e-3, 0.09),
    density=st.floats(1.0, 2e4),
    pose=st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-math.pi, math.pi)),
    mu=st.floats(0.01, 2.0),
    margin=st.floats(1e-6, 1.0),
)
def test_dumps_then_loads_is_the_identity_on_random_values(r, density, pose, mu, margin):
    s = dataclasses.replace(
        study.loads(MINIMAL),
        objects=(
            study.ObjectSpec(shape="circle", r=r, pose=pose, density=density, thickness=0.01),
        ),
        contact=study.ContactSpec(G=1e6, nu=0.45, mu=mu, f_min=1, f_max=2, friction_margin=margin),
    )
    assert study.loads(study.dumps(s)) == s


def test_study_and_errors_pickle_for_worker_processes():
    s = study.loads(MINIMAL)
    assert pickle.loads(pickle.dumps(s)) == s
    with pytest.raises(study.InvalidStudyKey) as info:
        study.loads(MINIMAL.replace("nu = 0.45", "nu = 0.7"))
    again = pickle.loads(pickle.dumps(info.value))
    assert str(again) == str(info.value) and again.key == "contact.nu"


# ---- malformed studies ----

C_OBJ = 'shape = "circle"\nr = 0.04\npose = [0.0, 0.12, 0.0]\ndensity = 850.0\nthickness = 0.05'
CONTACT = "[contact]\nG = 1e6\nnu = 0.45\nmu = 0.6\nf_min = 1.0\nf_max = 20.0\n"


def _sub(old: str, new: str) -> str:
    assert old in MINIMAL, old
    return MINIMAL.replace(old, new, 1)


# (case id, study text, text the message must contain: the key, then the reason)
BAD = [
    ("missing_radius", _sub("r = 0.04\n", ""), ["object.r", "missing"]),
    ("negative_radius", _sub("r = 0.04", "r = -0.04"), ["object.r = -0.04", "> 0"]),
    ("radius_string", _sub("r = 0.04", 'r = "4 cm"'), ["object.r", "a string"]),
    ("radius_bool", _sub("r = 0.04", "r = true"), ["object.r = true", "a boolean"]),
    ("nu_above_half", _sub("nu = 0.45", "nu = 0.7"), ["contact.nu = 0.7", "(-1, 0.5]"]),
    ("mu_zero", _sub("mu = 0.6", "mu = 0.0"), ["contact.mu = 0.0", "> 0"]),
    ("mu_negative", _sub("mu = 0.6", "mu = -0.2"), ["contact.mu = -0.2"]),
    ("f_min_above_f_max", _sub("f_min = 1.0", "f_min = 30.0"), ["contact.f_min = 30.0", "f_max"]),
    ("missing_f_max", _sub("f_max = 20.0\n", ""), ["contact.f_max", "missing required key"]),
    ("G_string", _sub("G = 1e6", 'G = "1 MPa"'), ["contact.G", "a string"]),
    (
        "unknown_topology",
        _sub('"parallel_jaw"', '"parallel_jaws"'),
        ["gripper.topology", "did you mean 'parallel_jaw'", "whole_arm_2r"],
    ),
    ("unknown_key", _sub("r = 0.04", 'r = 0.04\ncolour = "red"'), ["object.colour", "unknown key"]),
    ("misspelled_key", _sub("mu = 0.6", "muu = 0.6"), ["contact.muu", "did you mean 'mu'"]),
    ("wrong_case_key", _sub("G = 1e6", "g = 1e6"), ["contact.g", "did you mean 'G'"]),
    ("unknown_table", MINIMAL + "[outputs]\nchunk_size = 4\n", ["outputs", "'output'"]),
    ("bad_toml_syntax", _sub("nu = 0.45", "nu = = 0.45"), ["invalid TOML", "line 12"]),
    ("empty_file", "", ["object", "[object]", "[contact]", "[gripper]"]),
    ("missing_contact", MINIMAL.replace(CONTACT, ""), ["contact", "missing required table"]),
    (
        "unknown_dimension",
        MINIMAL + "[gripper.dimensions.finger_lenght]\nlower = 0.05\nupper = 0.1\n",
        ["gripper.dimensions.finger_lenght", "did you mean 'finger_length'"],
    ),
    (
        "lower_above_upper",
        MINIMAL + "[gripper.dimensions.finger_length]\nlower = 0.1\nupper = 0.05\n",
        ["gripper.dimensions.finger_length.lower = 0.1", "upper"],
    ),
    (
        "length_can_reach_zero",
        MINIMAL + "[gripper.dimensions.finger_length]\nlower = 0.0\nupper = 0.05\n",
        ["gripper.dimensions.finger_length.lower", "not > 0"],
    ),
    (
        "zero_cells",
        MINIMAL + "[gripper.dimensions.tip_radius]\nlower = 0.01\nupper = 0.02\ncells = 0\n",
        ["gripper.dimensions.tip_radius.cells = 0"],
    ),
    ("gain_bound_infinite", MINIMAL + "[control]\nkp_max = inf\n", ["control.kp_max = inf"]),
    ("gain_bound_negative", MINIMAL + "[control]\nkd_max = -1.0\n", ["control.kd_max = -1.0"]),
    ("gain_min_above_max", MINIMAL + "[control]\nkp_min = 2e4\n", ["control.kp_min", "kp_max"]),
    ("margin_one", MINIMAL + "[control]\nmargin_min = 1.0\n", ["control.margin_min = 1.0"]),
    ("bad_structure", MINIMAL + '[control]\nstructure = "diag"\n', ["control.structure"]),
    (
        "bad_section_gain",
        MINIMAL + '[maps]\nsections = [["kpas", "kdass"]]\n',
        ['maps.sections[0][1] = "kdass"', "did you mean 'kdas'"],
    ),
    ("maps_low_resolution", MINIMAL + "[maps]\nresolution = 3\n", ["maps.resolution = 3"]),
    ("density_and_mass", _sub("thickness = 0.05", "thickness = 0.05\nmass = 0.3"), ["object.mass"]),
    (
        "neither_density_nor_mass",
        _sub("density = 850.0\n", ""),
        ["object.density", "density", "mass"],
    ),
    ("density_without_thickness", _sub("thickness = 0.05\n", ""), ["object.thickness"]),
    ("unknown_shape", _sub('"circle"', '"circel"'), ["object.shape", "did you mean 'circle'"]),
    ("foreign_shape_key", _sub("r = 0.04", "r = 0.04\na = 0.05"), ["object.a", "does not apply"]),
    ("short_pose", _sub("[0.0, 0.12, 0.0]", "[0.0, 0.12]"), ["object.pose", "3 entries"]),
    ("unknown_law", _sub("G = 1e6", 'law = "hertz"\nG = 1e6'), ["contact.law", "hertz-walton"]),
    ("foreign_law_key", _sub("G = 1e6", "G = 1e6\nk_n = 1e4"), ["contact.k_n", "does not apply"]),
    (
        "friction_margin_above_one",
        _sub("f_max = 20.0", "f_max = 20.0\nfriction_margin = 1.5"),
        ["contact.friction_margin = 1.5"],
    ),
    ("k_not_pad_count", MINIMAL + "[search]\nk = 3\n", ["search.k = 3", "2 pads"]),
    ("too_few_samples", MINIMAL + "[search]\nsamples = 2\n", ["search.samples = 2"]),
    ("float_samples", MINIMAL + "[search]\nsamples = 24.0\n", ["search.samples = 24.0"]),
    ("bad_search_mode", MINIMAL + '[search]\nmode = "grid"\n', ["search.mode"]),
    ("zero_gravity_direction", MINIMAL + "[loads]\ngravity_direction = [0, 0]\n", ["loads."]),
    ("gravity_string", MINIMAL + '[loads]\ngravity = "yes"\n', ["loads.gravity", "true or false"]),
    (
        "unprefixed_ipopt_option",
        MINIMAL + "[solver]\nmax_iter = 200\n",
        ["solver.max_iter = 200", '"ipopt.max_iter"'],
    ),
    (
        "nested_solver_table",
        MINIMAL + "[solver]\nipopt.max_iter = 200\n",
        ["solver.ipopt", "nested tables"],
    ),
    (
        "unknown_ipopt_option",
        MINIMAL + '[solver]\n"ipopt.max_itr" = 200\n',
        ['solver."ipopt.max_itr"', "max_itr"],
    ),
    ("bad_ipopt_value", MINIMAL + '[solver]\n"ipopt.tol" = -1.0\n', ['solver."ipopt.tol"']),
    ("casadi_option_type", MINIMAL + '[solver]\nprint_time = "no"\n', ["solver.print_time"]),
    ("zero_attempt", MINIMAL + "[solver]\nattempts = [200, 0]\n", ["solver.attempts[1] = 0"]),
    ("no_attempts", MINIMAL + "[solver]\nattempts = []\n", ["solver.attempts", "1 to 20"]),
    (
        "unknown_retry_status",
        MINIMAL + '[solver]\nretry_on = ["Max_Iter"]\n',
        ["solver.retry_on[0]", "Maximum_Iterations_Exceeded"],
    ),
    ("stall_factor_zero", MINIMAL + "[solver]\nstall_factor = 0.0\n", ["solver.stall_factor"]),
    ("screen_string", MINIMAL + '[solver]\nscreen = "yes"\n', ["solver.screen", "true or false"]),
    ("zero_chunk_size", MINIMAL + "[output]\nchunk_size = 0\n", ["output.chunk_size = 0"]),
    ("bad_topology_option", MINIMAL + "[gripper.options]\ntravel = -1.0\n", ["gripper.options"]),
    ("unknown_topology_option", MINIMAL + "[gripper.options]\ncolour = 1\n", ["gripper.options"]),
    (
        "fixed_and_bounded",
        MINIMAL
        + "[gripper.dimensions.palm_x]\nlower = 0.0\nupper = 0.1\n[gripper.fixed]\npalm_x = 0.0\n",
        ["gripper.fixed.palm_x", "also given"],
    ),
    ("fixed_unknown", MINIMAL + "[gripper.fixed]\npalm_z = 0.0\n", ["gripper.fixed.palm_z"]),
    (
        "dimension_not_a_table",
        MINIMAL + "[gripper.dimensions]\nfinger_length = 0.1\n",
        ["gripper.dimensions.finger_length = 0.1", "[gripper.fixed]"],
    ),
    (
        "short_torque_limits",
        _sub('"parallel_jaw"', '"parallel_jaw"\ntorque_limits = [50.0]'),
        ["gripper.torque_limits", "2 entries"],
    ),
    (
        "negative_torque_limit",
        _sub('"parallel_jaw"', '"parallel_jaw"\ntorque_limits = [50.0, -1.0]'),
        ["gripper.torque_limits[1] = -1.0"],
    ),
    (
        "joint_limits_reversed",
        _sub('"parallel_jaw"', '"parallel_jaw"\njoint_lower = [0.2, 0.0]'),
        ["gripper.joint_lower[0] = 0.2", "joint_upper"],
    ),
    (
        "self_intersecting_polygon",
        _sub(
            'shape = "circle"\nr = 0.04', 'shape = "polygon"\nvertices = [[0,0],[1,1],[1,0],[0,1]]'
        ),
        ["object.vertices", "self-intersecting"],
    ),
    (
        "spline_points_and_csv",
        _sub(
            'shape = "circle"\nr = 0.04',
            'shape = "spline"\npoints = [[0,0],[1,0],[0,1]]\ncsv = "x.csv"',
        ),
        ["object.points", "exactly one"],
    ),
    (
        "spline_csv_missing",
        _sub('shape = "circle"\nr = 0.04', 'shape = "spline"\ncsv = "no_such.csv"'),
        ["object.csv", "no_such.csv"],
    ),
    (
        "duplicate_object_names",
        MINIMAL.replace("[object]\n" + C_OBJ, ("[[object]]\nname = 'a'\n" + C_OBJ + "\n") * 2),
        ["object[1].name", "duplicate"],
    ),
    (
        "bad_second_object",
        MINIMAL.replace(
            "[object]\n" + C_OBJ,
            "[[object]]\n" + C_OBJ + "\n[[object]]\n" + C_OBJ.replace("r = 0.04", "r = 0"),
        ),
        ["object[1].r = 0"],
    ),
    ("object_not_a_table", MINIMAL.replace("[object]\n" + C_OBJ, "object = 3"), ["object = 3"]),
]


def test_there_are_at_least_thirty_malformed_cases():
    assert len(BAD) >= 30
    assert len({case for case, _, _ in BAD}) == len(BAD)


@pytest.mark.parametrize(("text", "expected"), [b[1:] for b in BAD], ids=[b[0] for b in BAD])
def test_malformed_study_raises_a_study_error_naming_the_key(tmp_path, text, expected):
    path = _write(tmp_path, text)
    with pytest.raises(StudyError) as info:
        study.load(path)
    message = str(info.value)
    assert message.startswith(f"{path}: ")  # the file comes first
    for part in expected:
        assert part in message, message
    assert "\n" not in message


@pytest.mark.parametrize(("text", "expected"), [b[1:] for b in BAD], ids=[b[0] for b in BAD])
def test_malformed_study_makes_check_exit_2_with_one_stderr_line(tmp_path, capsys, text, expected):
    path = _write(tmp_path, text)
    assert main(["check", str(path)]) == 2
    out, err = capsys.readouterr()
    assert out == ""
    assert err.count("\n") == 1 and err.endswith("\n")
    assert str(path) in err and expected[0] in err
    assert "Traceback" not in err


def test_missing_file_is_a_study_error(tmp_path):
    with pytest.raises(StudyError, match="not found"):
        study.load(tmp_path / "nope.toml")
    with pytest.raises(StudyError, match="cannot read"):
        study.load(tmp_path)  # a directory


# ---- bounds, ranges and the code a study runs ----


def test_shipped_studies_are_plausible_within_the_bounds_and_run_no_module():
    for path in STUDIES:
        s = study.load(path)
        assert s.warnings == (), path
        assert s.topology_module is None
        combos = math.perm(s.search.samples, s.search.k)
        assert len(s.objects) * combos * s.gripper.n_cells <= study.MAX_SOLVES


@pytest.mark.parametrize(
    ("edit", "key", "reason"),
    [
        (("[gripper]", "[search]\nsamples = 100001\n\n[gripper]"), "search.samples", "[3, 100000]"),
        (("[gripper]", "[search]\nsamples = 8.0\n\n[gripper]"), "search.samples",
         "write 8 without a decimal point"),
        (("[gripper]", "[maps]\nresolution = 1001\n\n[gripper]"), "maps.resolution", "[5, 1000]"),
        (("[gripper]", "[search]\nsamples = 1001\n\n[gripper]"), "search.samples",
         "the bound is 1,000,000 solves"),
    ],
    ids=["samples_range", "samples_float", "resolution_range", "solves_bound"],
)  # fmt: skip
def test_sizes_are_bounded_with_the_key_and_the_reason(edit, key, reason):
    with pytest.raises(StudyError) as info:
        study.loads(MINIMAL.replace(*edit))
    message = str(info.value)
    assert f"{key} = " in message and reason in message, message


def test_implausible_values_are_warnings_not_errors():
    s = study.loads(MINIMAL.replace("r = 0.04", "r = 40.0").replace("G = 1e6", "G = 0.5"))
    assert len(s.warnings) == 2
    radius, modulus = s.warnings
    assert radius.startswith("object.r = 40.0: 40 m is outside") and "millimetres" in radius
    assert modulus.startswith("contact.G = 0.5: 0.5 Pa is outside") and "MPa" in modulus
    assert set(study.PLAUSIBLE_RANGES) >= {"size", "G", "density", "angle", "mass"}


def test_a_study_names_the_topology_module_it_runs(tmp_path):
    module = tmp_path / "jaw.py"
    module.write_text("from gripper_topologies.parallel_jaw import build\n")
    s = study.loads(MINIMAL.replace('"parallel_jaw"', f'"{module}"'))
    assert s.topology_module == module
    assert s.topology.name == "parallel_jaw"


def test_a_topology_module_that_raises_is_one_study_error(tmp_path):
    module = tmp_path / "broken_build.py"
    module.write_text("def build():\n    raise KeyError('pad')\n")
    with pytest.raises(StudyError) as info:
        study.loads(MINIMAL.replace('"parallel_jaw"', f'"{module}"'))
    message = str(info.value)
    assert "gripper.topology" in message and "build() raised KeyError: 'pad'" in message
    assert "\n" not in message
