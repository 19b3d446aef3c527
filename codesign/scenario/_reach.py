"""Batched reach search placing the pads on the contacts: :class:`ReachSolver`
and its helpers (private; re-exported by :mod:`codesign.scenario`).

Import convention::

    import codesign as cds
    from codesign.scenario import ReachTask, reach_solver, world_contacts
"""

from __future__ import annotations

import itertools
import math
import weakref
from dataclasses import dataclass

import casadi as ca
import numpy as np

from codesign._util import frozen, rotation
from codesign.model import GraspModel
from codesign.nlp import CodesignNLP, CodesignResult, Combination

# ---------------------------------------------------------------------------
# reachability: placements of the pads on the contacts
# ---------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class Placements:
    """Pad placements found by :meth:`ReachSolver.search`, best first (distinct).

    Parameters
    ----------
    residual : ndarray (S,)
        Largest pad-centre miss [m].
    clearance : ndarray (S,)
        Least signed distance of the sampled link points from the object [m]
        (support-line test; negative: a link crosses the object).
    q_g, dims, dn : ndarray (S, n_g), (S, n_dims), (S, k)
        Joints [rad or m], dimensions [m] and penetrations [m].
    """

    residual: np.ndarray
    clearance: np.ndarray
    q_g: np.ndarray
    dims: np.ndarray
    dn: np.ndarray


@dataclass(frozen=True, eq=False)
class ReachTask:
    """One placement problem: pads on the contacts ``points``/``normals`` (world, (k, 2)).

    ``dims_lower``/``dims_upper`` [m] and ``dn_lower``/``dn_upper`` [m] bound the
    unknowns, ``dims0``/``dn0`` start them; ``outline`` (points, outward normals,
    world) scores the clearance; ``extra_starts`` are additional joint starts.
    """

    points: np.ndarray
    normals: np.ndarray
    dims_lower: np.ndarray
    dims_upper: np.ndarray
    dims0: np.ndarray
    dn0: np.ndarray
    dn_lower: np.ndarray
    dn_upper: np.ndarray
    outline: tuple | None = None
    extra_starts: tuple = ()


@dataclass(frozen=True, eq=False)
class _MappedBuffers:
    """A mapped CasADi function bound to numpy arrays (CasADi's ``Function.buffer``)."""

    buffers: object
    evaluate: object
    inputs: tuple
    outputs: tuple


class ReachSolver:
    """Projected Levenberg–Marquardt search for pad placements, batched over starts and tasks.

    Unknowns ``z = (q_g, dims, δn)`` within their boxes; residual
    ``y_cc,i(q_g, dims) − (p_i + (r_i − δn_i) ν_i)`` (world, docs/theory/model.rst). Unknowns
    with equal bounds stay fixed; unknowns on a bound that the descent pushes out
    are frozen for the step (active set). Joint starts: the topology's nominal
    joints and a grid over the joint ranges (``levels`` per joint; default 4 for
    n_g ≤ 2, 3 for n_g = 3, else 2), plus any extra starts.

    Parameters
    ----------
    model : GraspModel
    levels : int, optional
    iterations : int
        Largest number of LM iterations.
    link_samples : int
        Points per link for the clearance score (a subset of the NLP's 9).
    """

    def __init__(self, model: GraspModel, levels=None, iterations: int = 40, link_samples=5):
        topo = model.topology
        self.model, self.iterations = model, iterations
        ng, nd, k = model.n_g, topo.n_dims, model.k
        self.n_z = ng + nd + k
        q, d, dn = ca.SX.sym("q_g", ng), ca.SX.sym("dims", nd), ca.SX.sym("dn", k)
        p, nu = ca.SX.sym("points", 2 * k), ca.SX.sym("normals", 2 * k)
        fk = model.kinematics.forward(q_g=q, dims=d)
        radii = ca.vec(ca.repmat(ca.reshape(fk["pad_radii"], 1, k), 2, 1))
        res = ca.vec(fk["pad_centres"]) - (p + (radii - ca.vec(ca.repmat(dn.T, 2, 1))) * nu)
        z = ca.vertcat(q, d, dn)
        t = np.linspace(0.0, 1.0, link_samples)
        pts = [(1 - a) * fk["link_start"] + a * fk["link_end"] for a in t] if topo.links else []
        pts = ca.vec(ca.horzcat(*pts)) if pts else ca.SX(0, 1)
        self.n_points = pts.shape[0] // 2
        self._f = ca.Function(
            "reach_residual", [z, p, nu],
            [ca.densify(res), ca.densify(ca.vec(ca.jacobian(res, z))), ca.densify(pts)],
            ["z", "points", "normals"], ["residual", "jacobian", "link_points"],
        )  # fmt: skip
        lo, hi = np.maximum(topo.joint_lower, -math.pi), np.minimum(topo.joint_upper, math.pi)
        levels = levels or (4 if ng <= 2 else 3 if ng == 3 else 2)
        axes = [np.linspace(a, b, levels + 2)[1:-1] for a, b in zip(lo, hi, strict=True)]
        combos = list(itertools.product(*axes))  # [()] for a fixture (no joints)
        grid = np.array(combos, dtype=float).reshape(len(combos), ng)
        starts = np.vstack([np.asarray(topo.q_nominal, float).reshape(1, ng), grid])
        self._starts = starts if ng else starts[:1]
        self._maps: dict[int, _MappedBuffers] = {}

    def _evaluator(self, size: int) -> _MappedBuffers:
        """The residual function mapped over ``size`` starts, evaluated in place (cached)."""
        if size not in self._maps:
            f = self._f.map(size)
            buffers, evaluate = f.buffer()
            # a C-ordered (size, n) array is CasADi's column-major (n, size) matrix
            inputs = tuple(np.zeros((size, f.size1_in(i))) for i in range(f.n_in()))
            outputs = tuple(np.zeros((size, f.size1_out(i))) for i in range(f.n_out()))
            for i, a in enumerate(inputs):
                buffers.set_arg(i, memoryview(a))
            for i, a in enumerate(outputs):
                if a.size:
                    buffers.set_res(i, memoryview(a))
            self._maps[size] = _MappedBuffers(buffers, evaluate, inputs, outputs)
        return self._maps[size]

    def _eval(self, z, p, nu):
        """Residuals (S, 2k), Jacobians (S, 2k, n_z) and link points (S, P, 2)."""
        s = z.shape[0]
        size = 1 << max(0, (s - 1).bit_length())  # mapped sizes are powers of two
        ev = self._evaluator(size)
        for a, v in zip(ev.inputs, (z, p, nu), strict=True):
            a[:s], a[s:] = v, v[:1]  # unused columns repeat the first start
        ev.evaluate()
        r, J, pts = (a[:s].copy() for a in ev.outputs)
        return r, J.reshape(s, self.n_z, -1).transpose(0, 2, 1), pts.reshape(s, -1, 2)

    def search(self, task: ReachTask) -> Placements:
        """The placements of one task (see :meth:`search_batch`)."""
        return self.search_batch([task])[0]

    def search_batch(self, tasks) -> list[Placements]:
        """Placements of several tasks in one batched LM run.

        Each result holds the distinct placements (joints 1e-3 apart) ordered by
        residual (to 1e-9 m), then by the largest clearance.
        """
        topo, ng, nd = self.model.topology, self.model.n_g, self.model.topology.n_dims
        rows, lo, hi, z, p, nu = [], [], [], [], [], []
        for t in tasks:
            q0 = np.vstack([self._starts, *[np.reshape(q, (1, ng)) for q in t.extra_starts]])
            a = np.concatenate([topo.joint_lower, t.dims_lower, t.dn_lower])
            b = np.concatenate([topo.joint_upper, t.dims_upper, t.dn_upper])
            rest = np.concatenate([t.dims0, t.dn0])
            n = q0.shape[0]
            rows.append(n)
            lo.append(np.tile(a, (n, 1)))
            hi.append(np.tile(b, (n, 1)))
            z.append(np.clip(np.hstack([q0, np.tile(rest, (n, 1))]), a, b))
            p.append(np.tile(np.ravel(t.points), (n, 1)))
            nu.append(np.tile(np.ravel(t.normals), (n, 1)))
        lo, hi, z, p, nu = (np.vstack(v) for v in (lo, hi, z, p, nu))
        free = hi > lo
        span = np.where(free, hi - lo, 1.0)
        r, J, pts = self._eval(z, p, nu)
        cost, lam = np.sum(r**2, axis=1), np.full(z.shape[0], 1e-3)
        eye = np.eye(self.n_z)
        act = np.arange(z.shape[0])  # starts still iterating
        for _ in range(self.iterations):
            zi, ri, Ji, li = z[act], r[act], J[act], lam[act]
            g = np.einsum("sri,sr->si", Ji, ri)
            # active set: fixed unknowns and those on a bound that the descent pushes out
            at_lo, at_hi = zi <= lo[act] + 1e-12 * span[act], zi >= hi[act] - 1e-12 * span[act]
            move = free[act] & ~((at_lo & (g > 0)) | (at_hi & (g < 0)))
            Jm = Ji * move[:, None, :]
            H = np.einsum("sri,srj->sij", Jm, Jm)
            diag = np.einsum("sii->si", H)
            diag = li[:, None] * (diag + 1e-9 * (1.0 + diag.max(axis=1, keepdims=True)))
            step = np.linalg.solve(H + (diag + ~move)[:, :, None] * eye, (g * move)[..., None])
            z_new = np.clip(zi - step[..., 0], lo[act], hi[act])
            r_new, J_new, pts_new = self._eval(z_new, p[act], nu[act])
            cost_new = np.sum(r_new**2, axis=1)
            ok = cost_new < cost[act]
            upd = act[ok]
            z[upd], r[upd], J[upd], pts[upd], cost[upd] = (
                z_new[ok], r_new[ok], J_new[ok], pts_new[ok], cost_new[ok]
            )  # fmt: skip
            lam[act] = np.clip(np.where(ok, li / 3, li * 4), 1e-12, 1e12)
            act = act[(cost[act] >= 1e-20) & (lam[act] < 1e12)]  # converged to 1e-10 m or stalled
            if not act.size:
                break
        miss = r.reshape(r.shape[0], -1, 2)
        residual = np.max(np.hypot(miss[..., 0], miss[..., 1]), axis=1)
        out, start = [], 0
        for t, n in zip(tasks, rows, strict=True):
            sl = slice(start, start + n)
            start += n
            clear = np.full(n, np.inf)
            if t.outline is not None and self.n_points:
                b, nrm = t.outline
                h = np.einsum("nc,spnc->spn", nrm, pts[sl][:, :, None, :] - b[None, None])
                clear = np.min(np.max(h, axis=2), axis=1)
            res, zz = residual[sl], z[sl]
            keep: list[int] = []
            for i in np.lexsort((-clear, np.round(res, 9))):
                if all(np.max(np.abs(zz[i, :ng] - zz[j, :ng]), initial=0) > 1e-3 for j in keep):
                    keep.append(int(i))
            kk = np.array(keep, dtype=int)
            out.append(Placements(
                frozen(res[kk]), frozen(clear[kk]), frozen(zz[kk, :ng]),
                frozen(zz[kk, ng : ng + nd]), frozen(zz[kk, ng + nd :]),
            ))  # fmt: skip
        return out


_REACH: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def reach_solver(nlp: CodesignNLP) -> ReachSolver:
    """The :class:`ReachSolver` of an NLP's model, built once per NLP."""
    if nlp not in _REACH:
        _REACH[nlp] = ReachSolver(nlp.problem.model)
    return _REACH[nlp]


def world_contacts(comb: Combination):
    """Contact points and normals (k, 2) and the outline (points, normals) in the world."""
    rot = rotation(comb.pose[2])
    points = comb.geometry.points @ rot.T + comb.pose[:2]
    outline = (comb.outline_points @ rot.T + comb.pose[:2], comb.outline_normals @ rot.T)
    return points, comb.geometry.normals @ rot.T, outline


def total_force(result: CodesignResult) -> float:
    """``Σ|F_i|² = Σ (f_n² + f_t²)`` [N²] of a verified grasp."""
    return float(np.sum(np.asarray(result.f_n) ** 2 + np.asarray(result.f_t) ** 2))
