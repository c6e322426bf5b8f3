"""The optional dependencies of smoothstack, by extra, and the one error for a missing one.

``import smoothstack`` and the library (``Stack``, ``Robot``, the tasks, the solvers,
``TorqueController``) need numpy and Pinocchio only. The application needs the ``app`` extra
(``pip install 'smoothstack[app]'``): pyyaml for scenario files, matplotlib for the report's
figures, jinja2 for its HTML page, meshcat for its 3D replay, tqdm for the command line's
progress bars, MuJoCo for torque scenarios.
``smoothstack.physics`` (the MuJoCo plant) alone needs the ``physics`` extra. The
application's modules import these packages through :func:`require`, so that a missing one is
a :class:`MissingExtraError` naming the extra instead of a bare ``ModuleNotFoundError``.
"""

from __future__ import annotations

import importlib
import importlib.util
import sys
from collections.abc import Iterable
from types import ModuleType

from .exceptions import MissingExtraError

__all__ = ["EXTRAS", "APP_MODULES", "install_command", "require", "check_installed"]

#: import name -> (the package to install, the extra that installs it).
EXTRAS = {
    "yaml": ("pyyaml", "app"),
    "matplotlib": ("matplotlib", "app"),
    "meshcat": ("meshcat", "app"),
    "jinja2": ("jinja2", "app"),
    "markupsafe": ("jinja2", "app"),  # (jinja2's own dependency)
    "tqdm": ("tqdm", "app"),
    "mujoco": ("mujoco", "physics"),
}

#: What every command of the command line may need (MuJoCo only for torque scenarios: it is
#: required when the simulator is built).
APP_MODULES = ("yaml", "matplotlib", "jinja2", "meshcat", "tqdm")


def install_command(extra: str) -> str:
    """The command that installs an extra, e.g. ``pip install 'smoothstack[app]'``."""
    return f"pip install 'smoothstack[{extra}]'"


def _missing(feature: str, modules: Iterable[str]) -> MissingExtraError:
    modules = list(modules)
    packages = [EXTRAS[m][0] for m in modules]
    extras = sorted({EXTRAS[m][1] for m in modules})
    names = " and ".join([", ".join(packages[:-1]), packages[-1]] if packages[:-1] else packages)
    verb = "is" if len(packages) == 1 else "are"
    commands = " and ".join(install_command(e) for e in extras)
    also = " (or the app extra, which includes it)" if extras == ["physics"] else ""
    return MissingExtraError(
        f"{feature} needs {names}, which {verb} not installed: {commands}{also}"
    )


def require(module: str, feature: str) -> ModuleType:
    """Import an optional dependency of smoothstack.

    Args:
        module: Its import name, a key of :data:`EXTRAS` or a submodule of one
            (``"matplotlib.pyplot"``).
        feature: What needs it, as the start of the message (``"reading a scenario file"``).

    Returns:
        The module.

    Raises:
        MissingExtraError: The package is not installed (the message names the extra).
    """
    top = module.partition(".")[0]
    if top not in EXTRAS:
        raise ValueError(f"{module!r} is not an optional dependency of smoothstack")
    try:
        return importlib.import_module(module)
    except ModuleNotFoundError as exc:
        # Only the package itself missing; a dependency of it missing is a broken install,
        # and its own error says which.
        if (exc.name or "").partition(".")[0] != top:
            raise
        raise _missing(feature, [top]) from exc


def check_installed(feature: str, modules: Iterable[str] = APP_MODULES) -> None:
    """Check, without importing them, that optional dependencies are installed.

    Raises:
        MissingExtraError: Some are not; the message names all of them and the extra.
    """
    absent = [m for m in modules if not _installed(m)]
    if absent:
        raise _missing(feature, absent)


def _installed(module: str) -> bool:
    if module in sys.modules:  # None there: an import that is blocked
        return sys.modules[module] is not None
    return importlib.util.find_spec(module) is not None
