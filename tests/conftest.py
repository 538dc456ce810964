"""Shared test helpers: run the CLI in-process, and a quick scenario."""

from __future__ import annotations

import json
import os

# The suite compiles its kernels without numba's IR inlining (looplab.core.kernel.compiled):
# the same arithmetic in the same order, so the same bits (every backend test still compares
# compiled with interpreted), at about half the compile time of a cold cache, which is most of
# the suite's time on a clean machine. What users run, inlined, is checked by tests/test_cache.py's
# child processes (the flagship's single run and batch, compiled and loaded from the cache),
# `make run` (Eq. 24 and the claims table) and `make bench`. Set LOOPLAB_INLINE=1 to test that way.
os.environ.setdefault("LOOPLAB_INLINE", "0")
# An interpreted first run (--backend auto) leaves a detached compile behind it at exit
# (looplab.engine.auto): not from the suite, whose processes would outlive it; tests/test_first_run.py
# turns it on for its own child and waits for it.
os.environ.setdefault("LOOPLAB_BACKGROUND_COMPILE", "0")

import pytest

from looplab.cli.main import main


@pytest.fixture
def cli(capsys):
    """``cli(*argv) -> (exit code, stdout, stderr)``; the CLI runs in this process."""

    def run(*argv):
        capsys.readouterr()  # drop anything printed before
        rc = main([str(a) for a in argv])
        out, err = capsys.readouterr()
        return rc, out, err

    return run


@pytest.fixture
def cli_json(cli):
    """``cli_json(*argv) -> payload``: the command must succeed and print JSON."""

    def run(*argv):
        rc, out, err = cli(*argv, "--json")
        assert rc == 0, err
        return json.loads(out)

    return run
