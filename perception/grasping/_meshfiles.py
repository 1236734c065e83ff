"""Mesh files: OBJ files of several convex pieces (written and read back), and the vertices
of an OBJ or STL file (binary or ASCII). Coordinates in metres, as in the file."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from joinery.errors import PerceptionError

from .cache import write_atomic


def write_obj(path: Path, shapes: list[tuple[np.ndarray, np.ndarray]]) -> None:
    """Write (points (V, 3), triangles (F, 3)) pairs as one OBJ, one ``o pieceN`` object per pair."""
    lines, offset = [], 1
    for n, (points, triangles) in enumerate(shapes):
        lines.append(f"o piece{n}")
        lines += [f"v {x:.7f} {y:.7f} {z:.7f}" for x, y, z in points]
        lines += [f"f {a + offset} {b + offset} {c + offset}" for a, b, c in triangles]
        offset += len(points)
    write_atomic(path, "\n".join(lines) + "\n")


def read_obj(path: Path) -> list[tuple[np.ndarray, np.ndarray]]:
    """The (points, triangles) of every ``o`` object of an OBJ (as :func:`write_obj` writes them)."""
    shapes: list[tuple[list, list]] = []
    offset = 1
    for line in path.read_text().splitlines():
        if line.startswith("o "):
            if shapes:
                offset += len(shapes[-1][0])
            shapes.append(([], []))
        elif line.startswith("v "):
            if not shapes:
                shapes.append(([], []))
            shapes[-1][0].append([float(v) for v in line.split()[1:4]])
        elif line.startswith("f "):
            shapes[-1][1].append([int(v.split("/")[0]) - offset for v in line.split()[1:4]])
    return [(np.array(v), np.array(f, dtype=np.int64).reshape(-1, 3)) for v, f in shapes]


def mesh_vertices(path: Path) -> np.ndarray:
    """The vertices (V, 3) of an OBJ file (``v x y z`` lines) or an STL file (binary or ASCII)."""
    data = path.read_bytes()
    suffix = path.suffix.lower()
    if suffix == ".obj":
        rows = [line.split()[1:4] for line in data.decode("utf-8", "replace").splitlines() if line.startswith("v ")]
    elif suffix == ".stl":
        if data[:5].lower() == b"solid" and b"vertex" in data[:1000]:
            rows = [line.split()[1:4] for line in data.decode("utf-8", "replace").splitlines()
                    if line.strip().startswith("vertex")]
        else:
            count = int(np.frombuffer(data[80:84], dtype="<u4")[0]) if len(data) >= 84 else 0
            facets = np.frombuffer(data[84:84 + 50 * count], dtype=np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)),
                                                                               ("a", "<u2")]))
            return facets["v"].reshape(-1, 3).astype(float)
    else:
        raise PerceptionError(f"{path}: unsupported mesh format {suffix!r} (OBJ or STL)")
    try:
        return np.asarray(rows, dtype=float).reshape(-1, 3)
    except ValueError as error:
        raise PerceptionError(f"{path}: cannot read the mesh's vertices ({error})") from error
