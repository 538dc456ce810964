"""`export ... --check` where MicroPython cannot run: the program is written, the check says
why it did not run, exit 0, no traceback (as the flagship's export does)."""

from __future__ import annotations

import json

from looplab.deploy.export import micropython


def test_check_without_the_interpreter_says_not_run(cli, tmp_path, monkeypatch):
    monkeypatch.setattr(micropython, "unavailable_reason", lambda: "node (Node.js) is not installed")
    out = tmp_path / "code.py"
    rc, stdout, err = cli(
        "export", "micropython", "--plant", "srm", "--controller", "fpid", "-o", out, "--check", "--json"
    )
    assert rc == 0, err
    payload = json.loads(stdout)
    assert payload["check"] == {"micropython": "not run: node (Node.js) is not installed"}
    assert out.is_file() and "Traceback" not in err
