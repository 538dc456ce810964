"""Shared test helpers: run the CLI in-process, and a quick scenario."""

from __future__ import annotations

import json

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
