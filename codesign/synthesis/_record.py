"""What a design stores beyond its solution: the model's account of its grasp (private;
re-exported by :mod:`codesign.synthesis`).

:func:`design_record` evaluates a solved design's :class:`~codesign.model.GraspPoint`:
the linearisation and its eigenvalues, the contact state at ``q*``, the pads'
centres and radii, the feed-forward torques, the gain units, the per-contact
geometry and stiffness that rebuild the object block of Kp without codesign,
and the classical grasp quality (force closure, Ferrari–Canny ε). The results
writer (:meth:`codesign.results.ResultsWriter.write_design`) only stores it.

Import convention::

    import codesign as cds
    record = cds.synthesis.design_record(result, model)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from codesign._util import rotation
from codesign.errors import CodesignError
from codesign.forces import grasp_quality
from codesign.maps import gain_units

__all__ = ["DesignRecord", "design_record"]


@dataclass(frozen=True, eq=False)
class DesignRecord:
    """The model's account of a design's grasp, as stored in ``/designs/<id>``.

    Attributes
    ----------
    D, Kp, Kd, A : ndarray
        Linearisation at ``q*`` (:class:`~codesign.model.Linearization`).
    residual : ndarray (n,)
        ``Q(q*, 0)`` [N, N·m, N·m or N].
    eigenvalues : ndarray (2n,)
        Eigenvalues of A [1/s].
    state : codesign.model.ContactState
        Contact quantities at ``q*`` (world frame).
    pad_centres : ndarray (k, 2)
        Pad centres [m].
    pad_radii : ndarray (k,)
        Pad radii [m].
    tau_star : ndarray (n_g,)
        Feed-forward joint torques [N·m or N].
    gain_units : tuple of str
        Units of the gains.
    points, normals : ndarray (k, 2)
        Contact points and outward normals in the object's body frame [m, -].
    curvature, radius_of_curvature, effective_radius : ndarray (k,)
        Object curvature [1/m], its radius [m] (inf on a flat edge) and the
        effective radius ``R = r / (1 + r κ)`` of each contact [m].
    stiffness : ndarray (k, 2, 2)
        Contact stiffness of the law at each contact [N/m] (rows f_t, f_n;
        columns dt, dn).
    mu : float
        Friction coefficient of the law [-] (NaN when it has none).
    force_closure : bool
        Whether the contacts are in force closure (μ of the law).
    epsilon : float
        Ferrari–Canny ε [-] (NaN when not evaluated).
    epsilon_torque_scale : float
        Length scale of ε's torques [m].
    quality_note : str
        Why the quality was not evaluated; empty otherwise.
    """

    D: np.ndarray
    Kp: np.ndarray
    Kd: np.ndarray
    A: np.ndarray
    residual: np.ndarray
    eigenvalues: np.ndarray
    state: object
    pad_centres: np.ndarray
    pad_radii: np.ndarray
    tau_star: np.ndarray
    gain_units: tuple[str, ...]
    points: np.ndarray
    normals: np.ndarray
    curvature: np.ndarray
    radius_of_curvature: np.ndarray
    effective_radius: np.ndarray
    stiffness: np.ndarray
    mu: float
    force_closure: bool
    epsilon: float
    epsilon_torque_scale: float
    quality_note: str


def design_record(result, model) -> DesignRecord:
    """Linearise a design's grasp point and evaluate its contacts, pads and grasp quality.

    Parameters
    ----------
    result : codesign.nlp.CodesignResult
        The design; ``result.point`` must be set.
    model : codesign.model.GraspModel
        The model the design was solved with.
    """
    point = result.point
    lin = model.linearize(point)
    fk = model.kinematics.forward(q_g=point.q[3:], dims=point.dims)
    state = model.contacts(point, point.q)
    radii = np.array(fk["pad_radii"], dtype=float).reshape(-1)
    rot, d = rotation(float(point.q[2])), point.q[:2]
    kappa = np.asarray(point.geometry.curvature, dtype=float)
    rho = np.full(kappa.shape, np.inf)
    rho[kappa > 0] = 1.0 / kappa[kappa > 0]
    r_eff = radii / (1.0 + radii * kappa)
    law = model.contact_law
    per_contact = zip(r_eff, state.dn, point.slopes, strict=True)
    stiffness = np.array([law.stiffness(R, dn, c) for R, dn, c in per_contact], dtype=float)
    points = np.asarray((state.object_points - d) @ rot, dtype=float)  # row-wise Rᵀ(x − d)
    normals = np.asarray((-state.normals) @ rot, dtype=float)  # outward: minus pad → object
    mu = float(getattr(law, "mu", math.nan))
    try:
        quality = grasp_quality(points, normals, mu)
        closure, epsilon, length = quality.force_closure, quality.epsilon, quality.torque_scale
        note = ""
    except CodesignError as exc:  # e.g. no finite contact state: not evaluated
        closure, epsilon, length, note = False, math.nan, math.nan, str(exc)
    return DesignRecord(
        D=lin.D, Kp=lin.Kp, Kd=lin.Kd, A=lin.A, residual=lin.residual,
        eigenvalues=np.linalg.eigvals(lin.A), state=state,
        pad_centres=np.array(fk["pad_centres"], dtype=float).reshape(2, model.k).T,
        pad_radii=radii, tau_star=model.balanced_tau(point), gain_units=gain_units(model),
        points=points, normals=normals, curvature=kappa, radius_of_curvature=rho,
        effective_radius=r_eff, stiffness=stiffness, mu=mu, force_closure=bool(closure),
        epsilon=float(epsilon), epsilon_torque_scale=float(length), quality_note=note,
    )  # fmt: skip
