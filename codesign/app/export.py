"""``codesign export``: a results file's tables as CSV, a design's linear model for control tools.

:func:`export_tables` writes the feasibility tables and the designs as CSV for
spreadsheets and pandas. :func:`linear_system` and :func:`export_linear` give one
stored design's linearised grasp dynamics, with names and units, as ``.npz``
(numpy, python-control) or ``.mat`` (MATLAB, Octave):

- the second-order form ``M Δq'' + Kd Δq' + Kp Δq = 0`` at the design's
  equilibrium — ``M`` is the mass matrix, the results file's ``D`` (stored under
  both names), ``Kp`` and ``Kd`` the closed-loop stiffness and damping (the
  grasp's contacts and gravity with the PD controller);
- the first-order closed loop ``x' = A x`` over the state ``x = [Δq; Δq']``,
  ``A = [[0, I], [−M⁻¹Kp, −M⁻¹Kd]]``, whose eigenvalues are the stored ones
  (``σ = −max Re λ(A)`` the stored decay rate);
- the open loop with the joint torques as inputs, ``x' = A_open x + B u`` with
  ``B = [[0], [M⁻¹E]]`` (``E`` selects the joint coordinates) and
  ``A_open = A + B K``, and the PD controller as the state feedback
  ``u = −K x``, ``K = [[0, Kp_controller, 0, Kd_controller]]`` over the joint
  coordinates: ``A = A_open − B K``. ``Kp_controller`` and ``Kd_controller`` come
  from the design's gains and the topology's skew matrix; ``Kp − E Kp_controller Eᵀ``
  is the plant's own stiffness (contacts and gravity, the gains at zero).

The controller split needs the design's model, rebuilt from the file like
``codesign simulate`` does (and checked against the stored ``D``, ``Kp``, ``Kd``):
a study whose topology module is given by path needs ``--trust``.

Import convention::

    import codesign as cds
    paths = cds.app.export.export_tables("results/whole_arm_ellipse.h5", "results/csv")
    system = cds.app.export.linear_system("results/whole_arm_ellipse.h5", "design0")
    cds.app.export.export_linear("results/whole_arm_ellipse.h5", "design0", "design0.mat")
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from codesign import results as results_io
from codesign.app.stored import design_point
from codesign.errors import ArgumentError

__all__ = ["LINEAR_FORMATS", "LinearSystem", "export_linear", "export_tables", "linear_system"]

LINEAR_FORMATS = (".npz", ".mat")
"""File suffixes :func:`export_linear` writes: numpy's ``.npz``, MATLAB's ``.mat`` (v5)."""


def export_tables(path, out_dir) -> list[Path]:
    """Write the feasibility table(s) and the designs of a results file as CSV.

    One row per (object, combination, cell) and one per design, units in the
    column headers, empty cells where a value does not exist and a status column
    saying why (:func:`codesign.results.export_csv`).

    Returns
    -------
    list of Path
        The files written.
    """
    return results_io.export_csv(path, out_dir)


@dataclass(frozen=True, eq=False)
class LinearSystem:
    """One design's linearised grasp dynamics, named and with units (SI).

    ``n = 3 + n_g`` coordinates ``q`` (the object's ``dx, dy, theta``, then the
    joints), the state ``x = [Δq; Δq']`` (2n) and the inputs ``u``, the joint
    torques or forces (n_g). Every ``*_units`` array has its matrix's shape and
    holds each entry's unit (UDUNITS syntax, parseable by pint): entry (i, j)
    maps column j to row i.

    Attributes
    ----------
    design : str
        The design's id in the results file.
    M, Kp, Kd : ndarray (n, n)
        Mass matrix [kg, kg·m², …], stiffness [N/m, N·m/rad, …] and damping
        [N·s/m, …] of ``M Δq'' + Kd Δq' + Kp Δq = 0`` (closed loop; ``M`` is the
        results file's ``D``).
    Kp_controller, Kd_controller : ndarray (n_g, n_g)
        The PD controller's stiffness [N·m/rad, …] and damping [N·m·s/rad, …].
    A : ndarray (2n, 2n)
        Closed-loop state matrix [1/s, 1/s², …].
    A_open : ndarray (2n, 2n)
        Open-loop state matrix (the gains at zero), ``A = A_open − B K``.
    B : ndarray (2n, n_g)
        Input matrix of the joint torques or forces.
    K : ndarray (n_g, 2n)
        State-feedback gain of the PD controller, ``u = −K x``.
    coordinate_names, state_names, input_names : tuple of str
        ``q``'s names; the state's (``q`` then ``<name>_dot``); the inputs' (the joints).
    coordinate_units, state_units, input_units : tuple of str
    units : dict of str to ndarray of str
        Entry units of each matrix above, by its name.
    eigenvalues : ndarray (2n,) complex
        The eigenvalues stored for the design [1/s].
    decay_rate : float
        The decay rate stored for the design, ``σ = −max Re λ(A)`` [1/s].
    """

    design: str
    M: np.ndarray
    Kp: np.ndarray
    Kd: np.ndarray
    Kp_controller: np.ndarray
    Kd_controller: np.ndarray
    A: np.ndarray
    A_open: np.ndarray
    B: np.ndarray
    K: np.ndarray
    coordinate_names: tuple[str, ...]
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    coordinate_units: tuple[str, ...]
    state_units: tuple[str, ...]
    input_units: tuple[str, ...]
    units: dict
    eigenvalues: np.ndarray
    decay_rate: float

    MATRICES = ("M", "Kp", "Kd", "Kp_controller", "Kd_controller", "A", "A_open", "B", "K")
    """The matrices, in the order the files list them."""


def _unit(num: str, den: str = "1", per_s: int = 0) -> str:
    """``num/den`` times ``s^-per_s``, written for UDUNITS and pint (``1`` when it cancels)."""
    if num == den:
        out = "1"
    elif den == "1":
        out = num
    else:
        out = f"{num}/{den}" if den.isalnum() else f"{num}/({den})"
    if per_s == 0:
        return out
    power = "s" if abs(per_s) == 1 else f"s^{abs(per_s)}"
    if per_s < 0:
        return power if out == "1" else f"{out}*{power}"
    return f"{out}/{power}"


def _grid(rows: int, cols: int, unit) -> np.ndarray:
    """The (rows, cols) array of ``unit(i, j)`` (empty ones keep their shape)."""
    cells = [unit(i, j) for i in range(rows) for j in range(cols)]
    return np.array(cells, dtype=str).reshape(rows, cols)


def _stored_units(res, name: str, n: int) -> np.ndarray:
    value = res.units(name)
    return np.broadcast_to(np.array(value, dtype=str), (n, n)).copy()


def linear_system(path, design_id: str, *, trust: bool | None = None) -> LinearSystem:
    """The linearised grasp dynamics of a stored design, with the controller split off.

    Parameters
    ----------
    path : str or Path
        The results file.
    design_id : str
        The design (``/designs/<id>``).
    trust : bool, optional
        As in :func:`codesign.app.stored.load_study`: needed for a study whose
        topology module is given by path.

    Returns
    -------
    LinearSystem

    Raises
    ------
    codesign.errors.ResultsError
        No such design, or an untrusted file whose study would run code.
    codesign.errors.VerificationError
        The model rebuilt from the file does not reproduce the stored matrices.
    """
    with results_io.open(path, warn=False) as res:
        model, point, _shape = design_point(res, design_id, trust=trust)
        d = res.designs[str(design_id)]
        n = len(d.coordinate_names)
        stored_units = {
            "M": _stored_units(res, f"designs/{design_id}/D", n),
            "Kp": _stored_units(res, f"designs/{design_id}/Kp", n),
            "Kd": _stored_units(res, f"designs/{design_id}/Kd", n),
        }
        q_units = tuple(np.broadcast_to(np.array(res.units(f"designs/{design_id}/q")), (n,)))
        M, Kp, Kd = (np.array(x, dtype=float) for x in (d.D, d.Kp, d.Kd))
        eigenvalues, decay_rate = np.array(d.eigenvalues), float(d.decay_rate)
        names = tuple(str(x) for x in d.coordinate_names)
    ng = n - 3
    kp_c, kd_c = model.controller.matrices(point.gains)  # with the topology's skew matrix
    kp_c, kd_c = np.asarray(kp_c, dtype=float).reshape(ng, ng), np.asarray(kd_c, float)
    kd_c = kd_c.reshape(ng, ng)
    E = np.vstack([np.zeros((3, ng)), np.eye(ng)])
    M_inv = np.linalg.inv(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-M_inv @ Kp, -M_inv @ Kd]])
    B = np.vstack([np.zeros((n, ng)), M_inv @ E])
    K = np.hstack([kp_c @ E.T, kd_c @ E.T])
    joints = tuple(names[3:])
    u_units = _joint_units(model)
    x_base, x_rate = (*q_units, *q_units), (0,) * n + (1,) * n
    x_units = tuple(_unit(b, "1", k) for b, k in zip(x_base, x_rate, strict=True))

    def a_unit(i: int, j: int) -> str:  # x'_i / x_j
        return _unit(x_base[i], x_base[j], x_rate[i] + 1 - x_rate[j])

    units = {
        **stored_units,
        "Kp_controller": _grid(ng, ng, lambda i, j: _unit(u_units[i], q_units[3 + j])),
        "Kd_controller": _grid(ng, ng, lambda i, j: _unit(u_units[i], q_units[3 + j], -1)),
        "A": _grid(2 * n, 2 * n, a_unit),
        "A_open": _grid(2 * n, 2 * n, a_unit),
        "B": _grid(2 * n, ng, lambda i, j: _unit(x_base[i], u_units[j], x_rate[i] + 1)),
        "K": _grid(ng, 2 * n, lambda i, j: _unit(u_units[i], x_base[j], -x_rate[j])),
    }
    return LinearSystem(
        design=str(design_id), M=M, Kp=Kp, Kd=Kd, Kp_controller=kp_c, Kd_controller=kd_c,
        A=A, A_open=A + B @ K, B=B, K=K, coordinate_names=names,
        state_names=(*names, *(f"{x}_dot" for x in names)), input_names=joints,
        coordinate_units=q_units, state_units=x_units, input_units=u_units, units=units,
        eigenvalues=eigenvalues, decay_rate=decay_rate,
    )  # fmt: skip


def _joint_units(model) -> tuple[str, ...]:
    """Units of the joint torques or forces: ``N*m`` per revolute, ``N`` per prismatic joint."""
    return tuple("N*m" if j.kind == "revolute" else "N" for j in model.topology.joints)


DESCRIPTION = (
    "Linearised grasp dynamics of design {design} of {source}, exported by codesign {version}. "
    "Second order: M q'' + Kd q' + Kp q = 0 (closed loop; M is the mass matrix, D in the "
    "results file and here). First order: x = [q; q_dot], x' = A x (closed loop), "
    "x' = A_open x + B u (u: the joint torques or forces), PD controller u = -K x, "
    "A = A_open - B K. Units: <matrix>_units (entry i, j maps column j to row i), "
    "state_units, input_units; SI."
)
"""The ``description`` string stored in an exported file."""


def _arrays(system: LinearSystem, source: str, mat: bool) -> dict:
    import codesign

    def text(values, shape=None) -> np.ndarray:  # a cell array in a .mat file
        out = np.array(values, dtype=object if mat else str)
        return out.reshape(shape) if shape is not None else out

    data: dict = {}
    for name in LinearSystem.MATRICES:
        data[name] = np.asarray(getattr(system, name), dtype=float)
        data[f"{name}_units"] = text(system.units[name].tolist(), data[name].shape)
    data["D"], data["D_units"] = data["M"], data["M_units"]
    for name in ("coordinate_names", "state_names", "input_names", "coordinate_units",
                 "state_units", "input_units"):  # fmt: skip
        values = getattr(system, name)
        data[name] = text(list(values), (len(values),))
    data["eigenvalues"] = np.asarray(system.eigenvalues, dtype=complex)
    data["decay_rate"] = np.float64(system.decay_rate)
    data["design"] = system.design
    data["description"] = DESCRIPTION.format(design=system.design, source=source,
                                             version=codesign.__version__)  # fmt: skip
    return data


def export_linear(path, design_id: str, out, *, trust: bool | None = None) -> Path:
    """Write a design's :func:`linear_system` as ``.npz`` or ``.mat``.

    Every matrix of :attr:`LinearSystem.MATRICES` under its name (``D`` too: the
    same mass matrix as ``M``), each with ``<name>_units``; ``coordinate_names``,
    ``state_names``, ``input_names`` and their units; ``eigenvalues``,
    ``decay_rate``, ``design`` and a ``description`` of the conventions. Names and
    units are string arrays in ``.npz`` (``np.load`` without pickle) and cell
    arrays in ``.mat`` (:func:`scipy.io.savemat`, MATLAB v5).

    Parameters
    ----------
    path : str or Path
        The results file.
    design_id : str
        The design.
    out : str or Path
        The file to write; its suffix (``.npz`` or ``.mat``) chooses the format.
    trust : bool, optional
        See :func:`linear_system`.

    Returns
    -------
    Path
        The file written.

    Raises
    ------
    codesign.errors.ArgumentError
        ``out`` has another suffix.
    """
    out = Path(out)
    suffix = out.suffix.lower()
    if suffix not in LINEAR_FORMATS:
        raise ArgumentError(f"--linear {str(out)!r}: the file must end in .npz (numpy, "
                            "python-control) or .mat (MATLAB)")  # fmt: skip
    system = linear_system(path, design_id, trust=trust)
    data = _arrays(system, Path(path).name, mat=suffix == ".mat")
    out.parent.mkdir(parents=True, exist_ok=True)
    if suffix == ".npz":
        with out.open("wb") as fh:
            np.savez(fh, **data)
    else:
        from scipy.io import savemat

        savemat(out, data, oned_as="column")
    return out
