"""Where the aircraft and the shipped scenarios are: inside the installed package, or in the
source tree; a user's own JSBSim root overrides the aircraft.

* :func:`jsbsim_root` — the JSBSim root folder, i.e. the folder that *contains* ``aircraft/``.
  Default: the package's own data (``asv_jsbsim/aircraft`` in an installed wheel, the
  repository's ``aircraft/`` in a source checkout). The environment variable
  ``ASV_JSBSIM_ROOT`` (read at every call, so ``--aircraft-root`` of the CLI can set it for
  worker processes too) names another root.
* :func:`scenario_dir` — the shipped scenario files and their JSON Schema.
* :func:`validation_dir` — the shipped tolerances of ``asv-jsbsim validate --check``.
"""

from __future__ import annotations

import contextlib
import functools
import importlib.resources
import os
from collections.abc import Iterator
from pathlib import Path

__all__ = ["ROOT_ENV", "default_jsbsim_root", "jsbsim_root", "scenario_dir", "shipped_aircraft",
           "source_tree", "validation_dir"]

#: Environment variable naming a JSBSim root (a folder containing ``aircraft/<name>/``).
ROOT_ENV = "ASV_JSBSIM_ROOT"


@functools.cache
def _package_dir() -> Path:  # fixed for the life of the process
    return Path(str(importlib.resources.files("asv_jsbsim")))


def source_tree() -> Path | None:
    """The repository checkout this package is imported from, or None (installed wheel)."""
    up = _package_dir().parent
    return up if (up / "pyproject.toml").is_file() and (up / "aircraft").is_dir() else None


def _data(name: str) -> Path:
    inside = _package_dir() / name  # a wheel installs aircraft/, scenarios/, validation/ here
    if inside.is_dir():
        return inside
    tree = source_tree()
    return (tree / name) if tree is not None else inside


def default_jsbsim_root() -> Path:
    """The shipped aircraft's root (the folder containing ``aircraft/asv``)."""
    return _data("aircraft").parent


def jsbsim_root() -> Path:
    """``$ASV_JSBSIM_ROOT`` if set, else :func:`default_jsbsim_root` (absolute)."""
    return _absolute(os.environ.get(ROOT_ENV, "").strip(), os.getcwd())


@contextlib.contextmanager
def shipped_aircraft() -> Iterator[Path]:
    """Within the block, :func:`jsbsim_root` is the shipped aircraft's root whatever
    ``$ASV_JSBSIM_ROOT`` says (restored after)."""
    saved = os.environ.pop(ROOT_ENV, None)
    try:
        yield jsbsim_root()
    finally:
        if saved is not None:
            os.environ[ROOT_ENV] = saved


@functools.lru_cache(maxsize=8)
def _absolute(env: str, cwd: str) -> Path:  # asked for several times per Monte Carlo run
    return Path(env).expanduser().resolve() if env else default_jsbsim_root().resolve()


def scenario_dir() -> Path:
    """Folder of the shipped scenarios (``*.toml``) and ``scenario.schema.json``."""
    return _data("scenarios")


def validation_dir() -> Path:
    """Folder of the shipped validation data (``tolerances.toml``)."""
    return _data("validation")
