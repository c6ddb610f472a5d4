"""Result files: atomic writes and output folders that are never silently overwritten."""

from __future__ import annotations

import json
import math
import os
import tempfile
from contextlib import contextmanager
from pathlib import Path

#: Files whose presence marks a folder as holding earlier results.
RESULT_MARKERS = ("metrics.json", "reproduction.json", "summary.json", "validation.json",
                  "results.jsonl", "bench.json")


class OutputExistsError(Exception):
    """The output folder already holds results and overwriting was not asked for."""


def prepare_output_dir(path: str | Path, *, overwrite: bool = False, resume: bool = False) -> Path:
    """Create ``path``; refuse a folder with earlier results unless ``overwrite``/``resume``."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise OutputExistsError(f"output path {p} exists and is not a folder")
    found = [m for m in RESULT_MARKERS if (p / m).exists()]
    if found and not (overwrite or resume):
        raise OutputExistsError(
            f"output folder {p} already holds results ({', '.join(found)}); "
            "pass --overwrite to replace them or choose another --out")
    p.mkdir(parents=True, exist_ok=True)
    return p


@contextmanager
def atomic_path(path: str | Path):
    """Yield a temporary path beside ``path``; rename it onto ``path`` only on success."""
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=target.suffix or ".tmp",
                               dir=target.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, 0o644)  # mkstemp makes 0600; results are meant to be shared
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_text(path: str | Path, text: str) -> None:
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")


def _check_finite(obj, where: str = "$") -> None:
    if isinstance(obj, float) and not math.isfinite(obj):
        raise ValueError(f"refusing to write a non-finite number at {where}")
    if isinstance(obj, dict):
        for k, v in obj.items():
            _check_finite(v, f"{where}.{k}")
    elif isinstance(obj, list | tuple):
        for i, v in enumerate(obj):
            _check_finite(v, f"{where}[{i}]")


def write_json(path: str | Path, data) -> None:
    """Write JSON atomically; NaN/inf are refused (use null with an explicit status instead)."""
    _check_finite(data)
    write_text(path, json.dumps(data, indent=2, allow_nan=False) + "\n")
