"""Forward kinematics, mass matrix and torques of a topology as named CasADi Functions:
:class:`Pose`, :class:`Kinematics`, :func:`build_kinematics` (private; re-exported by
:mod:`codesign.kinematics`).

Import convention::

    import codesign as cds
    from codesign.kinematics import Kinematics
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import casadi as ca
import numpy as np

from codesign.errors import TopologyError
from codesign.kinematics._topology import Topology

__all__ = ["Kinematics", "Pose", "build_kinematics"]

_FORWARD_OUT = (
    "pad_centres",
    "pad_radii",
    "joint_origins",
    "joint_axes",
    "link_start",
    "link_end",
    "link_com",
)


# ---- kinematics ----


@dataclass(frozen=True, eq=False)
class Pose:
    """Numeric pose of a topology at one (q_g, dims).

    Attributes
    ----------
    pad_centres : numpy.ndarray
        (2, k) pad centres in the world [m].
    pad_radii : numpy.ndarray
        (k,) pad radii [m].
    pad_origin : numpy.ndarray
        (2, k) origin of the body each pad is fixed to [m].
    pad_angle : numpy.ndarray
        (k,) angle of that body's frame [rad].
    joint_origins, joint_axes : numpy.ndarray
        (2, n_g) joint positions [m] and unit axes (see :class:`Kinematics`).
    link_start, link_end, link_com : numpy.ndarray
        (2, n_links) link end points and centres of mass [m].
    """

    pad_centres: np.ndarray
    pad_radii: np.ndarray
    pad_origin: np.ndarray
    pad_angle: np.ndarray
    joint_origins: np.ndarray
    joint_axes: np.ndarray
    link_start: np.ndarray
    link_end: np.ndarray
    link_com: np.ndarray


def _cols(columns: list[ca.SX], rows: int) -> ca.SX:
    """Horizontal concatenation that keeps ``rows`` rows when there are no columns."""
    return ca.horzcat(*columns) if columns else ca.SX(rows, 0)


def _rot(angle: ca.SX, x: ca.SX, y: ca.SX) -> ca.SX:
    """``R(angle) (x, y)`` as a 2-vector."""
    c, s = ca.cos(angle), ca.sin(angle)
    return ca.vertcat(c * x - s * y, s * x + c * y)


class Kinematics:
    """Named CasADi Functions of a topology, built once.

    Parameters
    ----------
    topology : Topology
        The gripper description.

    Attributes
    ----------
    topology : Topology
        The description the Functions were built from.
    forward : casadi.Function
        ``forward(q_g[n_g], dims[n_dims])`` →
        ``pad_centres`` (2×k) [m], ``pad_radii`` (1×k) [m],
        ``joint_origins`` (2×n_g) [m], ``joint_axes`` (2×n_g),
        ``link_start``, ``link_end``, ``link_com`` (2×n_links) [m].
        A joint origin is the frame origin where the joint acts (for a
        prismatic joint: before it translates). ``joint_axes`` is the unit
        direction of travel for a prismatic joint; for a revolute joint (axis
        z, implicit) it is the unit direction of the link that follows it.
    pad_frame : casadi.Function
        ``pad_frame(q_g, dims)`` → ``origin`` (2×k) [m], ``angle`` (1×k) [rad]:
        pose of the body each pad is fixed to (its link frame at the link start,
        or the chain base for ``link = -1``), so that
        ``centre = origin + R(angle) (along, across)``.
    mass_matrix : casadi.Function
        ``mass_matrix(q_g, dims)`` → ``D_g`` (n_g×n_g) [kg, kg·m, kg·m²]:
        ``Σ_b m_b J_vᵀJ_v + I_b J_ωᵀJ_ω`` over links (uniform bars, mass
        ρL, inertia mL²/12 about the centre) and pads (point mass at the centre
        plus disk inertia ½ m r²).
    gravity_force : casadi.Function
        ``gravity_force(q_g, dims, gravity[2])`` → ``tau_g`` (n_g) [N·m or N]:
        ``−∂V/∂q_g`` with ``V = −Σ_b m_b gᵀ com_b``; ``gravity`` in [m/s²].
    joint_torque : casadi.Function
        ``joint_torque(q_g, dims, forces[2×k])`` → ``tau`` (n_g) [N·m or N]:
        generalised joint forces ``Σ_i J_iᵀ F_i`` of forces ``F_i`` [N] acting
        *on* pad i at its centre. Revolute: ``(p_i − o_j) × F_i``; prismatic:
        ``a_jᵀ F_i`` (docs/theory/dynamics.rst).
    wrench_torque : casadi.Function
        ``wrench_torque(q_g, dims, forces[2×k], moments[1×k])`` → ``tau`` (n_g):
        as joint_torque plus moments ``M_i`` [N·m] on pad i's body. A force F
        applied at a pad-fixed point y is the force F at the centre c plus the
        moment ``(y − c) × F``.

    Notes
    -----
    The Functions use SX internally; call them with numbers (numeric) or with
    SX/MX symbols (to embed them in a larger expression). With n_g = 0 (a
    fixture) ``q_g`` is 0×1 and ``D_g`` is 0×0.
    """

    def __init__(self, topology: Topology) -> None:
        if not isinstance(topology, Topology):
            raise TopologyError(f"Kinematics: topology must be a Topology, got {topology!r}")
        self.topology = topology
        n_g, n_d, k = topology.n_joints, topology.n_dims, topology.n_pads
        q = ca.SX.sym("q_g", n_g)
        dims = ca.SX.sym("dims", n_d)
        index = {name: i for i, name in enumerate(topology.dimension_names)}

        def val(v: float | str) -> ca.SX:
            return dims[index[v]] if isinstance(v, str) else ca.SX(v)

        rows = {"pad_radii": 1, "angle": 1}  # every other column is a 2-vector
        cols: dict[str, list[ca.SX]] = {n: [] for n in (*_FORWARD_OUT, "origin", "angle")}
        bodies: list[tuple[ca.SX, ca.SX, ca.SX, ca.SX]] = []  # (com, angle, mass, inertia)
        j = 0
        for chain in topology.chains:
            pos = ca.vertcat(val(chain.base_x), val(chain.base_y))
            phi = val(chain.base_angle)
            frames = [(pos, phi)]  # frames[ℓ + 1] = (start, angle) of link ℓ; [0] = base
            for joint, link in zip(chain.joints, chain.links, strict=True):
                cols["joint_origins"].append(pos)
                if joint.kind == "revolute":
                    phi = phi + q[j] + joint.offset
                    cols["joint_axes"].append(ca.vertcat(ca.cos(phi), ca.sin(phi)))
                else:
                    axis = ca.vertcat(
                        ca.cos(phi + joint.axis_angle), ca.sin(phi + joint.axis_angle)
                    )
                    cols["joint_axes"].append(axis)
                    pos = pos + (q[j] + joint.offset) * axis
                j += 1
                length = val(link.length)
                u = ca.vertcat(ca.cos(phi), ca.sin(phi))
                com = pos + 0.5 * length * u
                cols["link_start"].append(pos)
                cols["link_end"].append(pos + length * u)
                cols["link_com"].append(com)
                mass = link.linear_density * length
                bodies.append((com, phi, mass, mass * length**2 / 12.0))
                frames.append((pos, phi))
                pos = pos + length * u
            for pad in chain.pads:
                origin, angle = frames[pad.link + 1]
                centre = origin + _rot(angle, val(pad.along), val(pad.across))
                radius = val(pad.radius)
                for name, x in zip(
                    ("pad_centres", "pad_radii", "origin", "angle"),
                    (centre, radius, origin, angle),
                    strict=True,
                ):
                    cols[name].append(x)
                if pad.link >= 0 and pad.mass > 0.0:
                    bodies.append((centre, angle, ca.SX(pad.mass), 0.5 * pad.mass * radius**2))
        out = {name: _cols(c, rows.get(name, 2)) for name, c in cols.items()}

        ins, in_names = [q, dims], ["q_g", "dims"]
        fw = [out[name] for name in _FORWARD_OUT]
        self.forward = ca.Function("forward", ins, fw, in_names, list(_FORWARD_OUT))
        frame = [out["origin"], out["angle"]]
        self.pad_frame = ca.Function("pad_frame", ins, frame, in_names, ["origin", "angle"])

        D = ca.SX(n_g, n_g)
        for com, angle, mass, inertia in bodies:
            Jv, Jw = ca.jacobian(com, q), ca.jacobian(angle, q)
            D = D + mass * (Jv.T @ Jv) + inertia * (Jw.T @ Jw)
        D = 0.5 * (D + D.T)
        self.mass_matrix = ca.Function("mass_matrix", ins, [D], in_names, ["D_g"])

        g = ca.SX.sym("gravity", 2)
        V = ca.SX(0.0)
        for com, _angle, mass, _inertia in bodies:
            V = V - mass * ca.dot(g, com)
        tau_g = -ca.jacobian(V, q).T  # (n_g, 1), also for n_g = 0
        self.gravity_force = ca.Function(
            "gravity_force", [q, dims, g], [tau_g], [*in_names, "gravity"], ["tau_g"]
        )

        F = ca.SX.sym("forces", 2, k)
        M = ca.SX.sym("moments", 1, k)
        tau_F, tau_M = ca.SX(n_g, 1), ca.SX(n_g, 1)
        for i in range(k):
            tau_F = tau_F + ca.jacobian(out["pad_centres"][:, i], q).T @ F[:, i]
            tau_M = tau_M + ca.jacobian(out["angle"][0, i], q).T * M[0, i]
        self.joint_torque = ca.Function(
            "joint_torque", [*ins, F], [tau_F], [*in_names, "forces"], ["tau"]
        )
        self.wrench_torque = ca.Function(
            "wrench_torque",
            [*ins, F, M],
            [tau_F + tau_M],
            [*in_names, "forces", "moments"],
            ["tau"],
        )

    def __reduce__(self) -> tuple[type[Kinematics], tuple[Topology]]:
        """Pickle as the topology; the Functions are rebuilt on unpickling."""
        return (Kinematics, (self.topology,))

    def __repr__(self) -> str:
        t = self.topology
        return f"Kinematics({t.name!r}: n_g={t.n_joints}, k={t.n_pads}, n_dims={t.n_dims})"

    def _checked(self, what: str, value: object, n: int) -> np.ndarray:
        x = np.asarray(value, dtype=float).reshape(-1)
        if x.shape != (n,) or not np.all(np.isfinite(x)):
            raise TopologyError(
                f"Kinematics {self.topology.name!r}: {what} must be {n} finite values,"
                f" got {np.asarray(value).tolist()}"
            )
        return x

    def q_vector(self, q_g: object = None) -> np.ndarray:
        """Numeric joint vector [rad or m]: ``None`` → ``topology.q_nominal``; else checked."""
        if q_g is None:
            return np.array(self.topology.q_nominal, dtype=float)
        return self._checked("q_g", q_g, self.topology.n_joints)

    def dims_vector(self, dims: object = None) -> np.ndarray:
        """Numeric dimension vector [m or rad].

        ``None`` → nominal; a mapping ``{name: value}`` → nominal with overrides
        (see :meth:`Topology.dimension_vector`); an array of length n_dims →
        checked copy.
        """
        if dims is None:
            return self.topology.dimension_nominal
        if isinstance(dims, Mapping):
            return self.topology.dimension_vector(**dict(dims))
        return self._checked("dims", dims, self.topology.n_dims)

    def pose(self, q_g: object = None, dims: object = None) -> Pose:
        """Evaluate ``forward`` and ``pad_frame`` numerically.

        Parameters
        ----------
        q_g : array_like, optional
            Joint vector [rad or m]; default ``topology.q_nominal``.
        dims : None, mapping or array_like, optional
            Dimensions (see :meth:`dims_vector`); default nominal.

        Returns
        -------
        Pose
        """
        q, d = self.q_vector(q_g), self.dims_vector(dims)
        out = dict(self.forward(q_g=q, dims=d))
        frame = self.pad_frame(q_g=q, dims=d)
        out["pad_origin"], out["pad_angle"] = frame["origin"], frame["angle"]
        flat = ("pad_radii", "pad_angle")
        return Pose(**{n: x.full().reshape(-1) if n in flat else x.full() for n, x in out.items()})


def build_kinematics(topology: Topology) -> Kinematics:
    """Build the CasADi Functions of ``topology`` (same as ``Kinematics(topology)``)."""
    return Kinematics(topology)
