"""Tests of the gain-name grammar: codesign.model.GainKind and Controller.gain_bounds."""

from __future__ import annotations

import numpy as np
import pytest

from codesign.errors import ModelError
from codesign.model import Controller, GainKind, is_antisymmetric, is_derivative


def test_scalar_gains_are_read_by_their_role():
    kinds = {k.name: k for k in Controller("scalar", 2).gain_kinds}
    assert [n for n, k in kinds.items() if k.antisymmetric] == ["kpas", "kdas"]
    assert [n for n, k in kinds.items() if k.derivative] == ["kds", "kdas"]
    assert not any(k.off_diagonal for k in kinds.values())
    assert all(k.joints == () for k in kinds.values())  # act on every joint


def test_full_structure_marks_off_diagonal_symmetric_and_skew_entries():
    kinds = Controller("full", 3).gain_kinds
    by_name = {k.name: k for k in kinds}
    assert by_name["kp_s_01"].off_diagonal and not by_name["kp_s_11"].off_diagonal
    assert by_name["kd_as_12"].antisymmetric and by_name["kd_as_12"].derivative
    assert by_name["kd_as_12"].joints == (1, 2)
    # n(n+1)/2 symmetric + n(n-1)/2 skew entries per matrix, two matrices
    assert sum(k.antisymmetric for k in kinds) == 2 * 3
    assert sum(k.off_diagonal for k in kinds) == 2 * 3


def test_gain_bounds_put_each_kind_in_its_interval():
    ctrl = Controller("full", 2)
    lo, hi = ctrl.gain_bounds(kp_min=1.0, kp_max=10.0, kd_min=0.5, kd_max=5.0, kpas_max=3.0,
                              kdas_max=2.0)  # fmt: skip
    expected = {  # written out by hand from the names
        "kp_s_00": (1.0, 10.0), "kp_s_01": (-10.0, 10.0), "kp_s_11": (1.0, 10.0),
        "kp_as_01": (-3.0, 3.0), "kd_s_00": (0.5, 5.0), "kd_s_01": (-5.0, 5.0),
        "kd_s_11": (0.5, 5.0), "kd_as_01": (-2.0, 2.0),
    }  # fmt: skip
    assert dict(zip(ctrl.gain_names, zip(lo, hi, strict=True), strict=True)) == expected
    d_lo, d_hi = Controller("diagonal", 2).gain_bounds(
        kp_min=1.0, kp_max=10.0, kd_min=0.5, kd_max=5.0, kpas_max=3.0, kdas_max=2.0
    )
    np.testing.assert_array_equal(d_lo, [1.0, 1.0, 0.5, 0.5])
    np.testing.assert_array_equal(d_hi, [10.0, 10.0, 5.0, 5.0])


@pytest.mark.parametrize("name", ["foo", "kp", "kp_x", "kpx_s_01", "kp_s_0", "kp_as_abc", ""])
def test_a_name_outside_the_grammar_is_a_model_error(name):
    with pytest.raises(ModelError, match="is not a controller gain name"):
        GainKind.parse(name)


def test_helpers_agree_with_the_kinds():
    assert is_antisymmetric("kpas") and not is_antisymmetric("kps")
    assert is_derivative("kd_1") and not is_derivative("kp_1")
