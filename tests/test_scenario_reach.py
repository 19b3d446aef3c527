"""Tests of codesign.scenario's reach search: its batched residuals and Jacobians."""

from __future__ import annotations

import numpy as np
import pytest
from problems import whole_arm_ellipse

from codesign.scenario import ReachSolver


@pytest.fixture(scope="module")
def reach():
    model, _, _ = whole_arm_ellipse()
    return model, ReachSolver(model)


@pytest.mark.parametrize("starts", [1, 5, 17])
def test_batched_residuals_are_the_pad_misses_and_their_jacobian_is_central_differences(
    reach, starts
):
    model, solver = reach
    rng = np.random.default_rng(starts)
    z = rng.uniform(0.05, 0.5, (starts, solver.n_z))
    points, normals = rng.random((starts, 2 * model.k)), rng.random((starts, 2 * model.k))
    r, J, _ = solver._eval(z, points, normals)
    ng = model.n_g
    for s in range(starts):
        # the miss from the model's own forward kinematics, not from the mapped function
        q, dims, dn = z[s, :ng], z[s, ng : ng + model.topology.n_dims], z[s, -model.k :]
        fk = model.kinematics.forward(q_g=q, dims=dims)
        centres = np.array(fk["pad_centres"]).T.ravel()
        radii = np.repeat(np.array(fk["pad_radii"]).ravel(), 2)
        expected = centres - (points[s] + (radii - np.repeat(dn, 2)) * normals[s])
        np.testing.assert_allclose(r[s], expected, rtol=1e-12, atol=1e-14)
        h = 1e-6
        for i in range(solver.n_z):
            step = np.zeros(solver.n_z)
            step[i] = h
            up, _, _ = solver._eval((z[s] + step)[None], points[s][None], normals[s][None])
            down, _, _ = solver._eval((z[s] - step)[None], points[s][None], normals[s][None])
            np.testing.assert_allclose(J[s][:, i], (up[0] - down[0]) / (2 * h), atol=1e-7)
