"""Issue 26, items 11 and 12: ``--json`` errors name their field and value; the small
surprises of a newcomer's first hour (two default seeds, an unstable plant under a
step-response rule, the scenario list, the all-diverged robustness cell, where a plot went,
the chapter-7 column, the PATH the tutorials assume)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

PY = ("--backend", "python")


def _record(err: str) -> dict:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    return json.loads(lines[0])


# -- item 11: {"error", "field", "value"} ----------------------------------------------------


def test_csv_errors_name_the_file_and_where(cli, tmp_path):
    bad = tmp_path / "ramp.csv"
    bad.write_text("time,u\n0,1\n")
    for argv in (("identify", "static", bad), ("identify", "dynamic", bad)):
        rc, out, err = cli(*argv, "--json")
        rec = _record(err)
        assert rc == 2 and out == ""
        assert rec["field"] == "rig log" and rec["value"] == str(bad), rec
        assert "missing column 'alpha'" in rec["error"]
    bad.write_text("time,u,alpha\n" + "".join(f"{i},0,0\n" for i in range(9)) + "9,0,x\n")
    rec = _record(cli("identify", "static", bad, "--json")[2])
    assert rec["field"] == "rig log" and rec["value"] == str(bad) and "line 11" in rec["error"]
    # a board log without the columns `runs import` needs
    rc, _, err = cli("runs", "import", bad, "--store", tmp_path / "store", "--json")
    rec = _record(err)
    assert rc == 2 and rec["field"] == "log" and rec["value"] == str(bad), rec


def test_other_file_errors_name_their_option(cli, tmp_path):
    bad = tmp_path / "inf.csv"
    bad.write_text("a,b\n1,x\n")
    rc, _, err = cli("bsm1", "simulate", "--influent", "storm", "--influent-file", bad, "--json", *PY)
    rec = _record(err)
    assert rc == 2 and rec["field"] == "--influent-file" and rec["value"] == str(bad), rec
    rc, _, err = cli("simulate", tmp_path / "nosuch.toml", "--json", *PY)
    rec = _record(err)
    assert rc == 2 and rec["field"] == "plant" and rec["value"] == str(tmp_path / "nosuch.toml"), rec


def test_set_errors_carry_the_name_given(cli):
    rec = _record(cli("simulate", "wood-berry", "--set", "nosuch=3", "--json")[2])
    assert rec["field"] == "--set" and rec["value"] == "nosuch", rec
    rec = _record(cli("simulate", "wood-berry", "--set", "kp=1", "--set", "kp=2", "--json")[2])
    assert rec["field"] == "--set" and rec["value"] == "kp", rec
    # the birotor's own command says the same
    rec = _record(cli("birotor", "simulate", "--set", "nosuch=3", "--json")[2])
    assert rec["field"] == "--set" and rec["value"] == "nosuch", rec


def test_error_record_fills_what_the_message_names():
    from looplab.cli.options import error_record

    assert error_record("--vary kp: also given by --set or another --vary") == {
        "error": "--vary kp: also given by --set or another --vary",
        "field": "--vary",
        "value": "kp",
    }
    rec = error_record("plant 'nosuch': not registered (registered: birotor)")
    assert rec["field"] == "plant" and rec["value"] == "nosuch"
    rec = error_record("T=-1.0: must be > 0")
    assert rec["field"] == "T" and rec["value"] == "-1.0"


# -- item 12 ---------------------------------------------------------------------------------


def test_both_birotor_commands_default_to_the_same_seed(cli_json):
    own = cli_json("birotor", "simulate", "--duration", "20", *PY)
    reg = cli_json("simulate", "birotor", "--set", "duration=20", *PY)
    assert own["seed"] == reg["seed"] == 1  # seed 1: the Eq. 24 case the docs quote (38.995 deg s)
    assert own["iae_5_85"] == reg["iae"]


def test_an_unstable_plant_under_a_step_response_rule(cli):
    rc, _, err = cli("tune", "pid", "--plant", "tf: 1/(s-1)", "--rule", "zn")
    line = err.strip()
    assert rc == 2 and len(line.splitlines()) == 1
    assert "unstable" in line and "s = 1" in line and "zn" in line and "stable plant" in line
    assert "T=-1" not in line
    # a stable plant still tunes
    rc, _out, err = cli("tune", "pid", "--plant", "tf: 1/(s+1)^3", "--rule", "zn")
    assert rc == 0, err


def test_an_unknown_scenario_lists_the_allowed(cli):
    rc, _, err = cli("simulate", "wood-berry", "--scenario", "nope", *PY)
    assert rc == 2 and "allowed: default" in err and "has default" not in err
    rc, _, err = cli("simulate", "bsm1", "--scenario", "nope", *PY)
    assert rc == 2 and "allowed: default, " in err


def test_all_diverged_robustness_cells_are_readable(cli):
    # the lag reading diverges at tau x 2.5 (tests/test_cli.py): that cell has no mean
    rc, text, err = cli("birotor", "robustness", "--seeds", "1", "--actuator", "lag", "--duration", "12", *PY)
    assert rc == 0, err
    row = next(ln for ln in text.splitlines() if "tau x2.5" in ln)
    assert "- +- -" not in row and "div." not in row
    assert "diverged 1/1 (first at 9.9 s)" in row


def test_simulate_says_where_the_files_went(cli, tmp_path):
    png, csv = tmp_path / "wb.png", tmp_path / "wb.csv"
    rc, text, err = cli("simulate", "wood-berry", "--plot", png, "--save-trace", csv, *PY)
    assert rc == 0, err
    assert png.is_file() and csv.is_file()
    assert f"plot: {png}" in text and f"trace: {csv}" in text


def test_the_chapter7_column_is_a_registered_plant(cli, cli_json):
    rc, text, _ = cli("list")
    assert rc == 0 and "wood-berry-ch07" in text
    d = cli_json("list", "wood-berry-ch07")
    par = {p["name"]: p["default"] for p in d["parameters"]}
    # book ch. 7, Eq. 53: P12 = 18.9 e^-3s/(1 + 21 s), P22 = 19.4 e^-3s/(1 + 14.4 s) (signs changed)
    assert par["k12"] == 18.9 and par["k22"] == 19.4 and par["k11"] == 12.8
    # its second column is Wood-Berry's times -1, so the BLT PI with the second loop's sign
    # changed closes the same loop: the same outputs, the same IAE
    ch07 = cli_json("simulate", "wood-berry-ch07", *PY)
    wb = cli_json("simulate", "wood-berry", *PY)
    assert ch07["status"] == "ok" and ch07["settings"]["kp"] == [0.375, 0.075]
    for y in ("xD", "xB"):
        assert ch07["outputs"][y]["iae"] == pytest.approx(wb["outputs"][y]["iae"], rel=1e-9)
    # tune multiloop reads the same registered plant
    ml = cli_json("tune", "multiloop", "--plant", "wood-berry-ch07", "--method", "blt")
    assert ml["k_c"][1] > 0


TUTORIALS = sorted((Path(__file__).resolve().parents[1] / "docs" / "tutorials").glob("*.md"))


@pytest.mark.parametrize("path", TUTORIALS, ids=[p.name for p in TUTORIALS])
def test_tutorials_say_where_looplab_comes_from(path):
    text = path.read_text()
    assert "source .venv/bin/activate" in text and "PATH" in text, path.name
