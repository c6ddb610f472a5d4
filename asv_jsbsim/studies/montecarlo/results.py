"""The results file of a study, ``results.jsonl``: a header line, then one JSON line per
(run, controller), appended and fsync'd as runs finish, so an interrupted study resumes."""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path

from ... import __version__
from ...errors import StudyError
from ...files import atomic_path, note_written
from ...plants.vehicle import aircraft_record
from ...provenance import provenance
from ...scenario.load import scenario_sha256
from ...scenario.schema import Scenario
from .execute import Row

__all__ = ["FORMAT", "RESULTS_FILE", "ResultsLog", "check_header", "make_header", "read_results",
           "rewrite_header", "scenario_digest"]

RESULTS_FILE = "results.jsonl"
FORMAT = "asv-jsbsim-montecarlo/1"


def scenario_digest(sc: Scenario) -> str:
    """SHA-256 of the scenario's content without ``monte_carlo.runs``/``seed`` (flags override)."""
    return scenario_sha256(sc, without={"monte_carlo": ("runs", "seed")})


def make_header(sc: Scenario, plant: str, seed: int, runs: int,
                controllers: Sequence[str]) -> dict:
    return {"format": FORMAT, "scenario": sc.name, "scenario_sha256": scenario_digest(sc),
            "aircraft_sha256": aircraft_record(sc.plant.aircraft)["sha256"],
            "seed": seed, "plant": plant, "runs": runs, "controllers": list(controllers),
            "version": __version__, "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
            "provenance": provenance(scenario_sha256=scenario_sha256(sc), seed=seed)}


def read_results(path: Path) -> tuple[dict | None, list[Row], int]:
    """(header, rows, bytes of complete lines) of a results file.

    A last line without its newline (the process was killed while writing it) is ignored;
    any other unreadable line is an error.
    """
    if path.is_dir():
        raise StudyError(f"{path} is a folder, not a results file")
    try:
        data = path.read_bytes()
    except OSError as err:
        raise StudyError(f"cannot read {path}: {err.strerror or err}") from None
    header, rows, good, pos = None, [], 0, 0
    lines = data.split(b"\n")
    for no, raw in enumerate(lines[:-1], start=1):  # lines[-1] is '' or a torn line
        pos += len(raw) + 1
        if not raw.strip():
            good = pos
            continue
        try:
            obj = json.loads(raw)
        except ValueError:
            raise StudyError(f"{path}:{no}: not a JSON line; the file is damaged") from None
        if no == 1 and isinstance(obj, dict) and "header" in obj:
            header = obj["header"]
            if not isinstance(header, dict):
                raise StudyError(f"{path}:1: the header is not a table")
        else:
            why = _row_problem(obj)
            if why:
                raise StudyError(f"{path}:{no}: not a Monte Carlo result row ({why})")
            rows.append(obj)
        good = pos
    if rows and header is None:
        raise StudyError(f"{path}: no header line; not written by asv-jsbsim montecarlo")
    return header, rows, good


def _row_problem(obj) -> str | None:
    """Why a parsed line is not a result row, or None."""
    if not isinstance(obj, dict):
        return "not a table"
    missing = {"run", "controller", "status", "metrics"} - set(obj)
    if missing:
        return f"missing {', '.join(sorted(missing))}"
    if not isinstance(obj["run"], int) or isinstance(obj["run"], bool) or obj["run"] < 0:
        return "run is not a non-negative integer"
    if not isinstance(obj["controller"], str) or not isinstance(obj["status"], str):
        return "controller and status must be strings"
    m = obj["metrics"]
    if m is not None and not (isinstance(m, dict) and all(
            v is None or (isinstance(v, int | float) and not isinstance(v, bool))
            or isinstance(v, bool) for v in m.values())):
        return "metrics must be a table of numbers or null"
    if obj["status"] == "ok" and m is None:
        return "a run that ended ok must have its metrics"
    return None


def check_header(header: dict, expected: dict, path: Path) -> None:
    """Refuse to resume ``path`` for another scenario, seed, plant or aircraft data (a file
    written before the aircraft was recorded is not checked for it)."""
    keys = ["format", "scenario", "scenario_sha256", "seed", "plant"]
    bad = [f"{k}: file has {header.get(k)!r}, this study {expected[k]!r}"
           for k in keys if header.get(k) != expected[k]]
    if "aircraft_sha256" in header and header["aircraft_sha256"] != expected["aircraft_sha256"]:
        bad.append("aircraft: its files differ from the ones the file's runs flew (another "
                   "--aircraft-root or $ASV_JSBSIM_ROOT, or edited data)")
    if bad:
        raise StudyError(f"cannot resume {path}: it belongs to another study ("
                         + "; ".join(bad) + "); use --overwrite or another --out")


def rewrite_header(path: Path, header: dict, keep_bytes: int) -> int:
    """Replace the header line of ``path`` (its first ``keep_bytes`` bytes kept: complete
    lines), atomically; returns the new length of the complete lines."""
    with open(path, "rb") as fh:
        body = fh.read(keep_bytes)
    rows = body.split(b"\n", 1)[1] if b"\n" in body else b""
    head = (json.dumps({"header": header}, allow_nan=False) + "\n").encode()
    with atomic_path(path) as tmp:
        tmp.write_bytes(head + rows)
    return len(head) + len(rows)


class ResultsLog:
    """Append-only results.jsonl: one JSON line per row, flushed and fsync'd per batch."""

    def __init__(self, path: Path, *, header: dict | None = None, keep_bytes: int = 0) -> None:
        self.path = path
        note_written(path)
        if header is not None:
            self.fh = open(path, "wb")  # noqa: SIM115 - closed by close()
            self._write({"header": header})
            self.sync()
        else:
            os.truncate(path, keep_bytes)  # drop a torn last line
            self.fh = open(path, "ab")  # noqa: SIM115

    def _write(self, obj: dict) -> None:
        self.fh.write((json.dumps(obj, allow_nan=False) + "\n").encode())
        self.fh.flush()

    def append(self, rows: Iterable[Row], on_row: Callable[[Row], None] | None = None) -> int:
        n = 0
        try:
            for r in rows:
                self._write(r)
                n += 1
                if on_row is not None:
                    on_row(r)
        finally:
            self.sync()
        return n

    def sync(self) -> None:
        self.fh.flush()
        os.fsync(self.fh.fileno())

    def close(self) -> None:
        self.fh.close()

