"""Numpy arrays as open3d tensors on the CPU.

open3d's stubs (0.20) declare ``Tensor(np_array, dtype, device)`` with both ``dtype`` and
``device`` required, although the binding defaults them to the array's dtype and the CPU;
:func:`tensor` passes both, so calls type-check and mean exactly what the one-argument
form means at run time (a copy of the array).
"""

from __future__ import annotations

import numpy as np
import open3d as o3d

CPU = o3d.core.Device("CPU:0")
"""The device every perception tensor lives on."""

_DTYPES = {np.dtype(np.float32): o3d.core.float32, np.dtype(np.float64): o3d.core.float64,
           np.dtype(np.int32): o3d.core.int32, np.dtype(np.int64): o3d.core.int64,
           np.dtype(np.uint8): o3d.core.uint8, np.dtype(np.bool_): o3d.core.bool}


def tensor(array: np.ndarray, dtype: o3d.core.Dtype | None = None) -> o3d.core.Tensor:
    """A copy of ``array`` on the CPU, of ``dtype`` (default: the array's own dtype)."""
    return o3d.core.Tensor(array, _DTYPES[array.dtype] if dtype is None else dtype, CPU)
