"""Reach search of a gripper whose pads sit on independent chains: :class:`ChainReach`,
:class:`ReachScreen` and :func:`reach_screen` (private; re-exported by
:mod:`codesign.planning`, used by :class:`~codesign.planning.Planner`).

When every chain carries at most one pad and no free dimension is shared by two
chains, placing the pads on k contacts is k independent problems: chain c only
moves its own pad and its own links. Then

- a combination's placements are the products of each chain's placements: its
  residual is the largest of the chains' residuals and its clearance the least
  of their clearances, so the best clearance over the product is the least over
  the chains of each chain's best (what :meth:`Planner._solve`'s collision test
  reads);
- reachability and that best clearance are a table over (sample, pad), k·N
  small searches instead of one search of all n_g joints per combination, so
  every one of P(N, k) combinations is screened at once (:func:`reach_screen`),
  vectorised over the combinations; Riedel et al.'s (2010) PARAGRIP (three arms, 148,824
  ordered triples of 54 points) is the case it is for.

Each chain's search is the same projected Levenberg–Marquardt
(:class:`~codesign.scenario.ReachSolver`) on a topology holding that chain only,
so a verdict is the one the full search would give up to the joint starts (the
sub-search has a finer start grid: 4 levels per joint of a 2-joint chain against
2 per joint of the 6-joint gripper).

Import convention::

    import codesign as cds
    planner = cds.planning.Planner(nlp)   # uses ChainReach when the topology allows it
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass

import numpy as np

from codesign._util import frozen
from codesign.errors import ModelError
from codesign.kinematics import Chain, Topology
from codesign.model import GraspModel
from codesign.nlp import CodesignNLP
from codesign.planning._stages import frozen_text
from codesign.scenario import (
    STATUS_COLLISION,
    STATUS_UNREACHABLE,
    Placements,
    ReachSolver,
    ReachTask,
    reach_solver,
)

__all__ = ["ChainReach", "ReachScreen", "chain_reach", "reach_screen"]

_CACHE = 200_000  # chain searches kept (one per chain, contact and bounds)


def _chain_dimensions(chain: Chain) -> set[str]:
    """Names of the dimensions a chain's geometry refers to."""
    values = [chain.base_x, chain.base_y, chain.base_angle]
    values += [link.length for link in chain.links]
    values += [v for pad in chain.pads for v in (pad.along, pad.across, pad.radius)]
    return {v for v in values if isinstance(v, str)}


class ChainReach:
    """Pad placements chain by chain, for pads on independent chains (module notes).

    A drop-in for :class:`~codesign.scenario.ReachSolver`'s :meth:`search_batch`:
    tasks whose free dimensions couple two chains go to the full solver.

    Parameters
    ----------
    nlp : CodesignNLP
        The co-design NLP; its model must pass :meth:`applies`.
    tol : float
        Largest pad-placement residual counted as reached [m] (the planner's
        ``reach_tol``), used to combine the chains' placements.

    Raises
    ------
    ModelError
        The topology does not have its pads on distinct chains.
    """

    def __init__(self, nlp: CodesignNLP, tol: float = 1e-5):
        model = nlp.problem.model
        topo = model.topology
        if not self.applies(topo):
            raise ModelError(f"ChainReach: topology {topo.name!r} needs its pads on distinct "
                             "chains (at most one pad per chain, at least two pads)")  # fmt: skip
        self.tol = float(tol)
        self.full: ReachSolver = reach_solver(nlp)
        self.n_g, self.k, self.n_dims = model.n_g, model.k, topo.n_dims
        self.chains, joint, pad = [], 0, 0
        for chain in topo.chains:
            nj = len(chain.joints)
            joints, pads = np.arange(joint, joint + nj), np.arange(pad, pad + len(chain.pads))
            joint, pad = joint + nj, pad + len(chain.pads)
            if not chain.pads:
                continue
            sub = Topology(name=f"{topo.name}:{chain.name}", chains=(chain,),
                           dimensions=topo.dimensions,
                           q_nominal=topo.q_nominal[joints])  # fmt: skip
            solver = ReachSolver(GraspModel(sub, model.contact_law, "scalar"))
            names = _chain_dimensions(chain)
            dims = np.array([n in names for n in topo.dimension_names], dtype=bool)
            self.chains.append((solver, joints, int(pads[0]), dims))
        self.q_rest = np.asarray(topo.q_nominal, dtype=float)  # joints of pad-less chains
        self._cache: OrderedDict = OrderedDict()

    @staticmethod
    def applies(topology: Topology) -> bool:
        """At least two chains carry pads, and none carries more than one."""
        counts = [len(c.pads) for c in topology.chains]
        return max(counts, default=0) <= 1 and sum(counts) >= 2

    def separable(self, lo, hi) -> bool:
        """No free dimension (``hi > lo``) is used by two chains."""
        free = np.asarray(hi) > np.asarray(lo)
        uses = np.sum([dims & free for _, _, _, dims in self.chains], axis=0)
        return bool(np.all(uses <= 1))

    # ---- one chain ----
    def _chain_task(self, c: int, task: ReachTask, i: int) -> tuple[bytes, ReachTask]:
        """Chain c's part of ``task`` (its pad is row ``i`` of the task) and its cache key."""
        p, nu = np.asarray(task.points)[i : i + 1], np.asarray(task.normals)[i : i + 1]
        a, b = np.asarray(task.dn_lower)[i : i + 1], np.asarray(task.dn_upper)[i : i + 1]
        dn0 = np.asarray(task.dn0)[i : i + 1]
        outline = task.outline
        key = b"|".join(np.ascontiguousarray(v, dtype=float).tobytes() for v in (
            [c], p, nu, a, b, task.dims_lower, task.dims_upper,
            *(outline if outline is not None else ()),
        ))  # fmt: skip
        sub = ReachTask(p, nu, task.dims_lower, task.dims_upper, task.dims0, dn0, a, b, outline)
        return key, sub

    def _solve_chains(self, jobs: dict[int, dict[bytes, ReachTask]]) -> None:
        """Search every chain's uncached tasks in one batch per chain; cache the results."""
        for c, todo in jobs.items():
            if not todo:
                continue
            found = self.chains[c][0].search_batch(list(todo.values()))
            for key, place in zip(todo, found, strict=True):
                self._cache[key] = place
        while len(self._cache) > _CACHE:
            self._cache.popitem(last=False)

    def _combine(self, task: ReachTask, places: list[Placements], tol: float) -> Placements:
        """Product placements of the chains' (reachable ones first, by clearance)."""
        lists = []
        for place in places:
            ok = np.flatnonzero(place.residual <= tol)
            rows = ok[np.argsort(-place.clearance[ok], kind="stable")] if ok.size else [0]
            lists.append(np.asarray(rows, dtype=int))
        n = max(len(r) for r in lists)
        residual, clearance = np.zeros(n), np.full(n, np.inf)
        q = np.tile(self.q_rest, (n, 1))
        dims = np.tile(np.asarray(task.dims0, dtype=float), (n, 1))
        dn = np.tile(np.asarray(task.dn0, dtype=float), (n, 1))
        for (_, joints, pad, used), place, rows in zip(self.chains, places, lists, strict=True):
            pick = rows[np.minimum(np.arange(n), len(rows) - 1)]
            residual = np.maximum(residual, place.residual[pick])
            clearance = np.minimum(clearance, place.clearance[pick])
            q[:, joints] = place.q_g[pick]
            dims[:, used] = place.dims[pick][:, used]
            dn[:, pad] = place.dn[pick][:, 0]
        return Placements(frozen(residual), frozen(clearance), frozen(q), frozen(dims),
                          frozen(dn))  # fmt: skip

    def search_batch(self, tasks) -> list[Placements]:
        """Placements of several tasks (see :meth:`ReachSolver.search_batch`).

        The chains' placements within :attr:`tol` come first, by clearance.
        """
        tasks = list(tasks)
        split = [self.separable(t.dims_lower, t.dims_upper) for t in tasks]
        jobs: dict[int, dict[bytes, ReachTask]] = {c: {} for c in range(len(self.chains))}
        keys = []
        for t, ok in zip(tasks, split, strict=True):
            row = []
            if ok:
                for c, (_, _, pad, _) in enumerate(self.chains):
                    key, sub = self._chain_task(c, t, pad)
                    row.append(key)
                    if key not in self._cache:
                        jobs[c][key] = sub
            keys.append(row)
        self._solve_chains(jobs)
        whole = [t for t, ok in zip(tasks, split, strict=True) if not ok]
        rest = iter(self.full.search_batch(whole) if whole else ())
        out = []
        for t, ok, row in zip(tasks, split, keys, strict=True):
            if not ok:
                out.append(next(rest))
                continue
            for key in row:
                self._cache.move_to_end(key)
            out.append(self._combine(t, [self._cache[key] for key in row], self.tol))
        return out

    def table(self, points, normals, dn_lower, dn_upper, lo, hi, outline, dn0=None):
        """Best residual [m] and best reachable clearance [m] of every (sample, pad).

        Parameters
        ----------
        points, normals : ndarray (n, 2)
            Contact candidates in the world.
        dn_lower, dn_upper : ndarray (n, k)
            Penetration ranges of each sample under each pad [m].
        lo, hi : ndarray (n_dims,)
            Dimension bounds [m]; must be :meth:`separable`.
        outline : tuple of ndarray
            Object outline points and outward normals in the world.
        dn0 : ndarray (n, k), optional
            Penetration starts [m]; default the middle of the ranges.

        Returns
        -------
        residual, clearance : ndarray (n, k)
            ``clearance`` is ``-inf`` where the pad cannot reach the sample.
        """
        n = len(points)
        dn0 = 0.5 * (dn_lower + dn_upper) if dn0 is None else dn0
        mid = 0.5 * (np.asarray(lo) + np.asarray(hi))
        jobs: dict[int, dict[bytes, ReachTask]] = {c: {} for c in range(len(self.chains))}
        keys = np.empty((n, len(self.chains)), dtype=object)
        for c, (_, _, pad, _) in enumerate(self.chains):
            for j in range(n):
                zeros = np.zeros((self.k, 2))
                pts, nrm = zeros.copy(), zeros.copy()
                pts[pad], nrm[pad] = points[j], normals[j]
                a, b, d0 = (np.full(self.k, np.nan) for _ in range(3))
                a[pad], b[pad], d0[pad] = dn_lower[j, pad], dn_upper[j, pad], dn0[j, pad]
                task = ReachTask(pts, nrm, lo, hi, mid, d0, a, b, outline)
                key, sub = self._chain_task(c, task, pad)
                keys[j, c] = key
                if key not in self._cache:
                    jobs[c][key] = sub
        self._solve_chains(jobs)
        residual = np.full((n, self.k), np.inf)
        clearance = np.full((n, self.k), -np.inf)
        for c, (_, _, pad, _) in enumerate(self.chains):
            for j in range(n):
                place = self._cache[keys[j, c]]
                residual[j, pad] = float(np.min(place.residual))
                ok = place.residual <= self.tol
                if np.any(ok):
                    clearance[j, pad] = float(np.max(place.clearance[ok]))
        return residual, clearance


def chain_reach(nlp: CodesignNLP, tol: float = 1e-5) -> ChainReach | None:
    """A :class:`ChainReach` of the NLP's gripper (``tol`` [m]); None when pads share a chain."""
    return ChainReach(nlp, tol) if ChainReach.applies(nlp.problem.model.topology) else None


@dataclass(frozen=True, eq=False)
class ReachScreen:
    """Reach and collision verdicts of every combination, from the (sample, pad) table.

    Parameters
    ----------
    passed : ndarray of bool (m,)
        Some placement reaches every contact and the links may clear the object.
    status, message : ndarray of str (m,)
        ``Unreachable`` or ``Collision`` with the reason where not passed, ``""``
        elsewhere.
    """

    passed: np.ndarray
    status: np.ndarray
    message: np.ndarray


def reach_screen(reach: ChainReach, scenario, boundary, outline, idx, lo, hi, dn_lower,
                 dn_upper, *, tol, clearance, slack, staged, n_free) -> ReachScreen:  # fmt: skip
    """Screen every combination ``idx`` (m, k) by the chains' reach table, vectorised.

    The verdicts are :meth:`Planner._solve`'s on the chains' product placements:
    ``Unreachable`` when some pad misses its sample by more than ``tol`` [m];
    ``Collision`` when the placements are isolated (``n_free`` ≤ 2k) and even the
    best placement has a link deeper in the object than ``clearance − slack``
    [m], where the slack grows by twice the largest penetration range unless
    ``staged``.
    """
    m, k = idx.shape
    n = len(boundary.s)
    points, normals = scenario.to_world(boundary.points, boundary.normals)
    world = scenario.to_world(*outline)
    # each (sample, pad)'s penetration range: the same for every row using it
    a, b = np.full((n, k), np.nan), np.full((n, k), np.nan)
    for i in range(k):
        a[idx[:, i], i], b[idx[:, i], i] = dn_lower[:, i], dn_upper[:, i]
    used = np.unique(idx)
    res_t, clear_t = np.full((n, k), np.inf), np.full((n, k), -np.inf)
    if used.size:
        r, c = reach.table(points[used], normals[used], a[used], b[used], lo, hi, world)
        res_t[used], clear_t[used] = r, c
    pads = np.arange(k)
    res, clear = res_t[idx, pads], clear_t[idx, pads]
    worst = np.argmax(res, axis=1)
    miss = res[np.arange(m), worst]
    unreachable = ~(miss <= tol)
    status = np.full(m, "", dtype=object)
    message = np.full(m, "", dtype=object)
    status[unreachable] = STATUS_UNREACHABLE
    # one message per (sample, pad) that misses: rows take theirs by index, no per-row format
    words = np.full((n, k), "", dtype=object)
    for j, i in zip(*np.nonzero(~(res_t <= tol)), strict=True):
        words[j, i] = (f"pad {i + 1} misses sample {j} by {res_t[j, i] * 1e3:.3g} mm (closest "
                       "placement of its chain)")  # fmt: skip
    rows = np.flatnonzero(unreachable)
    message[rows] = words[idx[rows, worst[rows]], worst[rows]]
    deepest = np.min(clear, axis=1)
    extra = 0.0 if staged else 2.0 * np.max(dn_upper - dn_lower, axis=1)
    hit = ~unreachable & (n_free <= 2 * k) & (deepest < clearance - (slack + extra))
    status[hit] = STATUS_COLLISION
    for row in np.flatnonzero(hit):
        message[row] = f"every placement has a link {-deepest[row] * 1e3:.3g} mm inside the object"
    return ReachScreen(frozen(~(unreachable | hit), bool), frozen_text(status),
                       frozen_text(message))  # fmt: skip
