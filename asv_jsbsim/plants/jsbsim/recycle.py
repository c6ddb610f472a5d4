"""Recycling JSBSim FDMs: a released FDM is reset to its freshly loaded state and handed to
the next plant of the same aircraft instead of loading the aircraft again (a Monte Carlo run
saves ~5 ms). Used by :class:`~.plant.JSBSimPlant`."""

from __future__ import annotations

import sys
import threading
from pathlib import Path

import jsbsim

from ...resources import jsbsim_root
from ..vehicle import aircraft_dir, file_versions
from .fdm import create_fdm

__all__ = ["acquire_fdm", "fdm_key", "release_fdm"]

#: key → the released FDMs (each with its property nodes, once resolved)
_POOL: dict[tuple, list[tuple[jsbsim.FGFDMExec, list | None]]] = {}
#: key → (names, values) of the writable properties of a freshly loaded FDM
_FRESH: dict[tuple, tuple[list[str], list[float]]] = {}
_POOL_SIZE = 2  # per key: a study needs one per process
_POOL_KEYS = 4  # aircraft/dt/planet combinations kept (the least recently released go first)
_LOCK = threading.RLock()  # re-entrant: a plant's finalizer may release inside an acquire


def _pop_counted(pool: list) -> tuple:
    """The last entry of ``pool`` and how many references its object has here."""
    obj, nodes = pool.pop()
    return obj, nodes, sys.getrefcount(obj)


#: the count :func:`_pop_counted` sees for an object referenced by nothing else (depends on the
#: interpreter's handling of locals, so measured rather than assumed)
_UNSHARED = _pop_counted([(object(), None)])[2]


def _always_written(name: str) -> bool:
    """Writing a random seed reseeds the generator even with the same value."""
    return name.endswith("randomseed")


def fdm_key(dt: float, *, root: Path | None = None, flat_earth: bool = False,
            name: str = "asv") -> tuple:
    """What a recycled FDM must share with a new one: the aircraft's XML files (paths, sizes
    and modification times, also those of the root's engine/ and systems/), dt and the planet."""
    root = Path(root) if root is not None else jsbsim_root()
    shared = tuple(file_versions(root / d) for d in ("engine", "systems") if (root / d).is_dir())
    return (str(root), name, float(dt), bool(flat_earth),
            file_versions(aircraft_dir(name, root), recursive=True), shared)


def acquire_fdm(dt: float = 1e-3, *, root: Path | None = None, flat_earth: bool = False,
                name: str = "asv") -> tuple[jsbsim.FGFDMExec, tuple]:
    """:func:`create_fdm`, or an FDM released with the same :func:`fdm_key` and held by
    nobody else, brought back to the state of a fresh load: ``reset_to_initial_conditions``
    (JSBSim's models, integrator choices and the systems' declared properties) and then every
    writable property that still differs from its value after loading (for the shipped
    aircraft none does that matters: insurance for other aircraft). Flights on it are
    bit-identical to flights on a new load (tested); a Monte Carlo run saves the load, ~5 ms.
    Properties created after the load and write-only ones are not restored.
    Returns (fdm, token); give both to :func:`release_fdm` when done with the FDM."""
    key = fdm_key(dt, root=root, flat_earth=flat_earth, name=name)
    with _LOCK:
        pool, fresh, found = _POOL.get(key, []), _FRESH.get(key), None
        while pool and fresh and found is None:
            fdm, nodes, refs = _pop_counted(pool)
            if refs <= _UNSHARED:  # more: held elsewhere
                found = fdm, nodes
            del fdm
    if found is not None:
        fdm, nodes = found
        names, values = fresh
        fdm.reset_to_initial_conditions(0)
        if nodes is None:
            pm = fdm.get_property_manager()
            nodes = [pm.get_node(n) for n in names]
        for n, node, value in zip(names, nodes, values, strict=True):
            if node.get_double_value() != value or _always_written(n):
                node.set_double_value(value)
        return fdm, (key, nodes)
    fdm = create_fdm(dt, root=root, flat_earth=flat_earth, name=name)
    with _LOCK:
        if key not in _FRESH:
            names = [c[:-5] for c in fdm.get_property_catalog() if c.endswith(" (RW)")]
            _FRESH[key] = (names, [fdm[n] for n in names])
    return fdm, (key, None)


def release_fdm(fdm: jsbsim.FGFDMExec, token: tuple) -> None:
    """Offer ``fdm`` (from :func:`acquire_fdm`, with its ``token``) for recycling; its holder
    must not use it, nor property nodes taken from it, afterwards."""
    key, nodes = token
    with _LOCK:
        pool = _POOL.pop(key, [])
        _POOL[key] = pool  # the most recently released last
        if len(pool) < _POOL_SIZE:
            pool.append((fdm, nodes))
        while len(_POOL) > _POOL_KEYS:
            old = next(iter(_POOL))
            del _POOL[old]
            _FRESH.pop(old, None)
