"""Option parsing shared by the command modules: ``--set NAME=VALUE``, lambda lists,
``--params FILE`` and checked numbers.

The ``type=`` functions raise :class:`argparse.ArgumentTypeError`, which argparse reports
as ``argument --opt: <message>``; the CLI turns that into one line and exit code 2.
Each message names the value and what is allowed.
"""

from __future__ import annotations

import argparse
import math
import os
import re
from typing import TYPE_CHECKING

# the birotor's model is imported where an option needs it, not here: the generic commands
# (``looplab simulate wood-berry``) read this module's path and output checks and would
# otherwise import the whole birotor package (~20 ms of their start)
if TYPE_CHECKING:
    from ..plants.birotor.model import BirotorParams

#: scenario (sensor and run) names that ``--set`` accepts besides the plant's
SCENARIO_SET_NAMES = ("sigma", "oversample", "quantization", "alpha0", "t_control")
_INT_NAMES = ("oversample",)
_STR_NAMES = ("actuator",)


def set_names() -> tuple[str, ...]:
    """The names ``--set`` accepts: the birotor's parameters, then :data:`SCENARIO_SET_NAMES`."""
    from ..plants.birotor.model import PARAM_NAMES

    return tuple(PARAM_NAMES) + SCENARIO_SET_NAMES


def __getattr__(name: str):
    if name == "SET_NAMES":  # ``options.SET_NAMES``, as before: the birotor's model, imported now
        return set_names()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _number(text: str, what: str | None = None) -> float:
    shown = repr(text) if what is None else f"{what}={text!r}"
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{shown} is not a number") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"{shown} is not allowed: must be a finite number")
    return v


def finite_float(text: str) -> float:
    """A finite number (no NaN, no inf)."""
    return _number(text)


def positive_float(text: str) -> float:
    """A finite number > 0."""
    v = _number(text)
    if v <= 0:
        raise argparse.ArgumentTypeError(f"{text!r} is not allowed: must be a finite number > 0")
    return v


def nonneg_float(text: str) -> float:
    """A finite number >= 0."""
    v = _number(text)
    if v < 0:
        raise argparse.ArgumentTypeError(f"{text!r} is not allowed: must be a finite number >= 0")
    return v


def _whole_at_least(text: str, lo: int) -> int:
    what = f"a whole number >= {lo}"
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not allowed: must be {what}") from None
    if v < lo:
        raise argparse.ArgumentTypeError(f"{text!r} is not allowed: must be {what}")
    return v


def positive_int(text: str) -> int:
    """A whole number >= 1."""
    return _whole_at_least(text, 1)


def nonneg_int(text: str) -> int:
    """A whole number >= 0 (e.g. a seed)."""
    return _whole_at_least(text, 0)


def lambda_list(text: str) -> list[float]:
    """``"1.75,2,2.25"`` -> [1.75, 2.0, 2.25]; each a finite number > 0, each once (a value
    listed twice is an error: it would print the same row twice)."""
    items = [s.strip() for s in text.split(",")]
    if not text.strip() or any(not s for s in items):
        raise argparse.ArgumentTypeError(f"{text!r} does not parse: give comma-separated numbers > 0, e.g. 1.75,2,2.25")
    out = []
    for s in items:
        try:
            v = float(s)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"{text!r} does not parse: {s!r} is not a number; give comma-separated numbers > 0"
            ) from None
        if not (math.isfinite(v) and v > 0):
            raise argparse.ArgumentTypeError(f"{text!r}: Lambda={s} is not allowed; each must be a finite number > 0")
        if v in out:
            raise argparse.ArgumentTypeError(f"{text!r}: Lambda={s} is listed twice; give each value once")
        out.append(v)
    return out


def assignment(text: str, names=None) -> tuple[str, object]:
    """``"theta=0.03"`` (or ``"plant.theta=0.03"``) -> ("theta", 0.03), checked against ``names``.

    ``actuator`` takes a word (one of :data:`looplab.plants.birotor.model.ACTUATORS`),
    ``oversample`` a whole number, every other name a finite number (``names``: default
    :func:`set_names`)."""
    from ..plants.birotor.model import ACTUATORS, PARAM_NAMES

    names = set_names() if names is None else names
    name, sep, value = text.partition("=")
    name, value = name.strip(), value.strip()
    if not sep or not name or not value:
        raise argparse.ArgumentTypeError(f"{text!r}: expected NAME=VALUE, e.g. theta=0.03")
    # qualified as the generic commands take them: plant.theta, scenario.sigma
    role, dot, rest = name.partition(".")
    if dot and ((role == "plant" and rest in PARAM_NAMES) or (role == "scenario" and rest in SCENARIO_SET_NAMES)):
        name = rest
    if name not in names:
        raise argparse.ArgumentTypeError(f"unknown parameter {name!r}; allowed: {', '.join(names)}")
    if name in _STR_NAMES:
        if value not in ACTUATORS:
            raise argparse.ArgumentTypeError(f"{name}={value!r}: allowed {', '.join(ACTUATORS)}")
        return name, value
    if name in _INT_NAMES:
        try:
            iv = int(value)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name}={value!r}: must be a whole number >= 1") from None
        if iv < 1:
            raise argparse.ArgumentTypeError(f"{name}={value!r}: must be a whole number >= 1")
        return name, iv
    return name, _number(value, name)


def split_assignments(pairs) -> tuple[dict, dict]:
    """(plant changes, scenario changes) of a list of ``assignment`` results.

    A name given twice is an error (which one was meant is not ours to guess)."""
    plant: dict[str, object] = {}
    scen: dict[str, object] = {}
    for name, value in pairs or ():
        target = scen if name in SCENARIO_SET_NAMES else plant
        if name in target:
            raise ValueError(f"--set {name}: given twice ({target[name]!r} and {value!r}); give it once")
        target[name] = value
    return plant, scen


def add_set_option(parser) -> None:
    parser.add_argument(
        "--set",
        dest="set",
        action="append",
        type=assignment,
        default=[],
        metavar="NAME=VALUE",
        help=f"alter the simulated plant (the controller keeps the nominal model); names: {', '.join(set_names())}",
    )


def add_params_option(parser) -> None:
    parser.add_argument(
        "--params",
        metavar="FILE.toml",
        default=None,
        help="parameter file ([birotor] table): the nominal model of plant and controller "
        "(default: the paper's Table 2)",
    )


def nominal_params(path=None, actuator: str | None = None) -> BirotorParams:
    """The nominal model: Table 2 or the ``--params`` file, with the actuator reading."""
    from ..plants.birotor.model import TABLE2

    p = TABLE2 if path is None else load_params_file(path, "--params")
    return p if actuator is None else p.replace(actuator=actuator)


def altered_plant(nominal: BirotorParams, changes: dict) -> BirotorParams:
    """``nominal`` with the ``--set`` plant changes; a bad value names ``--set``."""
    if not changes:
        return nominal
    try:
        return nominal.replace(**changes)
    except ValueError as exc:
        raise ValueError(f"--set {exc}") from None


# -- output and input paths -------------------------------------------------------------
#: figure formats every matplotlib install writes (Agg, PDF, SVG, PS backends; no Pillow extras)
FIGURE_SUFFIXES = (".png", ".pdf", ".svg", ".svgz", ".eps", ".ps", ".jpg", ".jpeg", ".tif", ".tiff", ".webp")


class OptionError(ValueError):
    """Bad input naming its option (``field``) and the value given (``value``): one line,
    exit 2; ``--json`` reports both."""

    def __init__(self, field: str, value, message: str):
        super().__init__(message)
        self.field = field
        self.value = None if value is None else str(value)


def _first_existing(path: str) -> str:
    p = os.path.abspath(path)
    while not os.path.exists(p):
        parent = os.path.dirname(p)
        if parent == p:
            break
        p = parent
    return p


def check_output(path, option: str, kind: str = "file", suffixes: tuple | None = None) -> None:
    """Fail before any work when ``path`` cannot be written: one line naming ``option``,
    the path and the problem (a ValueError: exit 2).

    Parameters
    ----------
    path : str or None
        The option's value (None or "": nothing to check).
    option : str
        The option as the user typed it (``--plot``, ``-o``, ``--out``).
    kind : str
        ``"file"``: its folder must exist and be writable, and the path must not be a
        folder; ``"figure"``: a file with one of :data:`FIGURE_SUFFIXES`; ``"dir"``: a folder
        that exists or can be made (its first existing ancestor a writable folder).
    suffixes : tuple of str, optional
        Allowed file suffixes (``kind="file"``).
    """
    if path is None or path == "":
        return
    shown = f"{option} {str(path)!r}"
    path = os.fspath(path)
    if kind == "dir":
        if os.path.exists(path) and not os.path.isdir(path):
            raise OptionError(option, path, f"{shown}: exists and is not a folder")
        top = _first_existing(path)
        if not os.path.isdir(top):
            raise OptionError(option, path, f"{shown}: {top!r} is a file, so the folder cannot be made")
        if not os.access(top, os.W_OK):
            raise OptionError(option, path, f"{shown}: folder {top!r} is not writable")
        # os.access says yes to root everywhere, and some file systems (/proc, a read-only
        # mount) refuse only when asked: make the folder now, before the work, to know
        try:
            os.makedirs(path, exist_ok=True)
        except OSError as exc:
            raise OptionError(option, path, f"{shown}: cannot be made ({exc.strerror})") from None
        return
    if path.endswith(("/", os.sep)) or os.path.isdir(path):
        raise OptionError(option, path, f"{shown}: is a folder; give a file name")
    allowed = FIGURE_SUFFIXES if kind == "figure" else suffixes
    if allowed:
        suf = os.path.splitext(path)[1].lower()
        if suf not in allowed:
            raise ValueError(
                f"{shown}: {'no suffix' if not suf else f'suffix {suf!r} is not supported'}; allowed: {', '.join(allowed)}"
            )
    d = os.path.dirname(os.path.abspath(path))
    top = _first_existing(d)
    if top != d:
        if os.path.isdir(top):
            raise OptionError(option, path, f"{shown}: folder {d!r} does not exist")
        raise OptionError(option, path, f"{shown}: {top!r} is a file, not a folder")
    if not os.path.isdir(d):
        raise OptionError(option, path, f"{shown}: {d!r} is a file, not a folder")
    if not os.access(d, os.W_OK):
        raise OptionError(option, path, f"{shown}: folder {d!r} is not writable")
    if os.path.exists(path) and not os.access(path, os.W_OK):
        raise OptionError(option, path, f"{shown}: the file exists and is not writable")
    if not os.path.exists(path):
        # os.access says yes to root everywhere, and some file systems (/proc, a read-only
        # mount) refuse only when asked: create the file now, before the work, and remove it
        try:
            with open(path, "xb"):
                pass
            os.remove(path)
        except OSError as exc:
            raise OptionError(option, path, f"{shown}: cannot be written ({exc.strerror})") from None


def check_input(path, option: str) -> None:
    """An input file that does not exist, is a folder or cannot be read: one line naming
    ``option`` and the path (a ValueError: exit 2)."""
    if path is None:
        return
    shown = f"{option} {str(path)!r}"
    if os.path.isdir(path):
        raise OptionError(option, path, f"{shown}: is a folder; give a file")
    if not os.path.exists(path):
        raise OptionError(option, path, f"{shown}: no such file")
    if not os.access(path, os.R_OK):
        raise OptionError(option, path, f"{shown}: not readable")


#: the CTC gain every command defaults to: the paper's simulated optimum (Fig. 9), 1/s; its
#: experiment ran 2.75 (give --lambda 2.75 for the paper's rig)
DEFAULT_LAMBDA = 2.25


def load_params_file(path, option: str = "--params") -> BirotorParams:
    """:func:`looplab.plants.birotor.params_io.load_params` with errors naming the option and the file."""
    from ..plants.birotor.params_io import load_params

    check_input(path, option)
    try:
        return load_params(path)
    except UnicodeDecodeError as exc:
        raise OptionError(
            option, path, f"{option} {str(path)!r}: not UTF-8 text (byte {exc.start}); save it as UTF-8"
        ) from None
    except ValueError as exc:
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        msg = msg.removeprefix(f"--params {os.fspath(path)}: ")  # params_io names the file as --params
        raise OptionError(option, path, f"{option} {str(path)!r}: {msg}") from None


# -- errors as JSON ----------------------------------------------------------------------
# an option at the start of a word ("argument --set", "--vary kp"), not a dash inside a path
_FIELD = re.compile(r"(?:^|(?<=\s))(?:argument )?(--?[A-Za-z][\w-]*)")
_VALUE = re.compile(r"'((?:[^'\\]|\\.)*)'")
_QUOTED_OR_WORD = r"('(?:[^'\\]|\\.)*'|[^\s:'\"]+)"
# a file's own error: "PATH: line N: ..." or "PATH:N: ..." (a CSV reader's)
_FILE = re.compile(r"(\S+\.[A-Za-z0-9]+):(?:\d+:| line \d+:)")


def error_record(message: str, exc: BaseException | None = None) -> dict:
    """``{"error": message, "field": option or setting, "value": its value}`` of a one-line
    error (``--json`` prints it on stderr); ``field`` and ``value`` are None when the message
    names none.

    An :class:`OptionError` gives both. Otherwise they are read from the message: an option
    at its start and the word or quoted text after it (``--set nosuch: ...`` -> ``--set``,
    ``nosuch``), ``NAME=VALUE: ...`` (``T=-1.0: must be > 0`` -> ``T``, ``-1.0``), ``WORD
    'VALUE': ...`` (``plant 'x': not registered`` -> ``plant``, ``x``) or a file's
    ``PATH: line N: ...`` (``file``, the path)."""
    field = getattr(exc, "field", None)
    value = getattr(exc, "value", None)
    body = message.split(": ", 1)[1] if message.startswith("looplab ") and ": " in message else message
    found = None
    m = _FIELD.search(body)
    if m and m.start() <= 12:
        found = m.group(1)
        after = re.match(re.escape(m.group(0)) + r"[ =]" + _QUOTED_OR_WORD + r"(?::|$)", body[m.start() :])
        found_value = after.group(1) if after else None
    elif (m := re.match(r"([A-Za-z_][\w.\-\[\]]*)=" + _QUOTED_OR_WORD, body)) or (
        m := re.match(r"([a-z][\w-]*) " + _QUOTED_OR_WORD + ":", body)
    ):
        found, found_value = m.group(1), m.group(2)
    elif m := _FILE.match(body):
        found, found_value = "file", m.group(1)
    else:
        found_value = None
    if field is None:
        field = found
        if value is None and found_value is not None:
            value = found_value[1:-1] if found_value[:1] == "'" else found_value
    if value is None:
        m = _VALUE.search(body)
        if m:
            value = m.group(1)
    return {"error": message, "field": field, "value": value}


def operating_value(text: str) -> tuple[str, float]:
    """``--at NAME=VALUE`` (an output or input at an operating point), as ``analyze`` and
    ``tune pid`` read it."""
    name, sep, value = text.partition("=")
    if not sep or not name.strip():
        raise argparse.ArgumentTypeError(f"{text!r}: expected NAME=VALUE, e.g. alpha=10")
    return name.strip(), _number(value, name.strip())


# -- --backend ---------------------------------------------------------------------------
#: ``--backend`` of a single run; a sweep or a study takes numba or python (its runs compile)
SINGLE_RUN_BACKENDS = ("auto", "numba", "python")
SINGLE_RUN_BACKEND_HELP = (
    "auto (default): the compiled loop where it is cached, else interpreted for a small run while "
    "the loop compiles in the background for the next run (the same numbers; "
    "LOOPLAB_BACKGROUND_COMPILE=0: no background compile); numba: compiled (10-40 s the first "
    "time); python: interpreted"
)


def add_backend_option(p) -> None:
    """``--backend`` of a single-run command (default auto: :mod:`looplab.engine.auto`)."""
    p.add_argument("--backend", choices=SINGLE_RUN_BACKENDS, default="auto", help=SINGLE_RUN_BACKEND_HELP)


def backend_fields(requested: str) -> dict:
    """The payload's ``backend`` (what ran) and ``backend_requested`` (what ``--backend`` said)."""
    from ..engine.auto import last_backend

    return {"backend": last_backend() or requested, "backend_requested": requested}
