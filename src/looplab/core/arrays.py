"""Type names for the arrays that kernels and the engine pass around (for mypy; at run time
they are numpy's own array type).

States, parameters, signals, traces and frames are float64 arrays (1-D for one lane, 2-D or
3-D with a leading lane axis); pivots, column groups and index lists are int64; the noise
streams' states (:mod:`looplab.core.pcg64`) uint64; lane masks bool."""

from __future__ import annotations

from typing import Protocol, TypeAlias

import numpy as np
from numpy.typing import NDArray

#: a float64 array, of any shape
F64: TypeAlias = NDArray[np.float64]
#: an int64 array, of any shape
I64: TypeAlias = NDArray[np.int64]
#: a uint64 array (noise streams' states, one row of 4 words per lane)
U64: TypeAlias = NDArray[np.uint64]
#: a bool array (which lanes still run)
Bools: TypeAlias = NDArray[np.bool_]


class Vec(Protocol):
    """A 1-D run of numbers that a kernel reads and writes by index: a float64 array, or a
    list where a board program runs the kernel (:mod:`looplab.deploy.export`)."""

    def __getitem__(self, i: int, /) -> float: ...
    def __setitem__(self, i: int, v: float, /) -> None: ...
    def __len__(self) -> int: ...


class Rows(Protocol):
    """A 2-D table that a kernel reads and writes as ``a[i, j]``: a float64 array, or the
    board's ``Mat`` (:mod:`looplab.deploy.export`)."""

    def __getitem__(self, ij: tuple[int, int], /) -> float: ...
    def __setitem__(self, ij: tuple[int, int], v: float, /) -> None: ...
