"""The README's Python blocks run as written (in a fresh interpreter, from the repo root)."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
BLOCKS = re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), flags=re.S)


def test_the_readme_has_python_blocks():
    assert len(BLOCKS) >= 2


@pytest.mark.parametrize("i", range(len(BLOCKS)))
def test_a_readme_python_block_runs(i, tmp_path):
    code = "import matplotlib\nmatplotlib.use('Agg')\n" + BLOCKS[i]
    r = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr[-2000:]


def test_a_plant_object_under_a_pi_matches_the_closed_form():
    """``registry.simulate(from_lti(...), "pi")``: a P loop on 1/(s+1) settles at k/(1+k)."""
    import control

    from looplab import registry
    from looplab.plants.lti import from_lti

    plant = from_lti(control.tf([1.0], [1.0, 1.0], inputs=["u"], outputs=["y"]))
    res = registry.simulate(plant, "pi", kp=(3.0,), ki=(0.0,), backend="python", Ts=0.01, duration=20.0)
    assert res.metrics["status"] == "ok"
    assert res["y"][-1] == pytest.approx(3.0 / 4.0, rel=1e-6)
