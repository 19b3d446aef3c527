"""The PD grasp controller and the gain-name grammar (private; re-exported by
:mod:`codesign.model`).

docs/theory/dynamics.rst: the controller's structures (``scalar``, ``diagonal``, ``full``),
its gains vector, their bounds, what each gain is, read from its name, and the
joint torque it applies (with the topology's own skew matrix ``S``).

Import convention::

    import codesign as cds
    from codesign.model import Controller, GainKind

    cds.model.Controller("scalar", 2).gain_names  # ("kps", "kpas", "kds", "kdas")
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from codesign.errors import ModelError

__all__ = ["CONTROLLER_STRUCTURES", "Controller", "GainKind", "is_antisymmetric", "is_derivative"]

CONTROLLER_STRUCTURES = ("scalar", "diagonal", "full")


@dataclass(frozen=True)
class GainKind:
    """What one controller gain is, read from its name (the gain-name grammar's one owner).

    Names: ``kps``, ``kpas``, ``kds``, ``kdas`` (``scalar``); ``kp_<j>``, ``kd_<j>``
    (``diagonal``); ``kp_s_<i><j>``, ``kp_as_<i><j>``, ``kd_s_<i><j>``,
    ``kd_as_<i><j>`` (``full``, ``i <= j``, ``i < j`` for the skew parts).

    Attributes
    ----------
    name : str
    derivative : bool
        A damping gain (of ``Kd_c``) rather than a stiffness gain (of ``Kp_c``).
    antisymmetric : bool
        A gain of a skew (anti-symmetric) part.
    off_diagonal : bool
        An off-diagonal entry ``i != j`` of a symmetric part (``full``), bounded
        both ways.
    joints : tuple of int
        The joints the gain acts on (empty for ``scalar``: every joint).
    """

    name: str
    derivative: bool
    antisymmetric: bool
    off_diagonal: bool
    joints: tuple[int, ...]

    @classmethod
    def parse(cls, name: str) -> GainKind:
        """The kind of gain ``name``; :class:`ModelError` if it is not a controller gain name."""
        if name in ("kps", "kpas", "kds", "kdas"):
            return cls(name, name[1] == "d", name.endswith("as"), False, ())
        parts = str(name).split("_")
        ok_head = parts[0] in ("kp", "kd")
        if ok_head and len(parts) == 2 and parts[1].isdigit():
            return cls(name, parts[0] == "kd", False, False, (int(parts[1]),))
        if ok_head and len(parts) == 3 and parts[1] in ("s", "as") and len(parts[2]) == 2 \
                and parts[2].isdigit():  # fmt: skip
            i, j = int(parts[2][0]), int(parts[2][1])
            skew = parts[1] == "as"
            return cls(name, parts[0] == "kd", skew, not skew and i != j, (i, j))
        raise ModelError(
            f"GainKind: {name!r} is not a controller gain name (kps, kpas, kds, kdas; kp_<j>, "
            "kd_<j>; kp_s_<ij>, kp_as_<ij>, kd_s_<ij>, kd_as_<ij>)"
        )


def is_antisymmetric(name: str) -> bool:
    """True for a gain of a skew part (``kpas``, ``kdas``, ``kp_as_01``, ``kd_as_01``)."""
    return GainKind.parse(name).antisymmetric


def is_derivative(name: str) -> bool:
    """True for a damping gain (``kds``, ``kdas``, ``kd_0``, ``kd_s_01`` …)."""
    return GainKind.parse(name).derivative


@dataclass(frozen=True)
class Controller:
    """Structure of the PD grasp controller (docs/theory/dynamics.rst).

    ``τ_ctrl = τ* − Kp_c (q_g − q_g*) − Kd_c q_g'`` with

    - ``scalar``: ``Kp_c = kps·I + kpas·S``, ``Kd_c = kds·I + kdas·S`` (4 gains),
    - ``diagonal``: ``Kp_c = diag(kp_j)``, ``Kd_c = diag(kd_j)`` (2·n_g gains),
    - ``full``: any symmetric plus any skew part for each of Kp_c and Kd_c
      (upper triangles of the symmetric parts, strict upper triangles of the skew
      parts: 2·n_g² gains).

    Gains are in [N·m/rad] / [N·m·s/rad] for revolute joints, [N/m] / [N·s/m] for
    prismatic ones. A gripper without joints has no gains.

    Parameters
    ----------
    structure : {"scalar", "diagonal", "full"}
    n_joints : int
        Number of gripper joints n_g.
    S : array_like, shape (n_g, n_g), optional
        Skew matrix of the topology (``Topology.S``), used by ``scalar``; None: no
        skew matrix (then :meth:`matrices` needs one passed).
    """

    structure: str
    n_joints: int
    S: np.ndarray | None = field(default=None, compare=False, repr=False)

    def __post_init__(self):
        if self.structure not in CONTROLLER_STRUCTURES:
            raise ModelError(
                f"Controller: structure must be one of {CONTROLLER_STRUCTURES}, "
                f"got {self.structure!r}"
            )
        if self.n_joints < 0:
            raise ModelError(f"Controller: n_joints must be >= 0, got {self.n_joints}")
        if self.S is not None:
            S = np.array(self.S, dtype=float).reshape(self.n_joints, self.n_joints)
            S.flags.writeable = False
            object.__setattr__(self, "S", S)

    @property
    def gain_names(self) -> tuple[str, ...]:
        """Names of the gains, in the order of the gains vector."""
        n = self.n_joints
        if n == 0:
            return ()
        if self.structure == "scalar":
            return ("kps", "kpas", "kds", "kdas")
        if self.structure == "diagonal":
            return tuple(f"kp_{j}" for j in range(n)) + tuple(f"kd_{j}" for j in range(n))
        upper = [(i, j) for i in range(n) for j in range(i, n)]
        strict = [(i, j) for i in range(n) for j in range(i + 1, n)]
        return (
            tuple(f"kp_s_{i}{j}" for i, j in upper)
            + tuple(f"kp_as_{i}{j}" for i, j in strict)
            + tuple(f"kd_s_{i}{j}" for i, j in upper)
            + tuple(f"kd_as_{i}{j}" for i, j in strict)
        )

    @property
    def n_gains(self) -> int:
        """Length of the gains vector."""
        return len(self.gain_names)

    @property
    def gain_kinds(self) -> tuple[GainKind, ...]:
        """:class:`GainKind` of each gain, in the order of the gains vector."""
        return tuple(GainKind.parse(n) for n in self.gain_names)

    def gain_bounds(self, *, kp_min: float, kp_max: float, kd_min: float, kd_max: float,
                    kpas_max: float, kdas_max: float) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
        """Lower and upper bounds of the gains vector from per-kind limits.

        Symmetric stiffness gains (``kps``, ``kp_j``, diagonal ``kp_s_jj``) get
        ``[kp_min, kp_max]``, damping ones ``[kd_min, kd_max]``; anti-symmetric
        gains ``[−kpas_max, kpas_max]`` and ``[−kdas_max, kdas_max]``; off-diagonal
        symmetric entries (``full``) ``±kp_max`` / ``±kd_max``.

        Parameters
        ----------
        kp_min, kp_max : float
            Stiffness gain limits [N·m/rad or N/m].
        kd_min, kd_max : float
            Damping gain limits [N·m·s/rad or N·s/m].
        kpas_max, kdas_max : float
            Largest magnitude of the anti-symmetric gains (same units).

        Returns
        -------
        lower, upper : ndarray (n_gains,)
        """
        lower, upper = [], []
        for kind in self.gain_kinds:
            if kind.antisymmetric:
                bound = kdas_max if kind.derivative else kpas_max
                lower.append(-bound)
                upper.append(bound)
                continue
            hi = kd_max if kind.derivative else kp_max
            lo = kd_min if kind.derivative else kp_min
            lower.append(-hi if kind.off_diagonal else lo)
            upper.append(hi)
        return np.array(lower, dtype=float), np.array(upper, dtype=float)

    def matrices(self, gains, S=None):
        """Controller matrices ``(Kp_c, Kd_c)`` from a gains vector (CasADi or numpy).

        Parameters
        ----------
        gains : casadi.SX, casadi.MX or array_like, shape (n_gains,)
        S : array_like, shape (n_g, n_g), optional
            Skew matrix used by ``scalar``; None: the controller's own :attr:`S`.
        """
        n = self.n_joints
        if S is None:
            S = self.S
        if S is None and self.structure == "scalar" and n:
            raise ModelError("Controller: a scalar controller needs the topology's skew matrix S")
        symbolic = isinstance(gains, ca.SX | ca.MX)
        g = gains if symbolic else ca.DM(np.asarray(gains, dtype=float).reshape(-1, 1))
        if g.numel() != self.n_gains:
            raise ModelError(f"Controller: expected {self.n_gains} gains, got {g.numel()}")
        if n == 0:
            kp = kd = ca.DM(0, 0)
        elif self.structure == "scalar":
            eye, s = ca.DM.eye(n), ca.DM(np.asarray(S, dtype=float))
            kp = g[0] * eye + g[1] * s
            kd = g[2] * eye + g[3] * s
        elif self.structure == "diagonal":
            kp, kd = ca.diag(g[:n]), ca.diag(g[n:])
        else:
            kp, rest = self._sym_plus_skew(g, n)
            kd, _ = self._sym_plus_skew(rest, n)
        if symbolic:
            return kp, kd
        return np.array(ca.DM(kp)), np.array(ca.DM(kd))

    def torque(self, gains, q_g, qd_g, q_g_star, tau_star):
        """Joint torque ``τ_ctrl = τ* − Kp_c (q_g − q_g*) − Kd_c q_g'`` (CasADi).

        Parameters
        ----------
        gains : casadi.SX, shape (n_gains,)
        q_g, qd_g, q_g_star : casadi.SX, shape (n_g,)
            Joint positions, velocities and their equilibrium values [rad or m, /s].
        tau_star : casadi.SX, shape (n_g,)
            Feed-forward joint torques [N·m or N].
        """
        kp_c, kd_c = self.matrices(gains)
        tau = tau_star
        if self.n_joints:
            tau = tau - kp_c @ (q_g - q_g_star) - kd_c @ qd_g
        return tau

    @staticmethod
    def _sym_plus_skew(g, n):
        """Symmetric + skew n×n matrix from the head of ``g``; returns it and the rest.

        The head holds the upper triangle of the symmetric part (row by row), then
        the strict upper triangle of the skew part.
        """
        upper = [(i, j) for i in range(n) for j in range(i, n)]
        strict = [(i, j) for i in range(n) for j in range(i + 1, n)]
        sym = {ij: g[m] for m, ij in enumerate(upper)}
        skew = {ij: g[len(upper) + m] for m, ij in enumerate(strict)}
        entries = [[None] * n for _ in range(n)]
        for i in range(n):
            for j in range(n):
                a = sym[(min(i, j), max(i, j))]
                if i != j:
                    a = a + skew[(i, j)] if i < j else a - skew[(j, i)]
                entries[i][j] = a
        matrix = ca.vertcat(*[ca.horzcat(*row) for row in entries])
        return matrix, g[len(upper) + len(strict) :]
