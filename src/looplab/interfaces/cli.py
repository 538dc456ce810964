"""The ``looplab`` command line.

Every command is a function ``handler(args) -> (payload, text)``: ``payload`` is what
``--json`` prints, ``text`` what a person reads. Command groups live in their own modules
(``cli_*.py``), each with ``register(subparsers, common)``. Bad input raises
``ValueError`` (or :class:`CLIError`) and becomes one line on stderr with exit code 2.
"""
from __future__ import annotations

import argparse
import importlib
import importlib.util
import json
import sys

from .._json import to_jsonable

# (group, module): group None registers top-level commands
MODULES = (
    (None, "looplab.interfaces.cli_models"),
    ("birotor", "looplab.interfaces.cli_birotor"),
    ("birotor", "looplab.interfaces.cli_tune"),
    (None, "looplab.interfaces.cli_reproduce"),
    ("identify", "looplab.interfaces.cli_identify"),
    (None, "looplab.interfaces.cli_export"),
    ("hil", "looplab.interfaces.cli_hil"),
    (None, "looplab.interfaces.cli_runs"),
)
GROUP_HELP = {
    "birotor": "the double-rotor testbed: simulate, sweep, robustness, tune",
    "identify": "identify a plant from measurements",
    "hil": "hardware in the loop over a serial link",
}


class CLIError(ValueError):
    """Bad input: reported as one line, exit code 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2 (argparse prints usage first otherwise)
        raise CLIError(f"{self.prog}: {message}")


def build_parser() -> argparse.ArgumentParser:
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--json", action="store_true", help="print machine-readable JSON")
    top = _Parser(prog="looplab", description="Design, simulate, tune, identify and deploy tracking controllers.")
    from .. import __version__

    top.add_argument("--version", action="version", version=f"looplab {__version__}")
    sub = top.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    groups = {}
    for group, modname in MODULES:
        if importlib.util.find_spec(modname) is None:
            continue
        mod = importlib.import_module(modname)
        if group is None:
            mod.register(sub, common)
            continue
        if group not in groups:
            gp = sub.add_parser(group, help=GROUP_HELP.get(group, group))
            groups[group] = gp.add_subparsers(dest="subcommand", metavar="SUBCOMMAND", parser_class=_Parser)
            gp.set_defaults(_group_parser=gp)
        mod.register(groups[group], common)
    return top


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        func = getattr(args, "func", None)
        if func is None:
            (getattr(args, "_group_parser", None) or parser).print_help()
            return 2
        payload, text = func(args)
    except (CLIError, ValueError, FileNotFoundError) as exc:
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        print(f"looplab: error: {msg}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("looplab: interrupted", file=sys.stderr)
        return 130
    if getattr(args, "json", False):
        print(json.dumps(to_jsonable(payload), indent=2))
    elif text:
        print(text)
    return int(payload.get("exit_code", 0)) if isinstance(payload, dict) else 0


if __name__ == "__main__":
    raise SystemExit(main())
