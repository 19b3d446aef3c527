"""The stability record: the criterion's quantities and the exact decay rate of a system
(private; re-exported by :mod:`codesign.stability`).

Declared once here and composed by every record that carries them: the solution
record (:class:`codesign.nlp.Verification`), a stored design
(:class:`codesign.results.DesignView`) and the gain maps
(:class:`codesign.maps.GainMap`, :class:`codesign.maps.GainSweep` and the stored
:class:`codesign.results.MapView`, with arrays of the grid shape).

Import convention::

    import codesign as cds
    from codesign.stability import StabilityRecord, criterion, decay_rate

    rec = StabilityRecord.of(criterion(D, Kp, Kd), decay_rate(D, Kp, Kd))
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["StabilityRecord"]


def _quantity(units: str, kind: str = "float") -> dict[str, str]:
    """The metadata of a field of :class:`StabilityRecord`."""
    return {"units": units, "kind": kind}


@dataclass(frozen=True, eq=False)
class StabilityRecord:
    """The criterion's quantities, its verdict and the exact decay rate of a system.

    Each field is a float (``certified`` a bool) for one system, or an array of
    a batch's shape (e.g. a gain map's grid). The units of each field are its
    ``metadata["units"]`` (``dataclasses.fields``; ``"1"`` for dimensionless),
    the form the results file records; their order is that of a stored map's
    arrays.

    Attributes
    ----------
    margin : float or numpy.ndarray
        The criterion margin ``1 − (γ² + βγδ)/(αβ²)`` [-] (``-inf`` where
        ``α ≤ 0`` or ``β ≤ 0``; NaN where nothing was evaluated).
    certified : bool or numpy.ndarray of bool
        The criterion certifies the system soundly in float64
        (:attr:`Criterion.certified`). A record that stands for a solve can
        narrow it to solutions (e.g. a stored design: a verdict only of a
        success).
    decay_rate : float or numpy.ndarray
        The exact ``σ = −max Re λ(A)`` [1/s] from the eigenvalues of the
        state matrix.
    alpha, beta, gamma, delta : float or numpy.ndarray
        The criterion's quantities [1/s², 1/s, 1/s², 1/s], as
        :class:`Criterion` defines them.
    """

    margin: Any = field(metadata=_quantity("1"))
    certified: Any = field(metadata=_quantity("1", "bool"))
    decay_rate: Any = field(metadata=_quantity("1/s"))
    alpha: Any = field(metadata=_quantity("1/s^2"))
    beta: Any = field(metadata=_quantity("1/s"))
    gamma: Any = field(metadata=_quantity("1/s^2"))
    delta: Any = field(metadata=_quantity("1/s"))

    @classmethod
    def of(cls, criterion: Any, decay_rate: Any) -> StabilityRecord:
        """The record of a :class:`Criterion` (one system or a batch) and its decay rate [1/s].

        One system gives Python floats and a bool; a batch gives arrays of the
        broadcast shape (float, ``certified`` bool).
        """
        names = [f.name for f in cls.fields() if f.name != "decay_rate"]
        values = {name: getattr(criterion, name) for name in names}
        values["decay_rate"] = decay_rate
        return cls.from_values(values)

    @classmethod
    def from_values(cls, values: Any) -> StabilityRecord:
        """The record of the mapping ``values`` (name → value; more keys are ignored).

        Scalars become a float or bool, arrays float or bool arrays.

        Raises
        ------
        KeyError
            A field is missing from ``values``.
        """
        out = {}
        for f in cls.fields():
            value = values[f.name]
            dtype = bool if f.metadata["kind"] == "bool" else float
            if np.ndim(value) == 0:
                out[f.name] = dtype(np.asarray(value).item())
            else:
                out[f.name] = np.asarray(value, dtype=dtype)
        return cls(**out)

    @classmethod
    def nan(cls) -> StabilityRecord:
        """The record of a check that could not be evaluated: NaN quantities, not certified."""
        return cls(**{f.name: False if f.metadata["kind"] == "bool" else math.nan
                      for f in cls.fields()})  # fmt: skip

    @classmethod
    def fields(cls) -> tuple[dataclasses.Field, ...]:
        """The fields, in their order (their ``metadata`` holds ``units`` and ``kind``)."""
        return dataclasses.fields(cls)

    @classmethod
    def units(cls) -> dict[str, str]:
        """Units of each field (``"1"`` for dimensionless), by name."""
        return {f.name: f.metadata["units"] for f in cls.fields()}

    def asdict(self) -> dict[str, Any]:
        """The fields by name (the values themselves, not copies)."""
        return {f.name: getattr(self, f.name) for f in self.fields()}
