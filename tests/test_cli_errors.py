"""Errors before work (issue 16): every output path checked first, one line naming the
option, the path and the problem, exit 2; file messages that name the file and the option;
``--json`` errors as JSON on stderr; a diverged run's exit status; duplicate list entries."""

from __future__ import annotations

import json
import os

import pytest

from looplab.cli import options as opt

SHORT = ("--duration", "6", "--backend", "python")


@pytest.fixture
def files(tmp_path):
    f = tmp_path / "somefile.txt"
    f.write_text("x")
    return tmp_path, f


def _one_line(err: str) -> str:
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert "Traceback" not in err
    return lines[0]


@pytest.mark.parametrize(
    "argv, needles",
    [
        (["birotor", "simulate", "--save-trace", "/nonexistent/dir/t.csv"], ["--save-trace", "does not exist"]),
        (["birotor", "simulate", "--plot", "{f}/p.png"], ["--plot", "is a file, not a folder"]),
        (["birotor", "simulate", "--plot", "/nonexistent/dir/p.png"], ["--plot", "/nonexistent/dir", "does not exist"]),
        (["birotor", "simulate", "--plot", "p.jpgx"], ["--plot", "'.jpgx' is not supported", ".png"]),
        (["birotor", "simulate", "--plot", "{d}"], ["--plot", "is a folder"]),
        (["simulate", "wood-berry", "--plot", "p.txt"], ["--plot", "'.txt'"]),
        (["simulate", "wood-berry", "--save-trace", "/nonexistent/t.csv"], ["--save-trace", "does not exist"]),
        (["reproduce", "birotor", "--out", "{f}"], ["--out", "exists and is not a folder"]),
        (["reproduce", "all", "--out", "{f}"], ["--out", "exists and is not a folder"]),
        (["reproduce", "ch06", "--out", "{f}/sub"], ["--out", "is a file"]),
        (["export", "circuitpython", "-o", "/nonexistent/dir/code.py"], ["-o", "does not exist"]),
        (["identify", "synthetic", "ramp", "-o", "/nonexistent/dir/r.csv"], ["-o", "does not exist"]),
        (["runs", "export", "abc", "-o", "/nonexistent/x.csv"], ["-o", "does not exist"]),
        (["compare", "a", "b", "--plot", "p.jpgx"], ["--plot", "'.jpgx'"]),
        (["analyze", "wood-berry", "--plot", "{f}/p.png"], ["--plot", "is a file, not a folder"]),
    ],
)
def test_output_paths_fail_before_work(cli, files, argv, needles):
    d, f = files
    argv = [a.format(f=f, d=d) for a in argv]
    rc, out, err = cli(*argv, *(SHORT if argv[:2] == ["birotor", "simulate"] else ()))
    assert rc == 2, (out, err)
    line = _one_line(err)
    for n in needles:
        assert n in line, line
    assert ".tmp" not in line  # never an internal temporary file's name


def test_identify_and_export_o_do_not_name_the_tmp_file(cli, tmp_path):
    ramp = tmp_path / "ramp.csv"
    assert cli("identify", "synthetic", "ramp", "-o", ramp, "--duration", "20", "--backend", "python")[0] == 0
    rc, _, err = cli("identify", "static", ramp, "-o", "/nonexistent/dir/rig.toml")
    assert rc == 2 and "-o '/nonexistent/dir/rig.toml'" in _one_line(err)


def test_file_messages_name_the_file_and_the_option(cli, tmp_path):
    # a folder given as the rig log: not "no such file"
    rc, _, err = cli("identify", "static", tmp_path)
    assert rc == 2 and "is a folder" in _one_line(err) and str(tmp_path) in err
    # a non-UTF-8 CSV: the file's name and what to do, not a bare codec error
    bad = tmp_path / "latin1.csv"
    bad.write_bytes("time,u,alpha\n0,0,1\n# caf\xe9\n".encode("latin-1"))
    rc, _, err = cli("identify", "static", bad)
    line = _one_line(err)
    assert rc == 2 and str(bad) in line and "UTF-8" in line
    # --static missing: blamed on --static, not on --params
    steps = tmp_path / "steps.csv"
    steps.write_text("time,u,alpha\n" + "".join(f"{i * 0.016},0,0\n" for i in range(30)))
    rc, _, err = cli("identify", "dynamic", steps, "--static", tmp_path / "nosuch.toml")
    line = _one_line(err)
    assert rc == 2 and line.count("--static") == 1 and "--params" not in line and "nosuch.toml" in line
    # a TOML value error names the file
    toml = tmp_path / "bad.toml"
    toml.write_text("[birotor]\ntheta = -1.0\n")
    rc, _, err = cli("birotor", "simulate", "--params", toml, *SHORT)
    line = _one_line(err)
    assert rc == 2 and str(toml) in line and "--params" in line and "theta" in line


def test_json_errors_are_json_on_stderr(cli, tmp_path):
    rc, out, err = cli("birotor", "simulate", "--plot", "p.jpgx", "--json", *SHORT)
    assert rc == 2 and out == ""
    rec = json.loads(err)
    assert rec["field"] == "--plot" and rec["value"] == "p.jpgx" and "not supported" in rec["error"]
    rc, out, err = cli("birotor", "simulate", "--lambda", "-1", "--json")
    rec = json.loads(err)
    assert rc == 2 and rec["field"] == "--lambda" and rec["value"] == "-1"
    rc, out, err = cli("identify", "static", tmp_path, "--json")
    rec = json.loads(err)
    assert rc == 2 and rec["field"] == "rig log" and rec["value"] == str(tmp_path)
    # without --json: the one line stays text
    rc, _, err = cli("birotor", "simulate", "--lambda", "-1")
    assert rc == 2 and err.startswith("looplab: error:")


def _help(capsys, *argv) -> str:
    from looplab.cli.main import main

    capsys.readouterr()
    with pytest.raises(SystemExit):
        main([*argv, "--help"])
    return " ".join(capsys.readouterr().out.split())


def test_duplicate_lambdas_are_rejected_and_the_help_says_so(cli, capsys):
    rc, _, err = cli("birotor", "sweep", "--lambdas", "2,2", "--seeds", "1", *SHORT)
    assert rc == 2 and "listed twice" in _one_line(err)
    assert opt.lambda_list("2,2.25") == [2.0, 2.25]
    assert "each once" in _help(capsys, "birotor", "sweep")


def test_the_default_lambda_is_one_value():
    from looplab.cli.main import build_parser

    def default(*argv):
        return build_parser(list(argv)).parse_args(list(argv)).lam

    assert default("birotor", "simulate") == 2.25
    assert default("export", "circuitpython", "-o", "x.py") == 2.25
    assert default("hil", "run", "--port", "x") == 2.25
    assert default("hil", "bench") == 2.25


def test_diverged_runs_exit_3_and_the_help_says_so(cli, capsys):
    rc, out, _ = cli(
        "birotor",
        "simulate",
        "--actuator",
        "lag",
        "--set",
        "tau=0.2",
        "--duration",
        "12",
        "--backend",
        "python",
        "--json",
    )
    assert rc == 3 and json.loads(out)["status"] == "diverged"
    assert "3 the run diverged" in _help(capsys, "birotor", "simulate")
    assert "3 the run diverged" in _help(capsys, "simulate")


def test_reproduce_help_text(capsys):
    text = _help(capsys, "reproduce")
    assert "default: the target's own, results/TARGET" in text
    assert "report.html where the study writes one" in text and "index.html" in text
    assert "default results/birotor" not in text


def test_scaled_parameters_say_so_in_their_source():
    from looplab.plants.birotor.model import TABLE2

    p = TABLE2.scaled(theta=1.25)
    assert p.theta == pytest.approx(1.25 * TABLE2.theta)
    assert p.source != TABLE2.source and "theta x 1.25" in p.source
    assert TABLE2.scaled().source == TABLE2.source


def test_simulate_is_documented():
    from looplab.plants.birotor.setup import simulate

    doc = simulate.__doc__
    for word in ("backend", "Returns", "SystemResult", "numba", "python", "seed"):
        assert word in doc, word


def test_output_checker_directly(tmp_path):
    opt.check_output(str(tmp_path / "new" / "deeper"), "--out", kind="dir")  # made now, before the work
    assert (tmp_path / "new" / "deeper").is_dir()
    if os.path.isdir("/proc/self"):  # a folder os.access calls writable for root, which refuses a mkdir
        with pytest.raises(opt.OptionError, match="cannot be made"):
            opt.check_output("/proc/looplab-out", "--out", kind="dir")
    opt.check_output(str(tmp_path / "a.png"), "--plot", kind="figure")
    with pytest.raises(ValueError, match="no suffix"):
        opt.check_output(str(tmp_path / "a"), "--plot", kind="figure")
    with pytest.raises(opt.OptionError) as e:
        opt.check_output("/nonexistent/x.csv", "--save-trace")
    assert e.value.field == "--save-trace" and e.value.value == "/nonexistent/x.csv"
    import matplotlib.pyplot as plt

    supported = {"." + k for k in plt.figure().canvas.get_supported_filetypes()}
    assert set(opt.FIGURE_SUFFIXES) <= supported


def test_reproduce_only_is_checked_before_work(cli):
    rc, _, err = cli("reproduce", "all", "--only", "birotor,nosuch")
    assert rc == 2 and "'nosuch' is not a target" in _one_line(err)
    rc, _, err = cli("reproduce", "all", "--only", "birotor,birotor")
    assert rc == 2 and "each target once" in _one_line(err)
    rc, _, err = cli("reproduce", "birotor", "--only", "birotor")
    assert rc == 2 and "only with the target 'all'" in _one_line(err)
