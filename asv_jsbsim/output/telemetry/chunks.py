"""Which samples go into a recording (min/max buckets, no repeated values) and the Rerun chunks
that carry them, built straight from NumPy arrays."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import pyarrow as pa
import rerun as rr
from rerun.chunk import Chunk

from .layout import TIMELINE

__all__ = ["NsTime", "attitude_chunk", "keep_indices", "scalar_chunk", "static_chunks"]

_SCALARS = rr.Scalars.descriptor_scalars()


def keep_indices(values: np.ndarray, step: int, *, repeats: bool = True) -> np.ndarray:
    """Sorted indices of the samples to log, for ``values`` of shape (n,) or (n, K).

    ``step`` ≤ 1 keeps every sample. Otherwise, in every bucket of ``step`` samples (buckets
    start at index 0), the samples holding the minimum and the maximum of each of the K series
    are kept, so peaks, edges and sample-to-sample chatter stay visible at any zoom at which a
    bucket is narrower than a pixel. A constant series keeps its first and last samples. With
    ``repeats`` (a piecewise-constant series such as a command), a kept sample whose values
    (in float32) equal both kept neighbours is dropped too: a constant stretch costs two
    samples. The first and last samples are always kept.
    """
    n = values.shape[0]
    if step <= 1 or n <= 2:
        return np.arange(n)
    if values.min() == values.max():  # (False with a NaN: then decimated as usual)
        return np.array([0, n - 1])
    v = values.reshape(n, -1).T  # (K, n): buckets along the last axis
    nb = -(-n // step)
    if nb * step > n:  # pad the last bucket with its last value (never selected before it)
        v = np.concatenate([v, np.repeat(v[:, -1:], nb * step - n, axis=1)], axis=1)
    blocks = np.ascontiguousarray(v).reshape(-1, nb, step)
    with np.errstate(invalid="ignore"):
        lo, hi = blocks.argmin(axis=2), blocks.argmax(axis=2)  # (K, nb), first occurrences
    if lo.shape[0] == 1:  # per bucket in time order; the buckets are in order
        cand = np.column_stack([np.minimum(lo[0], hi[0]), np.maximum(lo[0], hi[0])])
    else:
        cand = np.sort(np.concatenate([lo, hi]).T, axis=1)
    idx = (cand + (np.arange(nb) * step)[:, None]).ravel()
    idx = idx[np.concatenate([[True], idx[1:] != idx[:-1]])]
    if idx[-1] != n - 1:  # (first occurrences: never in the padding)
        idx = np.concatenate([idx, [n - 1]])
    if repeats and idx.size > 2:
        f = values.reshape(n, -1)[idx].astype(np.float32)
        same = np.all((f[1:-1] == f[:-2]) & (f[1:-1] == f[2:]), axis=1)
        if same.any():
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


class _Quaternions:
    """A ``Transform3D:quaternion`` column, one xyzw quaternion per row (float32)."""

    __slots__ = ("_a",)
    _DESC = next(iter(rr.Transform3D.columns(quaternion=np.zeros((1, 4))))).component_descriptor()
    _TYPE = pa.list_(pa.field("item", pa.float32(), nullable=False), 4)

    def __init__(self, xyzw: np.ndarray) -> None:
        flat = pa.array(np.ascontiguousarray(xyzw, dtype=np.float32).reshape(-1))
        inner = pa.FixedSizeListArray.from_arrays(flat, type=self._TYPE)
        self._a = pa.ListArray.from_arrays(pa.array(np.arange(len(xyzw) + 1, dtype=np.int32)),
                                           inner)

    def component_descriptor(self):
        return self._DESC

    def as_arrow_array(self) -> pa.Array:
        return self._a


def attitude_chunk(path: str, t_ns: np.ndarray, xyzw: np.ndarray) -> Chunk:
    """One entity's ``Transform3D`` quaternions (body to parent) at ``t_ns``."""
    return Chunk.from_columns(path, [NsTime(t_ns)], [_Quaternions(xyzw)])


def scalar_chunk(path: str, t_ns: np.ndarray, values: np.ndarray) -> Chunk:
    """One entity's ``Scalars`` rows at ``t_ns`` (values (n,) or (n, K), sent as float64)."""
    return Chunk.from_columns(path, [NsTime(t_ns)], [_Scalars(values)])


_ONE_ROW: dict[int, pa.Array] = {}
_STYLE = (("names", "rerun.components.Name"), ("colors", "rerun.components.Color"),
          ("widths", "rerun.components.StrokeWidth"),
          ("interpolation_mode", "rerun.components.InterpolationMode"))


def _one_row(values: pa.Array) -> pa.ListArray:
    n = len(values)
    off = _ONE_ROW.get(n)
    if off is None:
        off = _ONE_ROW[n] = pa.array([0, n], pa.int32())
    return pa.ListArray.from_arrays(off, values)


def _rgba(c: Sequence[int]) -> int:
    r, g, b, *a = c
    return (r << 24) | (g << 16) | (b << 8) | (a[0] if a else 255)


def static_chunks(styles: Sequence[tuple[str, Sequence[str], Sequence[Sequence[int]], float,
                                         bool]],
                  properties: Mapping[str, Mapping[str, str]] | None = None) -> list[Chunk]:
    """Static ``SeriesLines`` of many entities and recording properties, as one record batch.

    ``styles`` holds (entity path, names, colours, width, step interpolation); ``properties``
    maps a name to text values (shown under ``/__properties/NAME``, as ``send_property`` does).
    """
    if not styles and not properties:
        return []
    k = [len(st[1]) for st in styles]
    starts = np.concatenate([[0], np.cumsum(k)]).tolist()
    names = pa.array([n for st in styles for n in st[1]], pa.utf8())
    colours = pa.array([_rgba(c) for st in styles for c in st[2]], pa.uint32())
    widths = pa.array([st[3] for st in styles for _ in st[1]], pa.float32())
    step = pa.array([2], pa.uint8())  # InterpolationMode.StepAfter
    fields, arrays = [], []
    for i, (path, *_, stepped) in enumerate(styles):
        a, n = starts[i], k[i]
        ent = path.encode()
        data = [names.slice(a, n), colours.slice(a, n), widths.slice(a, n)]
        for (comp, ctype), arr in zip(_STYLE, [*data, step] if stepped else data,
                                      strict=False):
            fields.append(pa.field(f"{path}:SeriesLines:{comp}", pa.list_(arr.type), metadata={
                b"rerun:entity_path": ent, b"rerun:kind": b"data",
                b"rerun:archetype": b"rerun.archetypes.SeriesLines",
                b"rerun:component": f"SeriesLines:{comp}".encode(),
                b"rerun:component_type": ctype.encode()}))
            arrays.append(_one_row(arr))
    for name, values in (properties or {}).items():
        ent = f"/__properties/{name}"
        for key, value in values.items():
            fields.append(pa.field(f"{ent}:{key}", pa.list_(pa.utf8()), metadata={
                b"rerun:entity_path": ent.encode(), b"rerun:kind": b"data",
                b"rerun:component": key.encode()}))
            arrays.append(_one_row(pa.array([value], pa.utf8())))
    return Chunk.from_record_batch(pa.RecordBatch.from_arrays(arrays, schema=pa.schema(fields)),
                                   index=None)
