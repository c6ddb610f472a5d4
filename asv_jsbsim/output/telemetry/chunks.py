"""Which samples go into a recording (min/max buckets, no repeated values) and the Rerun chunks
that carry them, built straight from NumPy arrays."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pyarrow as pa
import rerun as rr
from rerun.chunk import Chunk

from .layout import TIMELINE

__all__ = ["NsTime", "keep_indices", "scalar_chunk", "static_style_chunks"]

_SCALARS = rr.Scalars.descriptor_scalars()


def keep_indices(values: np.ndarray, step: int) -> np.ndarray:
    """Sorted indices of the samples to log, for ``values`` of shape (n,) or (n, K).

    ``step`` ≤ 1 keeps every sample. Otherwise, in every bucket of ``step`` samples (buckets
    start at index 0), the samples holding the minimum and the maximum of each of the K series
    are kept, so peaks, edges and sample-to-sample chatter stay visible at any zoom at which a
    bucket is narrower than a pixel. Then a kept sample whose values (in float32) equal both
    kept neighbours is dropped: a constant stretch costs two samples. The first and last
    samples are always kept.
    """
    n = values.shape[0]
    if step <= 1 or n <= 2:
        return np.arange(n)
    v = values.reshape(n, -1)
    nb = -(-n // step)
    if nb * step > n:  # pad the last bucket with its last row (never selected before it)
        v = np.concatenate([v, np.repeat(v[-1:], nb * step - n, axis=0)])
    blocks = v.reshape(nb, step, -1)
    with np.errstate(invalid="ignore"):
        lo, hi = blocks.argmin(axis=1), blocks.argmax(axis=1)
    base = (np.arange(nb) * step)[:, None]
    idx = np.unique(np.concatenate([lo + base, hi + base, [[0], [n - 1]]], axis=None))
    idx = idx[idx < n]
    if idx.size > 2:
        f = values.reshape(n, -1)[idx].astype(np.float32)
        same = np.all(f[1:-1] == f[:-2], axis=1) & np.all(f[1:-1] == f[2:], axis=1)
        idx = idx[np.concatenate([[True], ~same, [True]])]
    return idx


class NsTime:
    """A ``sim_time`` index column from integer nanoseconds (``rr.TimeColumn``'s protocol)."""

    __slots__ = ("_a",)

    def __init__(self, t_ns: np.ndarray) -> None:
        self._a = pa.array(t_ns, type=pa.duration("ns"))

    def timeline_name(self) -> str:
        return TIMELINE

    def as_arrow_array(self) -> pa.Array:
        return self._a


class _Scalars:
    """A ``Scalars:scalars`` column of K values per row (``rr.ComponentColumn``'s protocol)."""

    __slots__ = ("_a",)

    def __init__(self, values: np.ndarray) -> None:
        flat = np.ascontiguousarray(values, dtype=np.float64).reshape(-1)
        k = 1 if values.ndim == 1 else values.shape[1]
        offsets = pa.array(np.arange(0, flat.size + 1, k, dtype=np.int32))
        self._a = pa.ListArray.from_arrays(offsets, pa.array(flat))

    def component_descriptor(self):
        return _SCALARS

    def as_arrow_array(self) -> pa.Array:
        return self._a


def scalar_chunk(path: str, t_ns: np.ndarray, values: np.ndarray) -> Chunk:
    """One entity's ``Scalars`` rows at ``t_ns`` (values (n,) or (n, K), sent as float64)."""
    return Chunk.from_columns(path, [NsTime(t_ns)], [_Scalars(values)])


def _meta(path: str, component: str, ctype: str) -> dict[bytes, bytes]:
    return {b"rerun:entity_path": path.encode(), b"rerun:kind": b"data",
            b"rerun:archetype": b"rerun.archetypes.SeriesLines",
            b"rerun:component": f"SeriesLines:{component}".encode(),
            b"rerun:component_type": ctype.encode()}


def _rgba(c: Sequence[int]) -> int:
    r, g, b, *a = c
    return (r << 24) | (g << 16) | (b << 8) | (a[0] if a else 255)


def _one_row(values: pa.Array) -> pa.ListArray:
    return pa.ListArray.from_arrays(pa.array([0, len(values)], pa.int32()), values)


def static_style_chunks(styles: Sequence[tuple[str, Sequence[str], Sequence[Sequence[int]],
                                                float, bool]]) -> list[Chunk]:
    """Static ``SeriesLines`` (names, colours, widths, step interpolation) of many entities,
    built as one record batch: ``styles`` holds (path, names, colours, width, step)."""
    fields, arrays = [], []
    for path, names, colours, width, step in styles:
        k = len(names)
        cols = [("names", "rerun.components.Name", pa.array(list(names), pa.utf8())),
                ("colors", "rerun.components.Color",
                 pa.array([_rgba(c) for c in colours], pa.uint32())),
                ("widths", "rerun.components.StrokeWidth", pa.array([width] * k, pa.float32()))]
        if step:
            cols.append(("interpolation_mode", "rerun.components.InterpolationMode",
                         pa.array([2], pa.uint8())))  # StepAfter
        for comp, ctype, arr in cols:
            fields.append(pa.field(f"{path}:SeriesLines:{comp}", pa.list_(arr.type),
                                   metadata=_meta(path, comp, ctype)))
            arrays.append(_one_row(arr))
    if not fields:
        return []
    return Chunk.from_record_batch(pa.RecordBatch.from_arrays(arrays, schema=pa.schema(fields)),
                                   index=None)
