"""The model's records: contact geometry, grasp point, contact state, equilibrium,
linearisation (private; re-exported by :mod:`codesign.model`).

Import convention::

    import codesign as cds
    point = cds.model.GraspPoint(q=..., dims=..., gains=..., geometry=..., ...)
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from codesign.errors import ModelError

__all__ = ["ContactGeometry", "ContactState", "Equilibrium", "GraspPoint", "Linearization"]


@dataclass(frozen=True)
class ContactGeometry:
    """Contact points on the object, in the body frame (origin at the centre of mass).

    Parameters
    ----------
    points : ndarray, shape (k, 2)
        Nominal contact points ``p_i`` [m].
    normals : ndarray, shape (k, 2)
        Outward unit normals ``ν_i`` of the object at ``p_i``.
    curvature : ndarray, shape (k,)
        Curvature ``κ_i = 1/ρ_i`` [1/m] of the object at ``p_i``; 0 on a flat edge.
        Convex contact only: κ ≥ 0.
    """

    points: np.ndarray
    normals: np.ndarray
    curvature: np.ndarray

    def __post_init__(self):
        points = np.array(self.points, dtype=float, ndmin=2)
        normals = np.array(self.normals, dtype=float, ndmin=2)
        curvature = np.array(self.curvature, dtype=float, ndmin=1)
        k = points.shape[0]
        if points.shape != (k, 2) or normals.shape != (k, 2) or curvature.shape != (k,):
            raise ModelError(
                "ContactGeometry: points and normals must be (k, 2) and curvature (k,), got "
                f"{points.shape}, {normals.shape}, {curvature.shape}"
            )
        if not (np.all(np.isfinite(points)) and np.all(np.isfinite(normals))):
            raise ModelError("ContactGeometry: points and normals must be finite")
        norms = np.linalg.norm(normals, axis=1)
        if np.any(np.abs(norms - 1.0) > 1e-9):
            raise ModelError(f"ContactGeometry: normals must be unit vectors, norms {norms}")
        if np.any(~np.isfinite(curvature)) or np.any(curvature < 0):
            raise ModelError(
                f"ContactGeometry: curvature must be finite and >= 0 [1/m], got {curvature}"
            )
        for name, value in (("points", points), ("normals", normals), ("curvature", curvature)):
            value.flags.writeable = False
            object.__setattr__(self, name, value)

    @property
    def k(self) -> int:
        """Number of contacts."""
        return self.points.shape[0]

    @classmethod
    def from_boundary(cls, boundary, indices, centroid=(0.0, 0.0)) -> ContactGeometry:
        """Contacts at the samples ``indices`` of a sampled boundary.

        Parameters
        ----------
        boundary : codesign.objects.Boundary
            Sampled boundary in the shape's frame.
        indices : sequence of int
            Which samples carry the contacts, in pad order.
        centroid : array_like, shape (2,)
            Centre of mass in the shape's frame [m]; points are shifted so the body
            frame's origin is the centre of mass.
        """
        idx = np.asarray(indices, dtype=int)
        kappa = np.asarray(boundary.curvature, dtype=float)[idx]
        if np.any(kappa < 0):
            raise ModelError(f"ContactGeometry: samples {idx[kappa < 0]} are concave")
        return cls(
            points=np.asarray(boundary.points, dtype=float)[idx] - np.asarray(centroid),
            normals=np.asarray(boundary.normals, dtype=float)[idx],
            curvature=kappa,
        )


@dataclass(frozen=True)
class GraspPoint:
    """Numeric values of every model input at one grasp.

    Parameters
    ----------
    q : ndarray, shape (n,)
        Equilibrium configuration ``q* = (dx, dy, θ, q_g)`` [m, m, rad, rad or m].
    dims : ndarray, shape (n_dims,)
        Design dimensions in the topology's order [m].
    gains : ndarray, shape (n_gains,)
        Controller gains (see :class:`Controller`).
    geometry : ContactGeometry
        Contact points on the object (body frame).
    slopes : ndarray, shape (k,)
        Walton loading slopes ``c_i = δt_i*/δn_i*`` [-].
    tau_star : ndarray, shape (n_g,) or None
        Feed-forward joint torques [N·m or N]; None = the value that balances the
        gripper at ``q*`` (see :meth:`GraspModel.equilibrium`).
    mass : float
        Object mass [kg].
    inertia : float
        Object inertia about its centre of mass [kg·m²].
    wrench : ndarray, shape (3,)
        External force [N] and moment [N·m] on the object.
    gravity : ndarray, shape (2,)
        Gravitational acceleration [m/s²] (zeros: no gravity).
    """

    q: np.ndarray
    dims: np.ndarray
    gains: np.ndarray
    geometry: ContactGeometry
    slopes: np.ndarray
    mass: float
    inertia: float
    tau_star: np.ndarray | None = None
    wrench: np.ndarray = field(default_factory=lambda: np.zeros(3))
    gravity: np.ndarray = field(default_factory=lambda: np.zeros(2))

    def __post_init__(self):
        for name in ("q", "dims", "gains", "slopes", "wrench", "gravity"):
            value = np.array(getattr(self, name), dtype=float, ndmin=1)
            if not np.all(np.isfinite(value)):
                raise ModelError(f"GraspPoint: {name} must be finite, got {value}")
            value.flags.writeable = False
            object.__setattr__(self, name, value)
        if self.tau_star is not None:
            tau = np.array(self.tau_star, dtype=float, ndmin=1)
            tau.flags.writeable = False
            object.__setattr__(self, "tau_star", tau)
        if not self.mass > 0:
            raise ModelError(f"GraspPoint: mass must be > 0 [kg], got {self.mass}")
        if not self.inertia > 0:
            raise ModelError(f"GraspPoint: inertia must be > 0 [kg m^2], got {self.inertia}")


@dataclass(frozen=True)
class ContactState:
    """Contact quantities at one configuration, one entry per contact (world frame).

    Attributes
    ----------
    dn : ndarray (k,)
        Normal overlap δn [m] (contact exists iff > 0).
    dt : ndarray (k,)
        Tangential displacement δt [m].
    normals : ndarray (k, 2)
        Unit normals n_i from the pad centre into the object.
    tangents : ndarray (k, 2)
        Unit tangents t_i = Ĵ n_i.
    object_points : ndarray (k, 2)
        Overlap end points x_i on the object [m].
    pad_points : ndarray (k, 2)
        Overlap end points y_i on the pads [m].
    f_n, f_t : ndarray (k,)
        Normal and tangential force components [N].
    forces : ndarray (k, 2)
        Contact forces F_i on the object [N].
    """

    dn: np.ndarray
    dt: np.ndarray
    normals: np.ndarray
    tangents: np.ndarray
    object_points: np.ndarray
    pad_points: np.ndarray
    f_n: np.ndarray
    f_t: np.ndarray
    forces: np.ndarray


@dataclass(frozen=True)
class Equilibrium:
    """Force balance at a grasp.

    Attributes
    ----------
    object_residual : ndarray (3,)
        Net force [N] and moment [N·m] on the object (zero at an equilibrium).
    tau_star : ndarray (n_g,)
        Feed-forward joint torques that balance the gripper [N·m or N].
    contacts : ContactState
        Contact quantities at ``q*``.
    """

    object_residual: np.ndarray
    tau_star: np.ndarray
    contacts: ContactState


@dataclass(frozen=True)
class Linearization:
    """Linearised grasp dynamics ``D Δq'' + Kd Δq' + Kp Δq = 0`` at an equilibrium.

    Attributes
    ----------
    D : ndarray (n, n)
        Mass matrix [kg, kg·m², …].
    Kp : ndarray (n, n)
        Stiffness matrix ``−∂Q/∂q`` (asymmetric in general).
    Kd : ndarray (n, n)
        Damping matrix ``−∂Q/∂q'``.
    A : ndarray (2n, 2n)
        State matrix ``[[0, I], [−D⁻¹Kp, −D⁻¹Kd]]``.
    residual : ndarray (n,)
        ``Q(q*, 0)``: zero at an equilibrium.
    """

    D: np.ndarray
    Kp: np.ndarray
    Kd: np.ndarray
    A: np.ndarray
    residual: np.ndarray

    @property
    def eigenvalues(self) -> np.ndarray:
        """Eigenvalues of A [1/s]."""
        return np.linalg.eigvals(self.A)

    @property
    def decay_rate(self) -> float:
        """σ = −max Re λ(A) [1/s]: positive iff the equilibrium is asymptotically stable."""
        return float(-np.max(self.eigenvalues.real))
