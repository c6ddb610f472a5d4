"""The 3D vehicle: a slender body with cruciform wings and tail fins (to scale), and its attitude
as quaternions."""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import rerun as rr

from .layout import RGB, shade

__all__ = ["ATTITUDE_RATE_HZ", "BODY_DIAMETER_M", "BODY_LENGTH_M", "euler_to_quaternion_xyzw",
           "vehicle_mesh"]

#: Rate of the 3D attitude transforms.
ATTITUDE_RATE_HZ = 50.0
#: The aircraft's reference length and body diameter (aircraft/asv/asv.xml: chord, wingspan).
BODY_LENGTH_M = 8.0
BODY_DIAMETER_M = 0.6


def euler_to_quaternion_xyzw(phi_deg, theta_deg, psi_deg) -> np.ndarray:
    """Aerospace 3-2-1 (ψ, ϑ, φ) Euler angles → body-to-NED quaternions, shape (N, 4) xyzw."""
    hp, ht, hs = (np.radians(np.asarray(a, float)) / 2 for a in (phi_deg, theta_deg, psi_deg))
    cp, sp, ct, st, cs, ss = np.cos(hp), np.sin(hp), np.cos(ht), np.sin(ht), np.cos(hs), np.sin(hs)
    return np.stack([sp * ct * cs - cp * st * ss, cp * st * cs + sp * ct * ss,
                     cp * ct * ss - sp * st * cs, cp * ct * cs + sp * st * ss], axis=-1)


def _body(n: int = 24) -> tuple[np.ndarray, np.ndarray]:
    """A body of revolution about x (nose +x, CG at the origin): ogive nose, cylinder, boat-tail."""
    r0, half = BODY_DIAMETER_M / 2, BODY_LENGTH_M / 2
    xs = np.array([half, half - 0.15, half - 0.5, half - 1.0, half - 1.6, -half + 0.6, -half])
    rs = r0 * np.array([0.0, 0.35, 0.68, 0.9, 1.0, 1.0, 0.82])
    ang = np.linspace(0, 2 * np.pi, n, endpoint=False)
    ring = np.stack([np.cos(ang), np.sin(ang)], 1)
    v = np.concatenate([np.column_stack([np.full(n, x), r * ring])
                        for x, r in zip(xs, rs, strict=True)])
    v = np.vstack([v, [[-half, 0.0, 0.0]]])  # base centre
    tri = []
    for i in range(len(xs) - 1):
        a, b = i * n, (i + 1) * n
        for j in range(n):
            k = (j + 1) % n
            tri += [(a + j, b + j, b + k), (a + j, b + k, a + k)]
    last, c = (len(xs) - 1) * n, len(v) - 1
    tri += [(last + j, c, last + (j + 1) % n) for j in range(n)]
    return v, np.array(tri)


def _fin(x_root: float, root: float, tip: float, span: float, sweep: float, roll_deg: float,
         t: float = 0.03) -> tuple[np.ndarray, np.ndarray]:
    """A trapezoidal plate from the body surface outwards, rotated ``roll_deg`` about x."""
    r0 = BODY_DIAMETER_M / 2
    outline = np.array([[x_root, r0], [x_root - root, r0],
                        [x_root - sweep - tip, r0 + span], [x_root - sweep, r0 + span]])
    v = np.array([[x, y, z] for z in (-t, t) for x, y in outline])
    c, s = np.cos(np.radians(roll_deg)), np.sin(np.radians(roll_deg))
    v = v @ np.array([[1, 0, 0], [0, c, s], [0, -s, c]])
    quads = [(0, 1, 2, 3), (7, 6, 5, 4), (0, 4, 5, 1), (1, 5, 6, 2), (2, 6, 7, 3), (3, 7, 4, 0)]
    tri = [t for a, b, c_, d in quads for t in ((a, b, c_), (a, c_, d))]
    return v, np.array(tri)


def _outward(v: np.ndarray, tri: np.ndarray, ref: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Triangles wound so that their normals point along ``ref`` (one vector per triangle),
    and those unit normals."""
    a, b, c = v[tri[:, 0]], v[tri[:, 1]], v[tri[:, 2]]
    n = np.cross(b - a, c - a)
    flip = np.einsum("ij,ij->i", n, ref) < 0
    tri = tri.copy()
    tri[flip] = tri[flip][:, ::-1]
    n[flip] *= -1
    return tri, n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)


def _smooth(v: np.ndarray, tri: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The body: outward winding, vertex normals averaged over the adjacent faces."""
    cen = v[tri].mean(axis=1)
    ref = cen * [0.0, 1.0, 1.0]
    ref[np.linalg.norm(ref, axis=1) < 1e-6] = (-1.0, 0.0, 0.0)  # the base cap
    cap = np.isclose(v[tri][:, :, 0], v[:, 0].min()).all(axis=1)
    ref[cap] = (-1.0, 0.0, 0.0)
    tri, fn = _outward(v, tri, ref)
    vn = np.zeros_like(v)
    for k in range(3):
        np.add.at(vn, tri[:, k], fn)
    return v, tri, vn / np.maximum(np.linalg.norm(vn, axis=1, keepdims=True), 1e-12)


def _flat(v: np.ndarray, tri: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A fin: one vertex per triangle corner and the face normal (sharp edges)."""
    cen = v.mean(axis=0)
    tri, fn = _outward(v, tri, v[tri].mean(axis=1) - cen)
    return v[tri].reshape(-1, 3), np.arange(3 * len(tri)).reshape(-1, 3), np.repeat(fn, 3, 0)


@lru_cache(maxsize=32)
def vehicle_mesh(colour: RGB) -> rr.Mesh3D:
    """The airframe in body axes (x forward, y right, z down; metres, CG at the origin): the
    body in a light tint of ``colour``, wings and tail fins in ``colour``."""
    parts = [(_smooth(*_body()), shade(colour, 0.6))]
    for roll in (0, 90, 180, 270):  # cruciform: wings mid-body, fins at the tail
        parts.append((_flat(*_fin(0.9, 1.6, 0.7, 0.45, 0.7, roll)), colour))
        parts.append((_flat(*_fin(-2.95, 1.05, 0.45, 0.42, 0.55, roll)), shade(colour, -0.3)))
    verts, tris, norms, cols, base = [], [], [], [], 0
    for (v, t, n), c in parts:
        verts.append(v)
        tris.append(t + base)
        norms.append(n)
        cols.append(np.tile(np.array(c, np.uint8), (len(v), 1)))
        base += len(v)
    return rr.Mesh3D(vertex_positions=np.vstack(verts).astype(np.float32),
                     triangle_indices=np.vstack(tris).astype(np.uint32),
                     vertex_normals=np.vstack(norms).astype(np.float32),
                     vertex_colors=np.vstack(cols))
