"""Each pad's reachable set, sampled, for the planner's pre-selection (private; used by
:class:`~codesign.planning.Planner`).

A combination can only be reached if every pad, on its own, can put its centre
where the contact model needs it: ``p + (r − δn) ν`` for some penetration in the
contact's range. :func:`pad_workspaces` samples each pad centre over a grid of
the joints and the free dimensions; :meth:`PadWorkspaces.unreachable` rejects a
(contact, pad) pair only when the needed centre is farther from every sample
than the grid's own sampling error (half the largest step between grid
neighbours, summed over the grid's axes) plus half the penetration range — a
necessary test, so no reachable combination is rejected.

Import convention::

    import codesign as cds
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from codesign.scenario import pad_radii

__all__ = ["PadWorkspaces", "pad_workspaces"]


@dataclass(frozen=True, eq=False)
class PadWorkspaces:
    """Sampled pad-centre sets of a gripper (world frame).

    Parameters
    ----------
    trees : tuple of cKDTree
        One per pad: the sampled centres [m].
    error : ndarray (k,)
        Sampling error bound of each pad's samples [m].
    """

    trees: tuple
    error: np.ndarray

    def unreachable(self, centres, slack) -> np.ndarray:
        """Which needed pad centres no placement reaches.

        Parameters
        ----------
        centres : ndarray (m, k, 2)
            Needed centre of pad i [m] (mid-range penetration), world frame.
        slack : ndarray (m, k)
            Half the penetration range of each contact [m].

        Returns
        -------
        ndarray of bool (m, k)
        """
        centres = np.asarray(centres, dtype=float)
        out = np.zeros(centres.shape[:2], dtype=bool)
        for i, tree in enumerate(self.trees):
            gap, _ = tree.query(centres[:, i], k=1)
            out[:, i] = gap > self.error[i] + slack[:, i] + 1e-6
        return out


def pad_workspaces(model, centres_fn, lo, hi) -> PadWorkspaces | None:
    """Sample each pad's centre over the joints and the free dimensions.

    Parameters
    ----------
    model : GraspModel
    centres_fn : casadi.Function
        ``(q_g, dims) -> vec(pad_centres)`` (2k,) [m].
    lo, hi : ndarray (n_dims,)
        Dimension bounds (equal where fixed) [m].

    Returns
    -------
    PadWorkspaces or None
        None when the grid would be too large to be cheap (more than 3 joints or
        4 free dimensions), the topology has no joints, or a free dimension
        changes a pad's radius (the needed centre then depends on it).
    """
    topo, ng, k = model.topology, model.n_g, model.k
    free = np.flatnonzero(hi > lo)
    if ng == 0 or ng > 3 or free.size > 4:
        return None
    if not np.allclose(pad_radii(model, lo), pad_radii(model, hi)):
        return None
    levels = (41, 41, 15)[ng - 1]
    axes = [np.linspace(max(a, -math.pi), min(b, math.pi), levels)
            for a, b in zip(topo.joint_lower, topo.joint_upper, strict=True)]  # fmt: skip
    q = np.array(list(itertools.product(*axes)), dtype=float).reshape(-1, ng)
    d_axes = [np.linspace(lo[i], hi[i], 3) if i in free else [lo[i]] for i in range(topo.n_dims)]
    d = np.array(list(itertools.product(*d_axes)), dtype=float)
    qq, dd = np.repeat(q, len(d), axis=0), np.tile(d, (len(q), 1))
    c = np.array(centres_fn.map(len(qq))(qq.T, dd.T)).T.reshape(len(q), len(d), k, 2)
    grid = c.reshape(*([levels] * ng), *([3] * free.size), k, 2)
    error = np.zeros(k)
    for ax in range(ng + free.size):  # half the largest neighbour step, summed over axes
        step = np.linalg.norm(np.diff(grid, axis=ax), axis=-1)
        error += 0.5 * np.max(step.reshape(-1, k), axis=0)
    from scipy.spatial import cKDTree  # here: the runner, which imports planning, never needs it

    trees = tuple(cKDTree(c[:, :, i].reshape(-1, 2)) for i in range(k))
    return PadWorkspaces(trees, error)
