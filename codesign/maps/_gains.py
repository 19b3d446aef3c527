"""Gain names and units, the affine gain structure and the batched evaluation on a
grid (private; re-exported by :mod:`codesign.maps`).

Import convention::

    import codesign as cds
    from codesign.maps import affine_gains, gain_units
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from codesign.errors import ModelError
from codesign.model import is_antisymmetric, is_derivative
from codesign.stability import StabilityRecord, criterion, decay_rate

_CHUNK_POINTS = 20000
"""Grid points per batched evaluation (bounds the memory of the stacked matrices)."""

_MAX_POINTS = 5_000_000
"""Largest grid :func:`gain_grid` accepts."""

_FIELDS = tuple(f.name for f in StabilityRecord.fields())
"""The values on a map's grid: the fields of :class:`~codesign.stability.StabilityRecord`."""
_J = np.array([[0.0, -1.0], [1.0, 0.0]])  # Ĵ


# ---------------------------------------------------------------------------
# gains: names, units, the affine structure
# ---------------------------------------------------------------------------


def gain_units(model) -> tuple[str, ...]:
    """Units of the controller gains of ``model``, in the order of its gains vector.

    Proportional gains are ``"N*m/rad"`` (revolute joints) or ``"N/m"``
    (prismatic), derivative gains ``"N*m*s/rad"`` or ``"N*s/m"``. An entry that
    couples a revolute and a prismatic joint (``full`` structure) is ``"N"`` or
    ``"N*s"``; a scalar gain over joints of both kinds is ``"SI (mixed joints)"``.

    Parameters
    ----------
    model : codesign.model.GraspModel

    Returns
    -------
    tuple of str
    """
    kinds = [j.kind for j in model.topology.joints]
    ctrl = model.controller

    def unit(name: str, joints: Sequence[int]) -> str:
        d = is_derivative(name)
        used = {kinds[j] for j in joints}
        if used == {"revolute"}:
            return "N*m*s/rad" if d else "N*m/rad"
        if used == {"prismatic"}:
            return "N*s/m" if d else "N/m"
        if len(joints) == 2:
            return "N*s" if d else "N"
        return "SI (mixed joints)"

    out = []
    for kind in ctrl.gain_kinds:
        joints = kind.joints or range(len(kinds))  # scalar gains act on every joint
        out.append(unit(kind.name, joints))
    return tuple(out)


def _frozen_array(owner: str, name: str, value: Any, shape: tuple | None = None) -> np.ndarray:
    arr = np.array(value, dtype=float)
    if shape is not None and arr.shape != shape:
        raise ModelError(f"{owner}: {name} must have shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ModelError(f"{owner}: {name} must be finite")
    arr.flags.writeable = False
    return arr


@dataclass(frozen=True, eq=False)
class AffineGains:
    """The linearised grasp as an affine function of the controller gains.

    ``Kp(g) = Kp0 + Σ_j g_j Kp_basis[j]`` and ``Kd(g) = Kd0 + Σ_j g_j Kd_basis[j]``;
    ``D`` is constant. Build it from a model with :func:`affine_gains`, or directly
    for a hand-made system (any ``n``; the basis need not be confined to a block).

    Parameters
    ----------
    D : ndarray, shape (n, n)
        Mass matrix [kg, kg·m², …], symmetric positive definite.
    Kp0, Kd0 : ndarray, shape (n, n)
        Stiffness [N/m, N·m/rad, …] and damping [N·s/m, N·m·s/rad, …] at zero gains.
    Kp_basis, Kd_basis : ndarray, shape (n_gains, n, n)
        Change of Kp and Kd per unit of each gain.
    gain_names : tuple of str
        Names of the gains, e.g. ``("kps", "kpas", "kds", "kdas")``.
    gains : ndarray, shape (n_gains,)
        The design's gains: the point the maps go through.
    gain_units : tuple of str, optional
        Unit of each gain (default ``"-"``).
    label : str, optional
        Free text (e.g. the topology name).
    residual : float, optional
        ``max |Q(q*, 0)|`` of the linearisation point [N, N·m]: 0 at an equilibrium.
    """

    D: np.ndarray
    Kp0: np.ndarray
    Kd0: np.ndarray
    Kp_basis: np.ndarray
    Kd_basis: np.ndarray
    gain_names: tuple[str, ...]
    gains: np.ndarray
    gain_units: tuple[str, ...] = ()
    label: str = ""
    residual: float = 0.0

    def __post_init__(self) -> None:
        owner = "AffineGains"
        D = np.asarray(self.D, dtype=float)
        if D.ndim != 2 or D.shape[0] != D.shape[1] or D.shape[0] == 0:
            raise ModelError(f"{owner}: D must be a square (n, n) matrix, got shape {D.shape}")
        n = D.shape[0]
        names = tuple(str(g) for g in self.gain_names)
        m = len(names)
        if len(set(names)) != m:
            raise ModelError(f"{owner}: gain_names must be unique, got {names}")
        object.__setattr__(self, "gain_names", names)
        object.__setattr__(self, "D", _frozen_array(owner, "D", D, (n, n)))
        for name in ("Kp0", "Kd0"):
            object.__setattr__(self, name, _frozen_array(owner, name, getattr(self, name), (n, n)))
        for name in ("Kp_basis", "Kd_basis"):
            value = _frozen_array(owner, name, getattr(self, name), (m, n, n))
            object.__setattr__(self, name, value)
        object.__setattr__(self, "gains", _frozen_array(owner, "gains", self.gains, (m,)))
        units = tuple(self.gain_units) if self.gain_units else ("-",) * m
        if len(units) != m:
            raise ModelError(f"{owner}: gain_units must have {m} entries, got {len(units)}")
        object.__setattr__(self, "gain_units", units)

    @property
    def n(self) -> int:
        """System DoF."""
        return self.D.shape[0]

    def index(self, name: str) -> int:
        """Position of gain ``name`` in the gains vector; ``ValueError`` if unknown."""
        if name not in self.gain_names:
            raise ModelError(f"unknown gain {name!r}; the controller's gains are {self.gain_names}")
        return self.gain_names.index(name)

    def matrices(self, gains: Any) -> tuple[np.ndarray, np.ndarray]:
        """``(Kp, Kd)`` for gains of shape ``(..., n_gains)`` → shapes ``(..., n, n)``."""
        g = np.asarray(gains, dtype=float)
        if g.shape[-1:] != (len(self.gain_names),):
            raise ModelError(
                f"AffineGains.matrices: gains must end in {len(self.gain_names)}, got {g.shape}"
            )
        Kp = self.Kp0 + np.einsum("...j,jab->...ab", g, self.Kp_basis)
        Kd = self.Kd0 + np.einsum("...j,jab->...ab", g, self.Kd_basis)
        return Kp, Kd


def affine_gains(model, point) -> AffineGains:
    """Linearise ``point`` once at zero gains and split off the controller's part.

    Parameters
    ----------
    model : codesign.model.GraspModel
    point : codesign.model.GraspPoint
        The grasp (an equilibrium); its gains become :attr:`AffineGains.gains`.

    Returns
    -------
    AffineGains
        ``Kp_basis[j] = blkdiag(0₃, Kp_c(e_j))`` from ``model.controller.matrices``.

    Raises
    ------
    codesign.errors.ModelError
        If the gripper has no gains (a fixture: n_g = 0).
    """
    ctrl = model.controller
    if ctrl.n_gains == 0:
        raise ModelError(
            f"affine_gains: topology {model.topology.name!r} has no joints, so no gains to map"
        )
    lin = model.linearize(replace(point, gains=np.zeros(ctrl.n_gains)))
    n, m = model.n, ctrl.n_gains
    Kp_basis, Kd_basis = np.zeros((m, n, n)), np.zeros((m, n, n))
    for j in range(m):
        kp_c, kd_c = ctrl.matrices(np.eye(m)[j])
        Kp_basis[j, 3:, 3:], Kd_basis[j, 3:, 3:] = kp_c, kd_c
    return AffineGains(
        D=lin.D,
        Kp0=lin.Kp,
        Kd0=lin.Kd,
        Kp_basis=Kp_basis,
        Kd_basis=Kd_basis,
        gain_names=ctrl.gain_names,
        gains=point.gains,
        gain_units=gain_units(model),
        label=model.topology.name,
        residual=float(np.max(np.abs(lin.residual), initial=0.0)),
    )


def _as_affine(model, point) -> AffineGains:
    if isinstance(model, AffineGains):
        if point is not None:
            raise ModelError("pass either (model, point) or an AffineGains with point=None")
        return model
    if point is None:
        raise ModelError("point (a GraspPoint) is required with a GraspModel")
    return affine_gains(model, point)


# ---------------------------------------------------------------------------
# batched evaluation
# ---------------------------------------------------------------------------


def _sym(X: np.ndarray) -> np.ndarray:
    return 0.5 * (X + np.swapaxes(X, -1, -2))


def _skew(X: np.ndarray) -> np.ndarray:
    return 0.5 * (X - np.swapaxes(X, -1, -2))


def _pair(D, sym, skew, kind, workers):
    """``(α, γ)`` (kind "p") or ``(β, δ)`` (kind "d") from the split parts of Kp or Kd.

    One :func:`criterion` call when both parts have the same batch shape, else one
    per part, each on its own (smaller) batch; the other matrix is zero.
    """
    names = ("alpha", "gamma") if kind == "p" else ("beta", "delta")

    def call(X):
        zero = np.zeros_like(D)
        return (
            criterion(D, X, zero, workers=workers)
            if kind == "p"
            else criterion(D, zero, X, workers=workers)
        )

    if np.shape(sym) == np.shape(skew):
        c = call(sym + skew)
        return getattr(c, names[0]), getattr(c, names[1])
    return getattr(call(sym), names[0]), getattr(call(skew), names[1])


def _evaluate(
    aff: AffineGains, axes: Sequence[int], values: Sequence[np.ndarray], workers: int | None
) -> tuple[StabilityRecord, np.ndarray]:
    """Criterion and decay rate on the grid ``values[0] × values[1] × …`` of gains ``axes``.

    Off-axis gains keep the design's values; chunks run over the first axis. The
    decay rate needs the whole stack. The criterion quantities do not: α depends
    on sym(Kp) only, γ on skew(Kp), β on sym(Kd), δ on skew(Kd), and each part only
    on the axes whose basis matrix has such a part, so each is evaluated by
    :func:`criterion` on its own broadcast sub-grid (in the (kpas, kdas) section α
    and β are one number, γ a column, δ a row). The margin then comes from
    :func:`criterion` on the 2-DoF system ``D = I``, ``Kp = αI + γĴ``,
    ``Kd = βI + δĴ``, whose criterion quantities are exactly α, β, γ, δ, so the
    margin has one definition (in :mod:`codesign.stability`).

    ``certified`` is the sound verdict of :func:`codesign.stability.criterion` on
    the point's own system ``(D, Kp, Kd)`` (the stacks the decay rate uses): the
    criterion holds for the exact quantities of those matrices despite the
    rounding of their evaluation (and the margin above is positive). A point
    whose verdict is ``"indeterminate"`` (float64 cannot tell, e.g. for an
    ill-conditioned ``D`` or a margin within the rounding bounds of 0) is *not*
    certified; the second array returned marks those points. The 2-DoF stand-in
    alone would certify any margin above the rounding of the stand-in itself,
    ignoring the rounding errors of α, β, γ, δ.
    """
    k = len(axes)
    shape = tuple(len(v) for v in values)
    fixed = np.array(aff.gains)
    fixed[list(axes)] = 0.0
    Kp_fixed, Kd_fixed = aff.matrices(fixed)
    splits = (("Kp_basis", _sym), ("Kp_basis", _skew), ("Kd_basis", _sym), ("Kd_basis", _skew))
    parts0 = [_sym(Kp_fixed), _skew(Kp_fixed), _sym(Kd_fixed), _skew(Kd_fixed)]
    out = {f: np.empty(shape, dtype=bool if f == "certified" else float) for f in _FIELDS}
    indeterminate = np.empty(shape, dtype=bool)
    rows = max(1, _CHUNK_POINTS // max(1, math.prod(shape[1:])))
    for start in range(0, shape[0], rows):
        stop = min(start + rows, shape[0])
        chunk = (stop - start, *shape[1:])
        Kp, Kd, parts = Kp_fixed, Kd_fixed, list(parts0)
        for a, j in enumerate(axes):
            v = values[a][start:stop] if a == 0 else values[a]
            g = v.reshape([len(v) if b == a else 1 for b in range(k)] + [1, 1])
            Kp = Kp + g * aff.Kp_basis[j] if np.any(aff.Kp_basis[j]) else Kp
            Kd = Kd + g * aff.Kd_basis[j] if np.any(aff.Kd_basis[j]) else Kd
            for p, (basis, split) in enumerate(splits):
                part = split(getattr(aff, basis)[j])
                if np.any(part):
                    parts[p] = parts[p] + g * part
        res = {}
        res["alpha"], res["gamma"] = _pair(aff.D, parts[0], parts[1], "p", workers)
        res["beta"], res["delta"] = _pair(aff.D, parts[2], parts[3], "d", workers)
        q = {f: np.broadcast_to(res[f], chunk)[..., None, None] for f in res}
        eye = np.eye(2)
        kp2, kd2 = q["alpha"] * eye + q["gamma"] * _J, q["beta"] * eye + q["delta"] * _J
        res["margin"] = criterion(eye, kp2, kd2, workers=workers).margin
        sound = criterion(aff.D, Kp, Kd, workers=workers)  # the verdict, rounding included
        res["certified"] = sound.certified & (res["margin"] > 0)
        res["decay_rate"] = decay_rate(aff.D, Kp, Kd, workers=workers)
        for f in _FIELDS:
            out[f][start:stop] = np.broadcast_to(res[f], chunk)
        indeterminate[start:stop] = np.broadcast_to(sound.verdict == "indeterminate", chunk)
    return StabilityRecord(**out), indeterminate


def _resolution(resolution: Any, k: int) -> tuple[int, ...]:
    res = (resolution,) * k if np.ndim(resolution) == 0 else tuple(resolution)
    if len(res) != k or any(
        isinstance(r, bool) or not isinstance(r, int | np.integer) or r < 2 for r in res
    ):
        raise ModelError(f"resolution must be an int >= 2 or {k} of them, got {resolution!r}")
    return tuple(int(r) for r in res)


def _check_span(owner: str, span: Any) -> float:
    real = isinstance(span, int | float | np.integer | np.floating) and not isinstance(span, bool)
    if not (real and math.isfinite(span) and span > 0):
        raise ModelError(f"{owner}: span must be a finite number > 0, got {span!r}")
    return float(span)


def _spans(span: Any, k: int, owner: str = "span") -> tuple[float, ...]:
    """``span`` as one half-width factor per axis: a scalar for all, or ``k`` of them."""
    if np.ndim(span) == 0:
        return (_check_span(owner, span),) * k
    spans = tuple(span)
    if len(spans) != k:
        raise ModelError(f"{owner}: span must be one number or {k} of them, got {span!r}")
    return tuple(_check_span(owner, s) for s in spans)


def _half_width(aff: AffineGains, name: str, span: float) -> tuple[float, float]:
    """``(v, h)``: the design value of ``name`` and the half-width ``span · max(|v|, s)``."""
    j = aff.index(name)
    v = float(aff.gains[j])
    others = [i for i in range(len(aff.gain_names)) if i != j]
    same = [i for i in others if is_derivative(aff.gain_names[i]) == is_derivative(name)]
    scale = 0.0
    for group in (same, others):
        scale = max((abs(float(aff.gains[i])) for i in group), default=0.0)
        if scale > 0:
            break
    return v, span * max(abs(v), scale if scale > 0 else 1.0)


def auto_range(aff: AffineGains, name: str, span: float = 2.0) -> tuple[float, float]:
    """Default axis range of gain ``name`` around the design value.

    The rule: with ``v`` the design value and ``s`` a scale, the half-width is
    ``h = span · max(|v|, s)`` where ``s`` is the largest ``|gain|`` among the
    other gains of the same kind (proportional ``kp…`` or derivative ``kd…``),
    else among all other gains, else 1. A symmetric gain gets ``[v − h, v + h]``,
    cut at 0 when ``v ≥ 0`` (a negative symmetric gain destabilises); an
    anti-symmetric gain (name contains ``"as"``) gets ``[−(|v| + h), |v| + h]``,
    both signs and centred on 0, so sign symmetries (e.g. in ``kdas``) show.

    The rule knows the gains only, not the regions: :func:`framed_ranges`
    frames a map on the regions' edges and falls back on this rule where an
    edge is not found.

    Parameters
    ----------
    aff : AffineGains
    name : str
        Gain name.
    span : float
        Half-width in units of the scale [-], > 0.

    Returns
    -------
    (float, float)
        ``(lo, hi)`` in the gain's unit.
    """
    v, h = _half_width(aff, name, _check_span("auto_range", span))
    if is_antisymmetric(name):
        return -(abs(v) + h), abs(v) + h
    return (max(v - h, 0.0) if v >= 0 else v - h), v + h


def search_range(aff: AffineGains, name: str, span: float = 100.0) -> tuple[float, float]:
    """Range in which :func:`framed_ranges` looks for the region edges of gain ``name``.

    :func:`auto_range`'s rule with a wider default ``span`` and without the cut at
    0 for symmetric gains (the region edge of a symmetric gain may lie at a
    negative value: ``[v − h, v + h]``); anti-symmetric gains get
    ``[−(|v| + h), |v| + h]``.

    Parameters
    ----------
    aff : AffineGains
    name : str
        Gain name.
    span : float
        Half-width in units of the gain scale [-], > 0.

    Returns
    -------
    (float, float)
        ``(lo, hi)`` in the gain's unit; it contains the design value.
    """
    v, h = _half_width(aff, name, _check_span("search_range", span))
    if is_antisymmetric(name):
        return -(abs(v) + h), abs(v) + h
    return v - h, v + h


def _check_range(name: str, rng: Any) -> tuple[float, float]:
    try:
        lo, hi = (float(x) for x in rng)
    except (TypeError, ValueError):
        raise ModelError(f"range of gain {name!r} must be a (lo, hi) pair, got {rng!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise ModelError(f"range of gain {name!r} must be finite with lo < hi, got {rng!r}")
    return lo, hi


def _axis_values(
    aff: AffineGains, name: str, rng: Any, n: int, span: float
) -> tuple[np.ndarray, tuple[float, float]]:
    lo, hi = _check_range(name, auto_range(aff, name, span) if rng is None else rng)
    values = np.linspace(lo, hi, n)
    if math.isclose(lo, -hi, rel_tol=1e-15):  # make a range centred on 0 exactly mirror
        values = 0.5 * (values - values[::-1])
    return values, (lo, hi)
