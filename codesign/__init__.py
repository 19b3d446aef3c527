"""codesign: co-design of planar grippers and their PD grasp controllers.

Import convention::

    import codesign as cds
"""

from __future__ import annotations

SUBPACKAGES = (
    "app",
    "cli",
    "contact",
    "errors",
    "forces",
    "kinematics",
    "maps",
    "model",
    "nlp",
    "objects",
    "parallel",
    "planning",
    "plots",
    "results",
    "scenario",
    "stability",
    "study",
    "synthesis",
)
"""The modules ``import codesign as cds`` reaches as ``cds.<name>`` (imported on first use)."""

__all__ = ["SUBPACKAGES", "__version__"]


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("codesign")
    except PackageNotFoundError:  # running from a source tree that is not installed
        return "0.0.0+unknown"


def __getattr__(name: str):
    """Import a subpackage on first use (PEP 562): ``cds.results.open``, ``cds.nlp.build_nlp``.

    ``__version__`` is looked up on first use too (importlib.metadata takes a
    tenth of a second, which the command line spends before its signal handlers).
    """
    if name == "__version__":
        globals()[name] = _version()
        return globals()[name]
    if name in SUBPACKAGES:
        import importlib

        module = importlib.import_module(f"{__name__}.{name}")
        globals()[name] = module
        return module
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *SUBPACKAGES])
