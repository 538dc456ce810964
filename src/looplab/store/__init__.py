"""A store of runs: Parquet traces indexed in SQLite (``docs/runs.md``)."""

from .runs import KINDS, RunStore, default_root, git_revision, save_result

__all__ = ["KINDS", "RunStore", "default_root", "git_revision", "save_result"]
