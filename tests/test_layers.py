"""tools/layers.py: the tree's imports keep the layers (docs/architecture.md), and the check
finds an upward import and a cycle planted in a small tree of its own."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "tools" / "layers.py"


def _run(*args, cwd=ROOT):
    return subprocess.run([sys.executable, str(SCRIPT), *map(str, args)], capture_output=True, text=True, cwd=cwd)


def test_the_tree_keeps_its_layers():
    r = _run()
    assert r.returncode == 0, r.stdout + r.stderr
    assert "no upward import, no cycle" in r.stdout


def _tree(tmp_path: Path, files: dict) -> Path:
    root = tmp_path / "looplab"
    for rel, text in files.items():
        p = root / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(text)
    return root


def test_a_planted_upward_import_and_cycle_are_named(tmp_path):
    root = _tree(
        tmp_path,
        {
            "__init__.py": "",
            "core/__init__.py": "",
            "core/kernel.py": "",
            "engine/__init__.py": "",
            # upward, inside a function (as the lazy imports are): engine -> analysis
            "engine/result.py": "def f():\n    from ..analysis.step_metrics import step_info\n",
            "engine/ok.py": "from ..core import kernel\nimport looplab.core.kernel\n",
            "analysis/__init__.py": "",
            "analysis/step_metrics.py": "from ..engine import ok\n",
            # a two-module cycle in one layer, one side by importlib with a literal name
            "plants/__init__.py": "",
            "plants/a.py": "from . import b\n",
            "plants/b.py": "import importlib\n\ndef g():\n    importlib.import_module('looplab.plants.a')\n",
            # by a computed name: no edge (the registry's discovery)
            "registry.py": "import importlib\n\ndef h(n):\n    importlib.import_module(f'looplab.plants.{n}')\n",
        },
    )
    r = _run(root, cwd=tmp_path)
    assert r.returncode == 1
    assert r.stdout.splitlines() == [
        "looplab/engine/result.py:2: upward import: engine -> analysis "
        "(looplab.engine.result -> looplab.analysis.step_metrics)",
        "cycle: looplab.plants.a -> looplab.plants.b -> looplab.plants.a (looplab/plants/a.py:1, looplab/plants/b.py:4)",
        "layers: 2 offence(s) in 12 modules",
    ]


def test_a_module_outside_the_table_is_an_offence(tmp_path):
    root = _tree(tmp_path, {"__init__.py": "", "newthing.py": "", "core/__init__.py": "from .. import newthing\n"})
    r = _run(root, cwd=tmp_path)
    assert r.returncode == 1
    assert "no layer for looplab.newthing (add it to LAYERS)" in r.stdout


def test_a_controller_may_not_name_a_plant_and_a_plant_folder_may_hold_its_cli(tmp_path):
    root = _tree(
        tmp_path,
        {
            "__init__.py": "",
            "controllers/__init__.py": "",
            "controllers/pid.py": "",
            "controllers/adaptive.py": "def cb(plant):\n    from ..plants.lti import matrices\n",
            "plants/__init__.py": "",
            "plants/lti.py": "from ..controllers import pid\n",  # a plant binds a generic controller
            "plants/motor/__init__.py": "",
            "plants/motor/cli.py": "from ...cli import options\n",  # its command group
            "cli/__init__.py": "",
            "cli/options.py": "",
        },
    )
    r = _run(root, cwd=tmp_path)
    assert r.returncode == 1
    assert r.stdout.splitlines()[:-1] == [
        "looplab/controllers/adaptive.py:2: upward import: controllers -> plants "
        "(looplab.controllers.adaptive -> looplab.plants.lti)"
    ]
