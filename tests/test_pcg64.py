"""The engine's noise stream is numpy's ``default_rng(seed)``, bit for bit, interpreted and compiled."""

import numba
import numpy as np
import pytest

from looplab.core import pcg64 as R
from looplab.core.kernel import compiled
from looplab.plants.birotor.setup import BirotorScenario, simulate

SEEDS = [0, 1, 12345, 2**63 + 11, np.random.SeedSequence(7, spawn_key=(3,))]


@pytest.mark.parametrize("seed", SEEDS, ids=repr)
def test_words_and_doubles_equal_numpys_pcg64(seed):
    st = R.pcg64_state(seed)
    g = np.random.default_rng(seed)
    with R.quiet():
        words = [int(R.next_uint64(st)) for _ in range(1000)]
    assert words == [int(w) for w in g.bit_generator.random_raw(1000)]
    with R.quiet():
        doubles = [R.next_double(st) for _ in range(1000)]
    assert doubles == list(g.random(1000))


def test_interpreted_normals_equal_numpys_including_the_tail():
    st = R.pcg64_state(2024)
    with R.quiet():
        ours = np.array([R.standard_normal(st) for _ in range(40_000)])
    want = np.random.default_rng(2024).standard_normal(40_000)
    np.testing.assert_array_equal(ours, want)
    assert np.abs(ours).max() > R.ziggurat_nor_r  # the tail branch was taken


@numba.njit
def _fill(normal, st, out):
    for i in range(out.shape[0]):
        out[i] = normal(st)


def test_compiled_normals_equal_numpys_over_two_million_draws():
    out = np.empty(2_000_000)
    _fill(compiled(R.standard_normal), R.pcg64_state(99), out)
    want = np.random.default_rng(99).standard_normal(out.shape[0])
    np.testing.assert_array_equal(out, want)
    assert (np.abs(out) > R.ziggurat_nor_r).sum() > 100  # tail draws, each needing extra words


@pytest.mark.parametrize("backend", ["python", "numba"])
def test_the_loops_sensor_noise_is_numpys_stream(backend):
    # y_meas - y is sigma times the mean of each period's `oversample` draws of numpy's
    # default_rng(seed), in numpy's order
    s = BirotorScenario(duration=3.0, t_control=1.0, metric_window=(1.0, 3.0), sigma=0.7, oversample=3)
    r = simulate(s, seed=5, backend=backend)
    n = len(r["alpha"])
    want = 0.7 * np.random.default_rng(5).standard_normal((n, 3)).mean(axis=1)
    np.testing.assert_allclose(r["alpha_meas"] - r["alpha"], want, rtol=0, atol=1e-12)
