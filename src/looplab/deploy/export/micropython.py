"""Run code in a real MicroPython interpreter: the WebAssembly port from npm
(``@micropython/micropython-webassembly-pyscript``, pinned in the repository's
``package.json``; ``make test`` installs it) under Node.js.

Used by the tests to run exported board programs, and available to any caller::

    out = run_micropython("print(1 + 1)")        # -> "2\\n"

Files can be placed in the interpreter's file system first (``files={"/lib/board.py": ...}``);
``/lib`` is on MicroPython's import path.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

PACKAGE = "@micropython/micropython-webassembly-pyscript"
ENTRY = Path("node_modules") / PACKAGE / "micropython.mjs"

# The runner: load the port, write the files, run the code, report a Python error as
# exit status 3 with its traceback on stderr.
RUNNER = r"""
import { pathToFileURL } from "node:url";
import { readFileSync } from "node:fs";
const job = JSON.parse(readFileSync(0, "utf8"));
const { loadMicroPython } = await import(pathToFileURL(process.argv[2]).href);
const mp = await loadMicroPython({
  heapsize: job.heapsize,
  stdout: (line) => process.stdout.write(line + "\n"),
  stderr: (line) => process.stderr.write(line + "\n"),
});
for (const [path, text] of Object.entries(job.files)) {
  const parts = path.split("/").filter((p) => p);
  let dir = "";
  for (const p of parts.slice(0, -1)) {
    dir += "/" + p;
    try { mp.FS.mkdir(dir); } catch (e) { /* exists */ }
  }
  mp.FS.writeFile(path, text);
}
try {
  mp.runPython(job.code);
} catch (e) {
  process.stderr.write(String(e && e.message ? e.message : e) + "\n");
  process.exit(3);
}
"""


class MicroPythonError(RuntimeError):
    """The MicroPython code raised; the message is its traceback."""


def find_port() -> Path | None:
    """``micropython.mjs`` of the npm package: ``$LOOPLAB_MICROPYTHON_MJS``, else a
    ``node_modules`` in the working directory or above, or above this file."""
    env = os.environ.get("LOOPLAB_MICROPYTHON_MJS")
    if env:
        return Path(env) if Path(env).is_file() else None
    for start in (Path.cwd(), Path(__file__).resolve().parent):
        for d in (start, *start.parents):
            cand = d / ENTRY
            if cand.is_file():
                return cand
    return None


def unavailable_reason() -> str | None:
    """None if MicroPython can run here, else why not (one line)."""
    if shutil.which("node") is None:
        return "node (Node.js) is not installed"
    if find_port() is None:
        return f"the npm package {PACKAGE} is not installed (run `npm ci` in the repository root)"
    return None


def run_micropython(
    code: str, files: dict | None = None, timeout: float = 120.0, heapsize: int = 32 * 1024 * 1024
) -> str:
    """Run ``code`` in MicroPython; returns its stdout. Raises :class:`MicroPythonError`."""
    why = unavailable_reason()
    if why:
        raise RuntimeError(f"MicroPython is not available: {why}")
    job = json.dumps({"code": code, "files": files or {}, "heapsize": int(heapsize)})
    with tempfile.TemporaryDirectory() as tmp:
        runner = Path(tmp) / "run.mjs"
        runner.write_text(RUNNER)
        proc = subprocess.run(
            ["node", str(runner), str(find_port())], input=job, capture_output=True, text=True, timeout=timeout
        )
    if proc.returncode != 0:
        raise MicroPythonError(proc.stderr.strip() or f"node exited with {proc.returncode}")
    return proc.stdout
