r"""The keep-in union as walls: its complement inside a region, cut into boxes.

"The robot lies inside the union of the keep-in boxes" is the same as "the
robot touches none of the boxes of the complement" as long as the robot stays
inside the region the complement is built on. The complement is exact: the
coordinates of every box face cut the region into a rectilinear grid whose cells
are either inside the union or outside it; outside cells are merged greedily
(x runs, then y, then z) into few boxes. Those boxes then go into the same
Coal broadphase as the obstacles, so containment, collision and clearance are
one query.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from rattle6d.world.geometry import AlignedBox


def keep_in_complement(keep_in: Sequence[AlignedBox], region: AlignedBox) -> list[AlignedBox]:
    """Boxes covering ``region`` minus the union of ``keep_in`` (closure of it).

    Args:
        keep_in: Keep-in boxes.
        region: Box to which the complement is restricted.

    Returns:
        Axis-aligned boxes whose union is the part of ``region`` outside every keep-in box.
    """
    lo, hi = np.asarray(region.min_m, float), np.asarray(region.max_m, float)
    boxes = [
        (np.maximum(np.asarray(b.min_m), lo), np.minimum(np.asarray(b.max_m), hi)) for b in keep_in
    ]
    boxes = [(a, b) for a, b in boxes if np.all(b > a)]
    cuts = []
    for axis in range(3):
        c = {lo[axis], hi[axis]}
        for a, b in boxes:
            c.update((a[axis], b[axis]))
        cuts.append(np.array(sorted(c)))
    centers = [0.5 * (c[1:] + c[:-1]) for c in cuts]
    gx, gy, gz = np.meshgrid(*centers, indexing="ij")
    inside = np.zeros(gx.shape, dtype=bool)
    for a, b in boxes:
        inside |= (gx > a[0]) & (gx < b[0]) & (gy > a[1]) & (gy < b[1]) & (gz > a[2]) & (gz < b[2])
    todo = ~inside
    out: list[AlignedBox] = []
    nx, ny, nz = todo.shape
    for k in range(nz):
        for j in range(ny):
            for i in range(nx):
                if not todo[i, j, k]:
                    continue
                i2 = i
                while i2 + 1 < nx and todo[i2 + 1, j, k]:
                    i2 += 1
                j2 = j
                while j2 + 1 < ny and todo[i : i2 + 1, j2 + 1, k].all():
                    j2 += 1
                k2 = k
                while k2 + 1 < nz and todo[i : i2 + 1, j : j2 + 1, k2 + 1].all():
                    k2 += 1
                todo[i : i2 + 1, j : j2 + 1, k : k2 + 1] = False
                out.append(
                    AlignedBox(
                        (float(cuts[0][i]), float(cuts[1][j]), float(cuts[2][k])),
                        (float(cuts[0][i2 + 1]), float(cuts[1][j2 + 1]), float(cuts[2][k2 + 1])),
                    )
                )
    return out
