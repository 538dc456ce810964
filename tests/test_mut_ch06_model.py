"""plants/ch06/model.py's blocks: a parallel connection of blocks of different sizes (1 and 3
states) is the sum of their transfer functions (python-control), and a block cannot be changed
in place (it is shared: the system's matrices are assembled from it)."""

from __future__ import annotations

import dataclasses

import control
import numpy as np
import pytest

from looplab.plants.ch06.model import _sum, block_from_tf

S = 1j * np.array([0.05, 0.7, 3.0, 20.0])


def test_a_parallel_connection_is_the_sum_of_the_transfer_functions():
    a = block_from_tf([2.0], [0.5, 1.0])  # 1 state
    b = block_from_tf([1.0, 0.3], [1.0, 2.0, 3.0, 1.5])  # 3 states
    for x, y in ((a, b), (b, a)):
        p = _sum(x, y)
        assert p.n == 4 and p.A.shape == (4, 4)
        want = control.tf([2.0], [0.5, 1.0]) + control.tf([1.0, 0.3], [1.0, 2.0, 3.0, 1.5])
        np.testing.assert_allclose(np.ravel(p.transfer_function()(S)), np.ravel(want(S)), rtol=1e-10)
    # block diagonal: the two parts do not couple
    p = _sum(a, b)
    np.testing.assert_array_equal(p.A[:1, 1:], np.zeros((1, 3)))
    np.testing.assert_array_equal(p.A[1:, :1], np.zeros((3, 1)))


def test_a_block_is_frozen():
    blk = block_from_tf([1.0], [1.0, 1.0])
    with pytest.raises(dataclasses.FrozenInstanceError):
        blk.A = np.eye(1)  # type: ignore[misc]
