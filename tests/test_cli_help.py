"""Every option of every command is described, with its default (issue 26, item 8), and
``looplab list PLANT`` shows what ``simulate PLANT --set`` takes: the plant's parameters with
their defaults, units and bounds, its controllers and its scenarios."""

from __future__ import annotations

import argparse
import json

import pytest

from looplab.cli.main import build_parser


def _walk(parser, path=()):
    """(command path, action, parser) of every argument of every (sub)command."""
    for a in parser._actions:
        if isinstance(a, argparse._SubParsersAction):
            for name, sub in a.choices.items():
                yield from _walk(sub, (*path, name))
        elif not isinstance(a, (argparse._HelpAction, argparse._VersionAction)):
            yield path, a, parser


def _every():
    return list(_walk(build_parser()))


def _help_text(a, parser) -> str:
    """The help as ``--help`` prints it (``%(default)s`` expanded)."""
    if a.help in (None, argparse.SUPPRESS):
        return a.help or ""
    return parser._get_formatter()._expand_help(a)


def test_the_walk_sees_every_command():
    paths = {" ".join(p) for p, _, _ in _every()}
    for cmd in ("birotor simulate", "hil run", "hil bench", "bsm1 simulate", "runs import", "identify synthetic"):
        assert cmd in paths, cmd
    assert len(_every()) > 250


def test_every_option_has_a_help_text():
    empty = [
        f"{' '.join(p)} {'/'.join(a.option_strings) or a.dest}"
        for p, a, _ in _every()
        if not (a.help and a.help.strip())
    ]
    assert empty == []


def _shown(text: str, default) -> bool:
    cands = {str(default)}
    if isinstance(default, float):
        cands |= {f"{default:g}", repr(default)}
    if isinstance(default, (list, tuple)):
        cands.add(",".join(f"{v:g}" if isinstance(v, float) else str(v) for v in default))
    return "default" in text.lower() or any(c in text for c in cands)


def test_every_default_is_shown():
    """An option that has a default (not None, not a flag) says what it is."""
    hidden = []
    for p, a, parser in _every():
        if isinstance(a, (argparse._StoreTrueAction, argparse._StoreFalseAction)) or a.help == argparse.SUPPRESS:
            continue
        if a.default in (None, argparse.SUPPRESS, "", []) or not a.option_strings:
            continue
        if not _shown(_help_text(a, parser), a.default):
            hidden.append(f"{' '.join(p)} {a.option_strings[0]} (default {a.default!r})")
    assert hidden == []


@pytest.mark.parametrize(
    ("path", "option", "words"),
    [
        (("birotor", "simulate"), "--controller", ["ctc", "pid-ff", "smc"]),
        (("hil", "run"), "--baud", ["115200", "bit/s"]),
        (("hil", "run"), "--fault-seed", ["seed"]),
        (("hil", "bench"), "--lambda", ["1/s", "2.25"]),
        (("hil", "bench"), "--duration", [" s", "85"]),
        (("hil", "bench"), "--grace", ["period", "0.5"]),
        (("bsm1", "simulate"), "--days", ["days", "14"]),
        (("runs", "import"), "--lambda", ["1/s"]),
        (("identify", "synthetic"), "-o", ["CSV"]),
    ],
)
def test_the_options_the_issue_names(path, option, words):
    found = [(a, par) for p, a, par in _every() if p == path and option in a.option_strings]
    assert len(found) == 1
    text = _help_text(*found[0])
    for w in words:
        assert w in text, (path, option, w, text)


def test_simulate_help_points_at_list_plant(capsys):
    from looplab.cli.main import main

    with pytest.raises(SystemExit):
        main(["simulate", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "looplab list PLANT" in text


# -- looplab list PLANT -----------------------------------------------------------------------


def _allowed_settings(cli, plant, *extra) -> set:
    """The names ``simulate PLANT --set`` accepts, as its own error message lists them."""
    rc, _, err = cli("simulate", plant, "--set", "nosuch=1", *extra)
    assert rc == 2
    allowed = err.split("(allowed: ", 1)[1].rsplit(")", 1)[0]
    return {n.strip() for n in allowed.split(",")}


def test_list_plant_shows_every_name_simulate_takes(cli):
    rc, out, err = cli("list", "wood-berry", "--json")
    assert rc == 0, err
    d = json.loads(out)
    listed = {p["name"] for p in d["parameters"]} | set(d["controller"]["settings"]) | set(d["scenario"]["fields"])
    assert _allowed_settings(cli, "wood-berry") <= listed
    assert d["controller"]["name"] == "pi" and d["default_controller"] == "pi"
    # Luyben's BLT settings, as the plant's docstring gives them: kc = (0.375, -0.075)
    assert d["controller"]["settings"]["kp"]["default"] == [0.375, -0.075]
    assert {"pi", "pid", "mimo-pi"} <= set(d["controllers"])
    assert d["scenarios"][0] == "default"
    # another controller's settings
    rc, out, _ = cli("list", "wood-berry", "--controller", "pid", "--json")
    assert rc == 0 and "kd" in json.loads(out)["controller"]["settings"]


def test_list_plant_gives_defaults_units_and_bounds(cli):
    rc, out, err = cli("list", "birotor", "--json")
    assert rc == 0, err
    d = json.loads(out)
    par = {p["name"]: p for p in d["parameters"]}
    # Table 2 of the paper: Theta = 0.0294 kg m^2, tau = 0.08 s, A = 2296.2 N/s
    assert par["theta"]["default"] == 0.0294 and par["theta"]["unit"] == "kg m^2"
    assert par["tau"]["default"] == 0.08 and par["tau"]["unit"] == "s"
    assert par["theta"]["bounds"] == "> 0" and par["tau"]["bounds"] == ">= 0"
    assert "delay" in par["actuator"]["bounds"] and "lag" in par["actuator"]["bounds"]
    assert {"ctc", "smc"} <= set(d["controllers"]) and d["default_controller"] == "ctc"
    assert _allowed_settings(cli, "birotor") <= set(par) | set(d["controller"]["settings"]) | set(
        d["scenario"]["fields"]
    )
    rc, text, _ = cli("list", "birotor")
    assert rc == 0
    line = next(ln for ln in text.splitlines() if ln.split()[:1] == ["theta"])
    assert "0.0294" in line and "kg m^2" in line and "> 0" in line
    assert "controllers" in text and "scenarios" in text


def test_list_of_an_unknown_plant_is_one_line(cli):
    rc, out, err = cli("list", "nosuch")
    assert rc == 2 and out == "" and len(err.strip().splitlines()) == 1 and "wood-berry" in err
