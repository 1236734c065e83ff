"""A simple polygon cut into convex polygons (Hertel–Mehlhorn), for splitting lathe profiles."""

from __future__ import annotations

import itertools

import numpy as np

from joinery.errors import PerceptionError


def convex_polygons(points: np.ndarray) -> list[list[int]]:
    """Cut a simple polygon (N, 2) into convex polygons (Hertel–Mehlhorn: ear clipping, then
    merging neighbours across diagonals while the union stays convex); CCW index lists.
    Straight vertices are dropped (their neighbours' hull covers them)."""
    eps = 1e-12 * float(np.ptp(points, axis=0).max()) ** 2

    def turn(i: int, j: int, k: int) -> float:
        (ax, ay), (bx, by) = points[j] - points[i], points[k] - points[i]
        return float(ax * by - ay * bx)

    def inside(m: int, i: int, j: int, k: int) -> bool:
        return turn(i, j, m) >= -eps and turn(j, k, m) >= -eps and turn(k, i, m) >= -eps

    x, y = points[:, 0], points[:, 1]
    remaining = list(range(len(points)))
    if np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) < 0:
        remaining.reverse()
    pieces: list[list[int]] = []
    while len(remaining) > 3:
        n = len(remaining)
        for e in range(n):
            i, j, k = remaining[e - 1], remaining[e], remaining[(e + 1) % n]
            bend = turn(i, j, k)
            if abs(bend) <= eps:
                del remaining[e]
                break
            if bend > 0 and not any(inside(m, i, j, k) for m in remaining if m not in (i, j, k)):
                pieces.append([i, j, k])
                del remaining[e]
                break
        else:
            raise PerceptionError(f"a lathe profile of {len(points)} points is not a simple polygon")
    if len(remaining) == 3 and abs(turn(*remaining)) > eps:
        pieces.append(remaining)

    def union(p: list[int], q: list[int]) -> list[int] | None:
        """p and q joined across an edge u→v of p that q runs v→u, or None."""
        for m in range(len(p)):
            u, v = p[m], p[(m + 1) % len(p)]
            if v in q and q[(q.index(v) + 1) % len(q)] == u:
                s = q.index(u)
                return p[: m + 1] + [q[(s + t) % len(q)] for t in range(1, len(q) - 1)] + p[m + 1:]
        return None

    def convex(polygon: list[int]) -> bool:
        n = len(polygon)
        return all(turn(polygon[m - 1], polygon[m], polygon[(m + 1) % n]) >= -eps for m in range(n))

    merged = True
    while merged:
        merged = False
        for a, b in itertools.combinations(range(len(pieces)), 2):
            joined = union(pieces[a], pieces[b])
            if joined is not None and convex(joined):
                pieces[a] = joined
                del pieces[b]
                merged = True
                break
    return pieces
