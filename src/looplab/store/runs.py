"""A store of runs: one Parquet trace per run plus an SQLite index.

Layout under the store root (default ``results/``, or ``$LOOPLAB_STORE``)::

    runs.sqlite           # the index: one row per run (metadata, metrics, events)
    runs/<id>.parquet     # the trace: one row per recorded tick (pyarrow)

Saving is atomic in two steps. (1) The trace is written to a temporary file in
``runs/``, flushed with ``fsync`` and renamed to its final name (``os.replace`` is
atomic on POSIX), and the directory is synced. (2) The index row is inserted in one
SQLite transaction. A run is listed only once its row exists, and a row is written
only after its trace is complete, so a process killed at any point leaves either no
trace of the run, a temporary file, or a complete trace without a row (an *orphan*,
never listed; :meth:`RunStore.gc` removes both kinds). The row holds the trace's
SHA-256, so a trace changed on disk after the fact is reported, not read silently.
"""

from __future__ import annotations

import builtins
import datetime as _dt
import hashlib
import json
import math
import os
import secrets
import sqlite3
import subprocess
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..core.interrupt import check as check_interrupt
from ..core.jsonable import to_jsonable

if TYPE_CHECKING:
    import pandas as pd

KINDS = ("simulation", "hil", "rig")
SCHEMA = """
CREATE TABLE IF NOT EXISTS runs (
    id TEXT PRIMARY KEY,
    created TEXT NOT NULL,
    kind TEXT NOT NULL,
    controller TEXT,
    seed INTEGER,
    iae REAL,
    status TEXT,
    n_rows INTEGER NOT NULL,
    trace TEXT NOT NULL,
    sha256 TEXT NOT NULL,
    looplab_version TEXT,
    git_rev TEXT,
    meta TEXT NOT NULL,
    metrics TEXT NOT NULL,
    events TEXT NOT NULL
)"""
COLUMNS = (
    "id",
    "created",
    "kind",
    "controller",
    "seed",
    "iae",
    "status",
    "n_rows",
    "trace",
    "sha256",
    "looplab_version",
    "git_rev",
    "meta",
    "metrics",
    "events",
)
TMP_PREFIX = ".tmp-"


def default_root() -> Path:
    """``$LOOPLAB_STORE`` if set, else ``results/`` in the working directory."""
    return Path(os.environ.get("LOOPLAB_STORE") or "results")


def _dumps(obj) -> str:
    return json.dumps(to_jsonable(obj), sort_keys=True, allow_nan=False)


_GIT: dict[str, str | None] = {}  # the revision, looked up once per process


def git_revision() -> str | None:
    """The checkout's commit (``+dirty`` with uncommitted changes), None outside git."""
    if "rev" in _GIT:
        return _GIT["rev"]
    here = Path(__file__).resolve().parent
    rev = None
    try:
        out = subprocess.run(["git", "-C", str(here), "rev-parse", "HEAD"], capture_output=True, text=True, timeout=5)
        if out.returncode == 0:
            rev = out.stdout.strip()
            st = subprocess.run(
                ["git", "-C", str(here), "status", "--porcelain", "--untracked-files=no"],
                capture_output=True,
                text=True,
                timeout=10,
            )
            if st.returncode == 0 and st.stdout.strip():
                rev += "+dirty"
    except (OSError, subprocess.SubprocessError):
        rev = None
    _GIT["rev"] = rev
    return rev


def _fsync_dir(path: Path) -> None:
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


class RunStore:
    """The runs store at ``root`` (created on first save)."""

    def __init__(self, root=None):
        self.root = Path(root) if root is not None else default_root()
        self.index = self.root / "runs.sqlite"
        self.traces = self.root / "runs"
        if self.root.exists() and not self.root.is_dir():
            raise ValueError(f"--store {str(self.root)!r}: exists and is not a folder")
        top = self.root
        while not top.exists() and top != top.parent:
            top = top.parent
        if not top.is_dir():
            raise ValueError(f"--store {str(self.root)!r}: {str(top)!r} is a file, so the folder cannot be made")

    # -- low level -------------------------------------------------------------------
    def _connect(self) -> sqlite3.Connection:
        self.root.mkdir(parents=True, exist_ok=True)
        con = sqlite3.connect(self.index, timeout=30)
        con.row_factory = sqlite3.Row
        con.execute(SCHEMA)
        return con

    def _write_trace(self, frame, run_id: str, meta: dict) -> tuple[Path, str]:
        """Step 1: the Parquet file, complete and synced under its final name."""
        import pyarrow as pa
        import pyarrow.parquet as pq

        self.traces.mkdir(parents=True, exist_ok=True)
        table = pa.Table.from_pandas(frame, preserve_index=False)
        table = table.replace_schema_metadata({**(table.schema.metadata or {}), b"looplab": _dumps(meta).encode()})
        tmp = self.traces / f"{TMP_PREFIX}{run_id}.parquet"
        final = self.traces / f"{run_id}.parquet"
        try:
            pq.write_table(table, tmp)
            with open(tmp, "rb+") as fh:
                os.fsync(fh.fileno())
            digest = hashlib.sha256(tmp.read_bytes()).hexdigest()
            os.replace(tmp, final)
        except BaseException:
            tmp.unlink(missing_ok=True)
            raise
        _fsync_dir(self.traces)
        return final, digest

    def _insert(self, row: dict) -> None:
        """Step 2: the index row, in one transaction."""
        con = self._connect()
        try:
            with con:
                con.execute(
                    f"INSERT INTO runs ({', '.join(COLUMNS)}) VALUES ({', '.join('?' * len(COLUMNS))})",
                    [row[c] for c in COLUMNS],
                )
        finally:
            con.close()

    # -- the interface ---------------------------------------------------------------
    def save(self, frame, kind: str, meta: dict, metrics: dict, events=None) -> str:
        """Store a trace (a pandas DataFrame, one row per tick, with a ``time`` column)
        and its metadata; returns the new run's id."""
        from .. import __version__

        check_interrupt()  # a run interrupted during a compile stores nothing
        if kind not in KINDS:
            raise ValueError(f"kind={kind!r}: allowed {', '.join(KINDS)}")
        if "time" not in frame.columns:
            raise ValueError("trace: needs a 'time' column")
        now = _dt.datetime.now(_dt.UTC)
        run_id = now.strftime("%Y%m%d-%H%M%S-") + secrets.token_hex(3)
        meta = {**meta, "looplab_version": __version__, "git_rev": git_revision(), "kind": kind}
        path, digest = self._write_trace(frame, run_id, meta)
        iae = metrics.get("iae")
        row = {
            "id": run_id,
            "created": now.isoformat(timespec="seconds"),
            "kind": kind,
            "controller": meta.get("controller"),
            "seed": meta.get("seed") if isinstance(meta.get("seed"), int) else None,
            "iae": float(iae) if isinstance(iae, (int, float)) and math.isfinite(iae) else None,
            "status": metrics.get("status"),
            "n_rows": len(frame),
            "trace": path.name,
            "sha256": digest,
            "looplab_version": __version__,
            "git_rev": meta["git_rev"],
            "meta": _dumps(meta),
            "metrics": _dumps(metrics),
            "events": _dumps(list(events or [])),
        }
        try:
            self._insert(row)
        except BaseException:
            path.unlink(missing_ok=True)  # no row, no trace
            raise
        return run_id

    def list(self, kind: str | None = None) -> list[dict]:
        """Index rows, newest first (without the bulky meta, metrics and events)."""
        if not self.index.exists():
            return []
        con = self._connect()
        try:
            q = "SELECT id, created, kind, controller, seed, iae, status, n_rows, trace FROM runs"
            rows = con.execute(
                q + (" WHERE kind = ?" if kind else "") + " ORDER BY created DESC, id DESC", (kind,) if kind else ()
            ).fetchall()
        finally:
            con.close()
        out = []
        for r in rows:
            d = dict(r)
            d["trace_present"] = (self.traces / d["trace"]).is_file()
            out.append(d)
        return out

    def get(self, run_id: str) -> dict:
        """The full record of run ``run_id`` (a unique prefix is enough)."""
        if not run_id:
            raise ValueError("run id: must not be empty")
        rows = []
        if self.index.exists():
            con = self._connect()
            try:
                like = run_id.replace("\\", "\\\\").replace("%", "\\%").replace("_", "\\_") + "%"
                rows = con.execute("SELECT * FROM runs WHERE id LIKE ? ESCAPE '\\'", (like,)).fetchall()
            finally:
                con.close()
        if not rows:
            raise ValueError(f"run {run_id!r}: not in the store {self.root} (see `looplab runs list`)")
        exact = [r for r in rows if r["id"] == run_id]
        if len(rows) > 1 and not exact:
            raise ValueError(f"run {run_id!r}: ambiguous, matches {', '.join(r['id'] for r in rows[:5])}")
        d = dict(exact[0] if exact else rows[0])
        for key in ("meta", "metrics", "events"):
            d[key] = json.loads(d[key])
        return d

    def load(self, run_id: str) -> tuple[pd.DataFrame, dict[str, Any]]:
        """``(DataFrame, record)`` of a run; the trace's checksum is verified."""
        import pyarrow.parquet as pq

        rec = self.get(run_id)
        path = self.traces / rec["trace"]
        if not path.is_file():
            raise ValueError(f"run {rec['id']}: trace file {path} is missing")
        if hashlib.sha256(path.read_bytes()).hexdigest() != rec["sha256"]:
            raise ValueError(f"run {rec['id']}: trace file {path} does not match its checksum (changed on disk)")
        return pq.read_table(path).to_pandas(), rec

    def export_csv(self, run_id: str, out) -> Path:
        """Write the trace of a run as CSV (atomically: temporary file, then rename)."""
        df, _rec = self.load(run_id)
        out = Path(out)
        if out.parent and not out.parent.exists():
            raise ValueError(f"-o {out}: directory {out.parent} does not exist")
        tmp = out.with_name(f".{out.name}.tmp")
        df.to_csv(tmp, index=False)
        os.replace(tmp, out)
        return out

    # `list` in the class body below names the method above, hence builtins.list
    def orphans(self) -> builtins.list[Path]:
        """Files in ``runs/`` that no index row names: interrupted saves."""
        if not self.traces.is_dir():
            return []
        named = set()
        if self.index.exists():
            con = self._connect()
            try:
                named = {r[0] for r in con.execute("SELECT trace FROM runs")}
            finally:
                con.close()
        return sorted(p for p in self.traces.iterdir() if p.is_file() and p.name not in named)

    def gc(self) -> builtins.list[Path]:
        """Remove the orphans; returns what was removed."""
        gone = self.orphans()
        for p in gone:
            p.unlink(missing_ok=True)
        return gone


def save_result(result, kind: str = "simulation", store=None, params=None, frame=None, metrics=None) -> str:
    """Save a :class:`~looplab.engine.mimo.SystemResult` (or a HIL record) in the store.

    Parameters
    ----------
    result
        Anything with ``to_pandas()`` (indexed by time), ``metrics`` and ``meta``
        (and optionally ``events``).
    kind : str
        ``"simulation"``, ``"hil"`` or ``"rig"``.
    store : RunStore, path or None
        None: :func:`default_root`.
    params : BirotorParams or dict, optional
        The plant parameters to record (else ``meta["parameters"]`` if present).
    frame : DataFrame, optional
        The traces to store instead of ``result.to_pandas()`` (indexed by time; the
        flagship's single-output layout, :func:`looplab.plants.birotor.setup.trace_frame`).
    metrics : dict, optional
        The metrics to store instead of ``result.metrics``.

    Returns
    -------
    str
        The run id.
    """
    st = store if isinstance(store, RunStore) else RunStore(store)
    frame = (result.to_pandas() if frame is None else frame).reset_index()
    meta = dict(getattr(result, "meta", {}) or {})
    if params is not None:
        meta["parameters"] = params.as_dict() if hasattr(params, "as_dict") else dict(params)
    m = dict(result.metrics if metrics is None else metrics)
    return st.save(frame, kind, meta, m, getattr(result, "events", None))
