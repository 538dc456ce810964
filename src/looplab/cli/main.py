"""The ``looplab`` command line.

Every command is a function ``handler(args) -> (payload, text)``: ``payload`` is what
``--json`` prints, ``text`` what a person reads. Command groups live in their own modules
(``cli/*.py``), each with ``register(subparsers, common)``. Bad input raises
``ValueError`` (or :class:`CLIError`) and becomes one line on stderr with exit code 2.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import json
import sys

from ..core.jsonable import to_jsonable

# (group, module, commands): group None registers top-level commands; ``commands`` names
# the (sub)commands the module registers, so that a command line imports only the module
# it runs (start-up time: the others pull in scipy.stats, scipy.optimize, ...); None:
# not known before import (always imported unless the command line names another module's)
MODULES = (
    (None, "looplab.cli.systems", ("list", "simulate", "sweep")),
    ("birotor", "looplab.cli.birotor", ("simulate", "sweep", "robustness")),
    ("birotor", "looplab.cli.tune", ("tune",)),
    (None, "looplab.cli.reproduce", ("reproduce",)),
    ("identify", "looplab.cli.identify", ("static", "dynamic", "synthetic", "fit")),
    (None, "looplab.cli.export", ("export",)),
    ("hil", "looplab.cli.hil", ("serve", "run", "bench")),
    (None, "looplab.cli.runs", ("runs", "compare")),
    ("tune", "looplab.cli.tuning", ("pid", "multiloop", "robust")),
    (None, "looplab.cli.analyze", ("analyze",)),
)
# A plant folder with a ``cli.py`` (``register(subparsers, common)`` and a one-line ``HELP``)
# adds the command group ``looplab <folder>`` (``plants/bsm1/cli.py`` -> ``looplab bsm1 ...``):
# found by its file, so that listing the groups imports nothing.


def plant_groups() -> tuple:
    """The MODULES entries of the plant folders that carry a ``cli.py``."""
    import os

    root = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "plants")
    found = []
    for name in sorted(os.listdir(root)):
        if os.path.isfile(os.path.join(root, name, "cli.py")) and name not in {g for g, _, _ in MODULES}:
            found.append((name.replace("_", "-"), f"looplab.plants.{name}.cli", None))
    return tuple(found)


GROUP_HELP = {
    "birotor": "the double-rotor testbed: simulate, sweep, robustness, tune",
    "identify": "identify a plant from measurements",
    "hil": "hardware in the loop over a serial link",
    "tune": "PID tuning rules, multi-loop designs and robust tuning over uncertainty, for any plant",
}


class CLIError(ValueError):
    """Bad input: reported as one line, exit code 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2 (argparse prints usage first otherwise)
        raise CLIError(f"{self.prog}: {message}")


def modules_for(argv) -> list[tuple]:
    """The entries of MODULES that parsing ``argv`` needs: the one that declares its
    command (and subcommand), else all of them (help, an unknown command: the full list)."""
    cmd = argv[0] if argv else None
    sub = argv[1] if len(argv) > 1 else None
    every = MODULES + plant_groups()
    groups = {g for g, _, _ in every if g is not None}
    if cmd in groups:
        mine = [e for e in every if e[0] == cmd]
        named = [e for e in mine if e[2] is not None and sub in e[2]]
        return named or mine
    named = [e for e in MODULES if e[0] is None and e[2] is not None and cmd in e[2]]
    return named or list(every)


def build_parser(argv=None) -> argparse.ArgumentParser:
    """The command line's parser: every command, or (``argv`` given) the commands that
    parsing ``argv`` needs (:func:`modules_for`)."""
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--json", action="store_true", help="print machine-readable JSON")
    top = _Parser(prog="looplab", description="Design, simulate, tune, identify and deploy tracking controllers.")
    from .. import __version__

    top.add_argument("--version", action="version", version=f"looplab {__version__}")
    sub = top.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    groups = {}
    for group, modname, _ in MODULES + plant_groups() if argv is None else modules_for(argv):
        if importlib.util.find_spec(modname) is None:
            continue
        mod = importlib.import_module(modname)
        if group is None:
            mod.register(sub, common)
            continue
        if group not in groups:
            gp = sub.add_parser(group, help=GROUP_HELP.get(group) or getattr(mod, "HELP", group))
            groups[group] = gp.add_subparsers(dest="subcommand", metavar="SUBCOMMAND", parser_class=_Parser)
            gp.set_defaults(_group_parser=gp)
        mod.register(groups[group], common)
    return top


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    from ..core import interrupt

    # Ctrl-C: exit 130 with one line, also when it lands inside a compile or while worker
    # processes run (core/interrupt.py says why KeyboardInterrupt alone is not enough)
    message = json.dumps({"error": "interrupted", "field": None, "value": None}) if "--json" in argv else None
    from ..core import kernel

    if "--json" not in argv and sys.stderr.isatty():  # a person at a terminal: say why it waits
        kernel.COMPILE_NOTICE = lambda text: print(f"looplab: {text}", file=sys.stderr, flush=True)
    from ..core import progress

    progress.enable("--json" not in argv and sys.stderr.isatty())  # bars over long batches (core/progress.py)
    with interrupt.handling(message or "looplab: interrupted"):
        try:
            return _main(argv)
        except KeyboardInterrupt:
            interrupt.unwound()
            return interrupt.EXIT_STATUS


def _main(argv) -> int:
    try:
        parser = build_parser(argv)
        args = parser.parse_args(argv)
        func = getattr(args, "func", None)
        if func is None:
            (getattr(args, "_group_parser", None) or parser).print_help()
            return 2
        payload, text = func(args)
    except (CLIError, ValueError, FileNotFoundError) as exc:
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        if "--json" in argv:  # {"error", "field", "value"} on stderr for a program to read
            from .options import error_record

            print(json.dumps(error_record(msg, exc)), file=sys.stderr)
        else:
            print(f"looplab: error: {msg}", file=sys.stderr)
        return 2
    from ..core.interrupt import check

    check()  # an interrupt swallowed inside a compile: nothing printed as if the run had ended
    try:
        if getattr(args, "json", False):
            print(json.dumps(to_jsonable(payload), indent=2))
        elif text:
            print(text)
        sys.stdout.flush()
    except BrokenPipeError:  # the reader left (``looplab list | head``): not an error of ours
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    return int(payload.get("exit_code", 0)) if isinstance(payload, dict) else 0


if __name__ == "__main__":
    raise SystemExit(main())
