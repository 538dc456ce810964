"""The smoother's matrices kept on disk (issue 25, a first run in seconds): a new process
reads expm's result instead of importing scipy.linalg (~0.2-0.4 s of a start), and gets
the same bits as scipy's expm of the four-lag chain, built here independently.

Each case runs in a fresh interpreter: the point is what a new process imports and reads.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest
from scipy.linalg import expm

# a new process: the smoother's matrices (as hex, every bit) and whether scipy.linalg came in
_PROBE = """
import json, sys
from looplab.signals.reference import smoother_matrices
phi, gam = smoother_matrices(float(sys.argv[1]), float(sys.argv[2]))
print(json.dumps({"phi": [x.hex() for x in phi.ravel().tolist()], "gam": [x.hex() for x in gam.tolist()],
                  "scipy_linalg": "scipy.linalg" in sys.modules}))
"""


def _probe(cache: str, Ts: float, T: float, **env) -> dict:
    environ = {**os.environ, "LOOPLAB_CACHE_DIR": cache, "OPENBLAS_NUM_THREADS": "1", **env}
    out = subprocess.run(
        [sys.executable, "-c", _PROBE, repr(Ts), repr(T)], env=environ, capture_output=True, text=True, check=True
    )
    return json.loads(out.stdout)


def _scipy_bits(Ts: float, T: float) -> tuple[list, list]:
    """expm of ``[[A, b], [0, 0]] Ts`` for four lags 1/(T s + 1) in series, input in column 4."""
    a = np.zeros((5, 5))
    for i in range(4):
        a[i, i] = -1.0 / T
        if i > 0:
            a[i, i - 1] = 1.0 / T
    a[0, 4] = 1.0 / T
    m = expm(a * Ts)
    return [x.hex() for x in m[:4, :4].ravel().tolist()], [x.hex() for x in m[:4, 4].tolist()]


def _files(cache: str) -> list[str]:
    folder = os.path.join(cache, "smoother")
    return sorted(os.listdir(folder)) if os.path.isdir(folder) else []


@pytest.mark.parametrize(("Ts", "T"), [(0.016, 0.2), (0.001, 0.05), (3.0, 1.0)])
def test_a_second_process_reads_expms_bits_without_scipy_linalg(tmp_path, Ts, T):
    cache = str(tmp_path / "cache")
    phi, gam = _scipy_bits(Ts, T)
    first = _probe(cache, Ts, T)
    assert (first["phi"], first["gam"]) == (phi, gam)
    assert first["scipy_linalg"]  # computed: nothing on disk yet
    assert len(_files(cache)) == 1
    second = _probe(cache, Ts, T)
    assert (second["phi"], second["gam"]) == (phi, gam)
    assert not second["scipy_linalg"]
    other = _probe(cache, Ts, 2 * T)  # another time constant: its own file, not the first one's
    assert (other["phi"], other["gam"]) == _scipy_bits(Ts, 2 * T)
    assert len(_files(cache)) == 2


@pytest.mark.parametrize("damage", [b"", b"\x93NUMPY half a header", b"not an npy file at all"])
def test_a_damaged_file_is_computed_again(tmp_path, damage):
    cache = str(tmp_path / "cache")
    _probe(cache, 0.016, 0.2)
    (name,) = _files(cache)
    with open(os.path.join(cache, "smoother", name), "wb") as f:
        f.write(damage)
    again = _probe(cache, 0.016, 0.2)
    assert (again["phi"], again["gam"]) == _scipy_bits(0.016, 0.2)
    assert again["scipy_linalg"]


def test_no_disk_cache_writes_nothing(tmp_path):
    cache = str(tmp_path / "cache")
    out = _probe(cache, 0.016, 0.2, LOOPLAB_NUMBA_CACHE="0")
    assert (out["phi"], out["gam"]) == _scipy_bits(0.016, 0.2)
    assert _files(cache) == []
