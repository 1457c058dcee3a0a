"""A tube mesh around a polyline: the executed path drawn thick enough to see.

WebGL draws every line one pixel wide whatever its material says, so the
replay also shows the executed path as a thin tube. Each point gets a ring of
vertices in the plane normal to the local tangent; the ring's reference
direction is carried along by parallel transport, so the tube does not twist.
"""

from __future__ import annotations

import numpy as np


def tube_mesh(points: np.ndarray, radius_m: float, sides: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and triangles of a tube of radius ``radius_m`` around a polyline.

    Args:
        points: Polyline, shape (N, 3), N >= 2 (repeated points are dropped).
        radius_m: Tube radius [m] (> 0).
        sides: Vertices per ring (>= 3).

    Returns:
        ``(vertices (N' * sides, 3), faces (2 (N' - 1) sides, 3))`` with N' the number
        of distinct consecutive points; empty arrays when fewer than two remain.
    """
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    p = p[np.all(np.isfinite(p), axis=1)]
    if len(p):
        keep = np.r_[True, np.linalg.norm(np.diff(p, axis=0), axis=1) > 1e-9]
        p = p[keep]
    if len(p) < 2:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.uint32)
    seg = np.diff(p, axis=0)
    seg /= np.linalg.norm(seg, axis=1, keepdims=True)
    tangent = np.vstack([seg[:1], seg[:-1] + seg[1:], seg[-1:]])
    bad = np.linalg.norm(tangent, axis=1) < 1e-9  # a full reversal: keep the incoming one
    tangent[bad] = np.vstack([seg[:1], seg])[bad]
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    ref = np.array([0.0, 0.0, 1.0]) if abs(tangent[0, 2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    normal = np.empty_like(p)
    n = ref - ref @ tangent[0] * tangent[0]
    for i, t in enumerate(tangent):  # parallel transport of the ring's reference direction
        n = n - (n @ t) * t
        norm = np.linalg.norm(n)
        if norm < 1e-9:
            n = np.cross(t, [1.0, 0.0, 0.0]) if abs(t[0]) < 0.9 else np.cross(t, [0.0, 1.0, 0.0])
            norm = np.linalg.norm(n)
        n = n / norm
        normal[i] = n
    binormal = np.cross(tangent, normal)
    angle = 2.0 * np.pi * np.arange(sides) / sides
    ring = (
        np.cos(angle)[None, :, None] * normal[:, None, :]
        + np.sin(angle)[None, :, None] * binormal[:, None, :]
    )
    vertices = (p[:, None, :] + radius_m * ring).reshape(-1, 3)
    i = np.arange(len(p) - 1)[:, None] * sides
    j = np.arange(sides)[None, :]
    a, b = i + j, i + (j + 1) % sides
    c, d = a + sides, b + sides
    faces = np.concatenate([np.stack([a, b, d], -1), np.stack([a, d, c], -1)], axis=1)
    return vertices, faces.reshape(-1, 3).astype(np.uint32)
