"""When each test of a suite run started and ended, per pytest worker (a pytest plugin), and the report.

    PYTHONPATH=benchmarks python -m pytest -p suite_timeline -n 2 --dist loadfile   # records
    python benchmarks/suite_timeline.py [FOLDER] [--file tests/test_reports_browser.py]  # the report

As a plugin it appends one JSON line per test start and end (wall clock) to
``FOLDER/timeline-WORKER.jsonl`` (``SUITE_TIMELINE_DIR``, default ``/tmp/suite-timeline``). Run as
a script, it prints per worker the seconds from the run's first event to its last, and when the
file named by ``--file`` started: whether a core sat idle beside one long file at the end
(docs/performance.md, "The flagship's study in one loop per plant kernel": at dd45ed7 the
workers ended at 511 s and 535 s, the browser file started at 276 s).
"""

from __future__ import annotations

import argparse
import glob
import json
import os
import time

FOLDER = os.environ.get("SUITE_TIMELINE_DIR", "/tmp/suite-timeline")
_out: dict = {}


def pytest_configure(config):
    os.makedirs(FOLDER, exist_ok=True)
    worker = os.environ.get("PYTEST_XDIST_WORKER", "main")
    _out["fh"] = open(os.path.join(FOLDER, f"timeline-{worker}.jsonl"), "a")  # noqa: SIM115 - open for the session


def _log(ev: str, nodeid: str) -> None:
    _out["fh"].write(json.dumps({"t": time.time(), "ev": ev, "id": nodeid}) + "\n")
    _out["fh"].flush()


def pytest_runtest_logstart(nodeid, location):
    _log("start", nodeid)


def pytest_runtest_logfinish(nodeid, location):
    _log("end", nodeid)


def report(folder: str, file: str) -> dict:
    per: dict[str, list[dict]] = {}
    for path in sorted(glob.glob(os.path.join(folder, "timeline-*.jsonl"))):
        worker = os.path.basename(path)[len("timeline-") : -len(".jsonl")]
        with open(path) as fh:
            per[worker] = [json.loads(line) for line in fh]
    if not per:
        raise SystemExit(f"{folder}: no timeline-*.jsonl files")
    t0 = min(r["t"] for rows in per.values() for r in rows)
    out = {}
    for worker, rows in per.items():
        starts = [r["t"] - t0 for r in rows if r["ev"] == "start" and r["id"].startswith(file)]
        out[worker] = {
            "last_event_s": round(max(r["t"] for r in rows) - t0, 1),
            "tests": sum(r["ev"] == "start" for r in rows),
            f"{file} started_s": round(min(starts), 1) if starts else None,
        }
    return out


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folder", nargs="?", default=FOLDER)
    ap.add_argument("--file", default="tests/test_reports_browser.py")
    a = ap.parse_args()
    print(json.dumps(report(a.folder, a.file), indent=1))
