"""``codesign show``'s text: rounding noise shown as 0, counts with their nouns."""

from __future__ import annotations

import numpy as np

from codesign._util import counted
from codesign.app.show import NOISE, _denoised, _gains_shown


def test_rounding_noise_beside_a_real_value_is_shown_as_zero():
    # 1.1e-20 m beside a 0.6 m link is 2e-20 of it: far below double rounding of 0.6
    shown = _denoised([0.6, 1.1e-20, -3e-3])
    np.testing.assert_array_equal(shown, [0.6, 0.0, -3e-3])


def test_a_small_value_above_the_noise_level_is_kept():
    x = 10 * NOISE  # ten times the noise level of a unit scale
    np.testing.assert_array_equal(_denoised([1.0, x]), [1.0, x])


def test_a_vector_of_only_small_values_keeps_them():
    # nothing to be noise of: the largest entry is its own scale
    np.testing.assert_array_equal(_denoised([1e-20, -2e-20]), [1e-20, -2e-20])


def test_gains_are_denoised_against_gains_of_their_own_unit():
    gains = [5000.0, -2.86e-21, 50.0, 1.6e-23, 1e-9]
    units = ["N*m/rad", "N*m/rad", "N*m*s/rad", "N*m*s/rad", "N/m"]
    np.testing.assert_array_equal(_gains_shown(gains, units), [5000.0, 0.0, 50.0, 0.0, 1e-9])


def test_counts_carry_their_noun_in_the_right_number():
    assert counted(1, "NLP solve") == "1 NLP solve"
    assert counted(2, "NLP solve") == "2 NLP solves"
    assert counted(0, "pair") == "0 pairs"
    assert counted(3, "work unit") == "3 work units"
    assert counted(2, "analysis", "analyses") == "2 analyses"
