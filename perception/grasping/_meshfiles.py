"""Mesh files: OBJ files of several convex pieces (written and read back), and the vertices
of an OBJ or STL file (binary or ASCII). Coordinates in metres, as in the file.

The meshes a hand's URDF names are input: :func:`mesh_vertices` raises ``ConfigError``
naming the file for one that cannot be read, is cut short, or holds no finite vertices."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from joinery.cache import write_atomic
from joinery.errors import ConfigError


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
    suffix = path.suffix.lower()
    if suffix not in (".obj", ".stl"):
        raise ConfigError(str(path), [f"unsupported mesh format {suffix!r} (OBJ or STL)"])
    try:
        data = path.read_bytes()
    except OSError as error:
        raise ConfigError(str(path), [f"cannot read the mesh: {error.strerror or error}"]) from error
    if suffix == ".stl" and not (data[:5].lower() == b"solid" and b"vertex" in data[:1000]):
        count = int(np.frombuffer(data[80:84], dtype="<u4")[0]) if len(data) >= 84 else 0
        if len(data) < 84 + 50 * count:
            raise ConfigError(str(path), [f"binary STL cut short: its header and {count} triangle(s) need "
                                          f"{84 + 50 * count} bytes, the file has {len(data)}"])
        facets = np.frombuffer(data[84:84 + 50 * count], dtype=np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)),
                                                                           ("a", "<u2")]))
        vertices = facets["v"].reshape(-1, 3).astype(float)
    else:
        lines = data.decode("utf-8", "replace").splitlines()
        rows = [line.split()[1:4] for line in lines if line.startswith("v ")] if suffix == ".obj" else \
            [line.split()[1:4] for line in lines if line.strip().startswith("vertex")]
        try:
            vertices = np.asarray(rows, dtype=float).reshape(-1, 3)
        except ValueError as error:
            raise ConfigError(str(path), [f"cannot read the mesh's vertices ({error})"]) from error
    if not len(vertices) or not np.all(np.isfinite(vertices)):
        raise ConfigError(str(path), ["no vertices" if not len(vertices) else "vertices that are not finite"])
    return vertices
