"""Progress of long work on the terminal: one tqdm bar per stage, each counted once.

:class:`StageBars` is the ``progress(stage, done, total)`` callback of
:func:`codesign.app.run_study`: a bar per stage (``solve`` in (combination,
cell) pairs, ``refine``, ``simulate`` and ``maps``), each with its own total and
ETA, opened when its stage first reports and closed when the next one starts.
Nothing is drawn before a stage has a total, so no empty first frame appears.

Import convention::

    from codesign.app.progress import StageBars
    with StageBars("whole_arm_ellipse") as bars:
        outcome = run_study(study, progress=bars)
"""

from __future__ import annotations

import sys

__all__ = ["STAGE_UNITS", "StageBars"]

STAGE_UNITS = {"solve": "pair", "refine": "NLP", "simulate": "design", "maps": "map"}
"""The unit each stage counts."""


class StageBars:
    """``progress(stage, done, total)`` drawn as one tqdm bar per stage on ``file``.

    Parameters
    ----------
    name : str
        Prefix of each bar (e.g. the study's name).
    file : text stream, optional
        Default ``sys.stderr``.
    """

    def __init__(self, name: str, file=None):
        self.name = name
        self.file = sys.stderr if file is None else file
        self._stage: str | None = None
        self._bar = None

    def __call__(self, stage: str, done: int, total: int) -> None:
        from tqdm import tqdm

        if stage != self._stage:
            self.close()
            self._stage = stage
            self._bar = tqdm(total=total, initial=done, unit=STAGE_UNITS.get(stage, "step"),
                             desc=f"{self.name}: {stage}", file=self.file,
                             dynamic_ncols=True)  # fmt: skip
            return
        bar = self._bar
        bar.total = max(total, done)
        bar.update(done - bar.n)

    def close(self) -> None:
        """Close the current bar (at the end, or when a new stage starts)."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None

    def __enter__(self) -> StageBars:
        return self

    def __exit__(self, *exc) -> bool:
        self.close()
        return False
