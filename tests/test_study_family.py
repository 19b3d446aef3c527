"""``[[family]]`` tables: deterministic members drawn within their ranges, checked inputs."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from codesign import study
from codesign.cli import main
from codesign.errors import StudyError
from codesign.study import FamilySpec, InvalidStudyKey

DEMO = Path(__file__).resolve().parents[1] / "studies" / "whole_arm_ellipse.toml"
REST = DEMO.read_text().split("[contact]", 1)[1]  # the demo's tables after its object

ELLIPSES = """
[[family]]
name = "ell"
count = 12
seed = 3
scale = [0.7, 1.3]
[family.base]
shape = "ellipse"
a = 0.1
b = 0.06
mass = 0.5
pose = [0.02, 0.17, 0.0]
[family.vary]
pose_y = [0.16, 0.18]
"""

BOXES = """
[[family]]
name = "box"
count = 5
seed = 11
scale = [0.8, 1.2]
[family.base]
shape = "polygon"
vertices = [[-0.05, -0.04], [0.05, -0.04], [0.05, 0.04], [-0.05, 0.04]]
corner_radius = 0.01
density = 500.0
thickness = 0.05
pose = [0.02, 0.17, 0.0]
"""


def _study(*families: str, objects: str = ""):
    return study.loads('name = "family"\n' + objects + "".join(families) + "[contact]" + REST,
                       base_dir=DEMO.parent)  # fmt: skip


def test_members_are_named_in_order_with_zero_padded_numbers():
    s = _study(ELLIPSES, BOXES)
    assert [o.name for o in s.objects] == [f"ell{i:02d}" for i in range(1, 13)] + [
        f"box{i:02d}" for i in range(1, 6)
    ]


def test_the_same_seed_draws_the_same_members_and_another_seed_others():
    a, b = _study(ELLIPSES), _study(ELLIPSES)
    assert [(o.a, o.b, o.mass, o.pose) for o in a.objects] == [
        (o.a, o.b, o.mass, o.pose) for o in b.objects
    ]
    c = _study(ELLIPSES.replace("seed = 3", "seed = 4"))
    assert [o.a for o in c.objects] != [o.a for o in a.objects]


def test_scale_multiplies_every_length_by_one_factor_within_its_range():
    members = _study(ELLIPSES).objects
    s = np.array([o.a / 0.1 for o in members])
    assert np.all((s >= 0.7) & (s <= 1.3))
    np.testing.assert_allclose([o.b / 0.06 for o in members], s, rtol=1e-14)  # shape kept
    # a uniform draw of 12 spans most of the range (a check that the draws vary)
    assert s.max() - s.min() > 0.3
    for o in _study(BOXES).objects:
        factor = o.vertices[1][0] / 0.05
        np.testing.assert_allclose(np.asarray(o.vertices), factor * np.array(
            [[-0.05, -0.04], [0.05, -0.04], [0.05, 0.04], [-0.05, 0.04]]), rtol=1e-14)  # fmt: skip
        assert o.corner_radius == pytest.approx(0.01 * factor, rel=1e-14)


def test_a_given_mass_follows_the_area_and_a_density_needs_nothing():
    # same material and thickness: mass ∝ area ∝ scale²; checked against the shapes'
    # own mass properties (an area integral), not the family's arithmetic
    for o in _study(ELLIPSES).objects:
        s = o.a / 0.1
        assert o.mass == pytest.approx(0.5 * s**2, rel=1e-12)
    one = BOXES.replace("count = 5", "count = 1").replace("scale = [0.8, 1.2]", "scale = [1, 1]")
    base = _study(one)
    m0 = base.objects[0].mass_properties().mass
    for o in _study(BOXES).objects:
        s = o.vertices[1][0] / 0.05
        assert o.mass_properties().mass == pytest.approx(m0 * s**2, rel=1e-9)


def test_drawn_keys_replace_the_base_value_within_their_range():
    for o in _study(ELLIPSES).objects:
        assert 0.16 <= o.pose[1] <= 0.18 and o.pose[0] == 0.02 and o.pose[2] == 0.0


def test_families_and_objects_mix_and_names_stay_unique():
    one = (
        '[[object]]\nname = "plain"\nshape = "circle"\nr = 0.05\nmass = 0.2\n'
        "pose = [0.02, 0.17, 0.0]\n"
    )
    s = _study(ELLIPSES, objects=one)
    assert s.objects[0].name == "plain" and len(s.objects) == 13
    clash = one.replace('"plain"', '"ell03"')
    with pytest.raises(InvalidStudyKey, match="duplicate object name"):
        _study(ELLIPSES, objects=clash)


@pytest.mark.parametrize(("edit", "key"), [
    (("count = 12", "count = 0"), "family[0].count"),
    (("scale = [0.7, 1.3]", "scale = [1.3, 0.7]"), "family[0].scale"),
    (("pose_y = [0.16, 0.18]", "colour = [0.16, 0.18]"), "family[0].vary.colour"),
    (("pose_y = [0.16, 0.18]", "pose_y = [0.18, 0.16]"), "family[0].vary.pose_y"),
    (("seed = 3", "seed = -1"), "family[0].seed"),
    (("seed = 3", "sede = 3"), "family[0].sede"),
    (("a = 0.1", "a = -0.1"), "family[0].base.a"),
    (('shape = "ellipse"', 'name = "x"\nshape = "ellipse"'), "family[0].base.name"),
])  # fmt: skip
def test_a_bad_family_is_one_error_naming_its_key(edit, key, tmp_path, capsys):
    bad = ELLIPSES.replace(*edit)
    with pytest.raises(InvalidStudyKey) as err:
        _study(bad)
    assert err.value.key == key, str(err.value)
    path = tmp_path / "bad.toml"
    path.write_text('name = "family"\n' + bad + "[contact]" + REST)
    assert main(["check", str(path)]) == 2
    err_lines = capsys.readouterr().err.strip().splitlines()
    assert len(err_lines) == 1 and key in err_lines[0] and str(path) in err_lines[0]


def test_a_family_spec_checks_its_own_fields():
    with pytest.raises(InvalidStudyKey, match=r"family\.count"):
        FamilySpec(name="x", count=1001, base={"shape": "circle", "r": 0.1, "mass": 1.0})
    spec = FamilySpec(name="x", count=3, base={"shape": "circle", "r": 0.1, "mass": 1.0})
    assert spec.names == ("x01", "x02", "x03")
    assert all(t["r"] == 0.1 for t in spec.tables())  # no scale, no vary: copies of the base


def test_set_reaches_a_named_member_of_an_array_of_tables(tmp_path):
    path = tmp_path / "family.toml"
    path.write_text('name = "family"\n' + ELLIPSES + BOXES + "[contact]" + REST)
    fewer = study.load(path, {"family.ell.count": 2, "family.box.count": 1})
    assert [o.name for o in fewer.objects] == ["ell01", "ell02", "box01"]
    # the members drawn are the first ones of the full family: the stream is per member
    full = study.load(path)
    assert [o.a for o in fewer.objects[:2]] == [o.a for o in full.objects[:2]]
    moved = study.load(path, {"family.ell.vary.pose_y": [0.2, 0.2]})
    assert {o.pose[1] for o in moved.objects if o.name.startswith("ell")} == {0.2}


@pytest.mark.parametrize("key", ["family.nope.count", "family.count", "object.ell01.a"])
def test_set_into_a_missing_member_names_the_key_and_the_form_it_takes(key, tmp_path):
    path = tmp_path / "family.toml"
    path.write_text('name = "family"\n' + ELLIPSES + "[contact]" + REST)
    with pytest.raises(StudyError, match=rf"override '{key}' must be .*family\.box\.count"):
        study.load(path, {key: 1})
