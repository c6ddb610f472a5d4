"""Time-series files of runs: CSV (one run), Parquet and pandas (tidy, many runs).

Column names carry their unit (``theta_deg``, ``q_deg_s``, ``t_s``); :data:`UNITS` is the one
table of channel units. A tidy table has one row per sample of each run, with its tags
(controller, and case/plant where a study has them) and run index as columns.
"""

from __future__ import annotations

import csv
import re
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..files import atomic_path

if TYPE_CHECKING:  # pragma: no cover
    from ..sim.loop import RunResult

__all__ = ["TIMESERIES_FORMATS", "UNITS", "column_name", "tagged", "to_pandas", "write_csv",
           "write_parquet", "write_timeseries"]

#: Channel → (unit, description). Channels whose name lacks a unit get it as a suffix
#: (``theta`` → ``theta_deg``); names that end in their unit already are kept.
UNITS: dict[str, tuple[str, str]] = {
    "command": ("deg", "pitch command x1c relative to the operating point"),
    "theta": ("deg", "pitch angle x1 = ϑ − ϑ_op"),
    "error": ("deg", "tracking error e1 = x1c − x1"),
    "q": ("deg_s", "pitch rate x2"),
    "alpha": ("deg", "angle of attack (absolute)"),
    "u_cmd": ("deg", "elevator command u = δ − δ_op"),
    "u_applied": ("deg", "elevator deviation that acted over the last sample"),
    "z1": ("deg", "LESO estimate of x1"),
    "z2": ("deg_s", "LESO estimate of x2"),
    "z3": ("deg_s2", "LESO estimate of the total disturbance f"),
    "z4": ("deg_s3", "LESO estimate of df/dt (fourth-order observer)"),
    "rho": ("deg", "prescribed performance function ρ(t), eq. 14"),
    "lambda": ("1", "normalised error λ = e/ρ, eq. 13"),
    "f_true": ("deg_s2", "true total disturbance f of eq. (4)"),
    "theta_measured": ("deg", "sensor output seen by the controller"),
    "elevator_deg": ("deg", "absolute elevator deflection"),
    "speed_mps": ("m_s", "true airspeed"),
    "altitude_m": ("m", "altitude above sea level"),
    "mach": ("1", "Mach number"),
    "gamma_deg": ("deg", "flight-path angle"),
    "phi_deg": ("deg", "roll angle"),
    "psi_deg": ("deg", "heading"),
    "theta_abs_deg": ("deg", "absolute pitch angle ϑ"),
}


def column_name(channel: str) -> str:
    """``theta`` → ``theta_deg``; a name ending in its unit, or without one, is kept."""
    unit = UNITS.get(channel, ("", ""))[0]
    if unit in ("", "1") or channel.endswith(f"_{unit}") or channel.endswith("_mps"):
        return channel
    return f"{channel}_{unit}"


Tagged = list[tuple[dict[str, str | int], "RunResult"]]


def slug(text: str) -> str:
    """``text`` as a safe file-name part."""
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", text).strip("_.") or "run"


def tagged(results) -> Tagged:
    """``{label: RunResult}`` → ``[({"controller": label}, result)]``; a list passes through."""
    if isinstance(results, Mapping):
        return [({"controller": label}, r) for label, r in results.items()]
    return list(results)


def write_csv(result: RunResult, path: str | Path, run: int = 0) -> None:
    """One row per sample: ``t_s`` and every recorded channel of run ``run``, columns named
    with their units (atomic)."""
    result.require_channels()
    names = list(result.channels)
    cols = [result.t[: result.n_done]] + [result.channel(n, run) for n in names]
    with atomic_path(path) as tmp, open(tmp, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["t_s", *(column_name(n) for n in names)])
        w.writerows(np.column_stack(cols).tolist())


def _columns(results, run: int | None) -> dict[str, Any]:
    """Tidy columns: the tags (controller, case, plant, ...), run, t_s, then each channel; a
    ``run`` tag (an int) replaces the run's index in its batch."""
    items = tagged(results)
    for _, r in items:
        r.require_channels()
    tags: list[str] = []
    names: list[str] = []
    for t, r in items:
        tags += [k for k in t if k not in tags and k != "run"]
        names += [n for n in r.channels if n not in names]
    cols: dict[str, list] = {k: [] for k in tags} | {"run": [], "t_s": []}
    data: dict[str, list] = {column_name(n): [] for n in names}
    for t, r in items:
        n = r.n_done
        n_runs = next(iter(r.channels.values())).shape[1] if r.channels else 1
        for j in range(n_runs) if run is None else [run]:
            for k in tags:
                cols[k].append(np.full(n, t.get(k, ""), dtype=object))
            cols["run"].append(np.full(n, t.get("run", j), dtype=np.int64))
            cols["t_s"].append(r.t[:n])
            for ch in names:
                data[column_name(ch)].append(r.channels[ch][:n, j] if ch in r.channels
                                             else np.full(n, np.nan))
    out = {k: np.concatenate(v) if v else np.array([]) for k, v in {**cols, **data}.items()}
    return out


def write_parquet(results, path: str | Path, metadata: Mapping[str, str] | None = None) -> None:
    """One tidy Parquet table of ``results`` (``{label: RunResult}`` or ``[(tags,
    RunResult)]``), each column's unit and meaning in its field metadata (atomic)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    cols = _columns(results, None)
    fields = []
    for name, values in cols.items():
        channel = next((c for c in UNITS if column_name(c) == name), None)
        meta = {"unit": UNITS[channel][0], "description": UNITS[channel][1]} if channel else {}
        if name == "t_s":
            meta = {"unit": "s", "description": "sample time t_k = k·h"}
        typ = pa.from_numpy_dtype(values.dtype) if values.dtype != object else pa.string()
        fields.append(pa.field(name, typ, metadata=meta or None))
    # a channel a run does not have (ρ, λ of LADRC) is null, not NaN
    table = pa.table({k: pa.array(v, type=f.type, from_pandas=True)
                      for (k, v), f in zip(cols.items(), fields, strict=True)},
                     schema=pa.schema(fields, metadata=dict(metadata or {})))
    with atomic_path(path) as tmp:
        pq.write_table(table, tmp)


def to_pandas(results, run: int | None = None):
    """A tidy :class:`pandas.DataFrame` of ``results`` (needs pandas)."""
    try:
        import pandas as pd
    except ImportError as err:  # pragma: no cover - optional dependency
        raise ImportError("to_pandas() needs pandas (pip install pandas)") from err
    df = pd.DataFrame(_columns(results, run))
    for col in df.columns:
        if df[col].dtype == object:
            df[col] = df[col].astype("category")
    return df


#: What ``write_timeseries`` can write.
TIMESERIES_FORMATS = ("parquet", "csv", "both", "off")


def write_timeseries(results, out: Path, fmt: str = "parquet", *,
                     stem: str = "timeseries") -> list[Path]:
    """The time series of ``results`` ({label: RunResult} or [(tags, RunResult)]) as one tidy
    ``<stem>.parquet`` and/or one CSV per run (``fmt`` in :data:`TIMESERIES_FORMATS`); returns
    the paths written."""
    written: list[Path] = []
    items = tagged(results)
    if fmt in ("parquet", "both"):
        written.append(Path(out) / f"{stem}.parquet")
        write_parquet(items, written[-1])
    if fmt in ("csv", "both"):
        for tags, r in items:
            label = "_".join(str(v) for v in tags.values()).replace(" ", "_")
            written.append(Path(out) / f"{stem}_{slug(label)}.csv")
            r.write_csv(written[-1])
    return written
