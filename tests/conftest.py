"""Fixtures shared by several test modules (problem factories live in ``problems.py``)."""

from __future__ import annotations

import numpy as np
import pytest
from problems import whole_arm_ellipse

# the dimension cell of the whole-arm paper's design (see tests/test_seed000.py):
# link1_length, link2_length, pad1_along, pad2_along, base_x, base_y [m]
WHOLE_ARM_CELL_LO = np.array([0.45, 0.45, 0.0, 0.0, 0.0, 0.0])
WHOLE_ARM_CELL_HI = np.array([0.80, 0.80, 0.45, 0.45, 0.0, 0.0])


@pytest.fixture(scope="session")
def whole_arm_design():
    """The whole-arm paper's ellipse grasp designed by the co-design NLP (criterion mode, ω0 = 900
    rad/s).

    Returns ``(model, problem, combination, result)``; solved once per session.
    """
    from codesign.nlp import NLPOptions, build_nlp

    model, problem, comb = whole_arm_ellipse()
    nlp = build_nlp(problem, NLPOptions(stability="criterion", omega0=900.0))
    result = nlp.solve(comb, WHOLE_ARM_CELL_LO, WHOLE_ARM_CELL_HI)
    assert result.success, result.message
    return model, problem, comb, result
