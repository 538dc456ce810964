"""Option parsing shared by the command modules: ``--set NAME=VALUE``, lambda lists,
``--params FILE`` and checked numbers.

The ``type=`` functions raise :class:`argparse.ArgumentTypeError`, which argparse reports
as ``argument --opt: <message>``; the CLI turns that into one line and exit code 2.
Each message names the value and what is allowed.
"""

from __future__ import annotations

import argparse
import math

from ..models.birotor import ACTUATORS, PARAM_NAMES, TABLE2, BirotorParams
from ..models.params_io import load_params

#: scenario (sensor and run) names that ``--set`` accepts besides the plant's
SCENARIO_SET_NAMES = ("sigma", "oversample", "quantization", "alpha0", "t_control")
SET_NAMES = PARAM_NAMES + SCENARIO_SET_NAMES
_INT_NAMES = ("oversample",)
_STR_NAMES = ("actuator",)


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
    what = "a whole number >= %d" % lo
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
    """``"1.75,2,2.25"`` -> [1.75, 2.0, 2.25]; each a finite number > 0."""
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
        out.append(v)
    return out


def assignment(text: str, names=SET_NAMES) -> tuple[str, object]:
    """``"theta=0.03"`` -> ("theta", 0.03), checked against ``names``.

    ``actuator`` takes a word (one of :data:`looplab.models.birotor.ACTUATORS`),
    ``oversample`` a whole number, every other name a finite number."""
    name, sep, value = text.partition("=")
    name, value = name.strip(), value.strip()
    if not sep or not name or not value:
        raise argparse.ArgumentTypeError(f"{text!r}: expected NAME=VALUE, e.g. theta=0.03")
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
        help=f"alter the simulated plant (the controller keeps the nominal model); names: {', '.join(SET_NAMES)}",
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
    p = TABLE2 if path is None else load_params(path)
    return p if actuator is None else p.replace(actuator=actuator)


def altered_plant(nominal: BirotorParams, changes: dict) -> BirotorParams:
    """``nominal`` with the ``--set`` plant changes; a bad value names ``--set``."""
    if not changes:
        return nominal
    try:
        return nominal.replace(**changes)
    except ValueError as exc:
        raise ValueError(f"--set {exc}") from None
