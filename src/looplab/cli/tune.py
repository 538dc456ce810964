"""``looplab birotor tune``: robust gains over noise seeds and a parameter uncertainty set.

The controller keeps the nominal model (Table 2 or ``--params``); the plant takes every
case of the +-``--uncertainty`` box on Theta, d, tau and the static set. See
:mod:`looplab.studies.birotor.robust_tuning` (on :mod:`looplab.tuning.robust`) for the objective
and the optimisers.
"""

from __future__ import annotations

import argparse
import sys

from ..plants.birotor.model import ACTUATORS, INVERSE_GAINS, TABLE2
from ..signals.reference import PAPER_DURATION
from ..studies.birotor.robust_tuning import CONTROLLERS, LAMBDA_BOUNDS, OBJECTIVES, SETS, base_scenario, tune
from . import options as opt

BACKENDS = ("numba", "python")
EQ24_START = 5.0


def _unit_interval(text: str) -> float:
    v = opt.nonneg_float(text)
    if v >= 1:
        raise argparse.ArgumentTypeError(f"{text!r} is not allowed: must be a number in [0, 1)")
    return v


def _bounds(text: str) -> tuple[float, float]:
    parts = [s.strip() for s in text.split(",")]
    if len(parts) != 2:
        raise argparse.ArgumentTypeError(f"{text!r} is not allowed: give LOW,HIGH (e.g. 1,4)")
    lo, hi = (opt.positive_float(s) for s in parts)
    if not lo < hi:
        raise argparse.ArgumentTypeError(f"{text!r} is not allowed: need LOW < HIGH")
    return lo, hi


def _fmt(v, spec=".2f") -> str:
    return "-" if v is None else format(v, spec)


def _tune(args):
    if args.duration <= EQ24_START:
        raise ValueError(
            f"--duration {args.duration:g}: must be > {EQ24_START:g} s (Eq. 24 starts at {EQ24_START:g} s)"
        )
    nominal = opt.nominal_params(args.params, args.actuator)
    base = base_scenario(nominal, args.inverse_gain, args.duration, (EQ24_START, min(PAPER_DURATION, args.duration)))
    progress = (not args.json) and sys.stderr.isatty()
    out = tune(
        args.controller,
        uncertainty=args.uncertainty,
        seeds=args.seeds,
        objective=args.objective,
        kind=args.set,
        base=base,
        backend=args.backend,
        scheduler=args.scheduler,
        lambda_bounds=args.lambda_bounds,
        maxfev=args.maxfev,
        progress=progress,
    )
    out["metric"] = "iae_5_85"
    out["backend"] = args.backend
    g = out["gains"]
    if args.controller == "ctc":
        chosen = f"Lambda = {g['lambda']:.4f} 1/s"
        paper = "Lambda = 2.25"
    else:
        chosen = f"K_P = {g['kp']:.4g} s/deg, K_I = {g['ki']:.4g} 1/s, K_D = {g['kd']:.4g} s"
        paper = "Table 3"
    d = out["distribution"]["overall"]
    ref = out["reference"]
    lines = [
        f"robust tuning of {args.controller}: {args.objective} Eq. 24 IAE (deg s) over {args.seeds} seeds x "
        f"{len(out['set']['cases'])} plants ({args.set} of +-{100 * args.uncertainty:g}% on Theta, d, tau, "
        f"static set); controller keeps the nominal model",
        f"  chosen: {chosen}   objective {_fmt(out['value'], '.3f')}"
        + (f"  ({out['n_diverged']} runs diverged: the objective includes their penalty)" if out["n_diverged"] else ""),
        f"  paper's gains ({paper}): objective {_fmt(ref['value'], '.3f')}",
        f"  chosen gains over all runs: mean {_fmt(d['mean'])}, std {_fmt(d['std'])}, worst {_fmt(d['max'])}, "
        f"diverged {d['n_diverged']}/{d['n']}",
        f"  {'case':<28} {'mean':>9} {'std':>7} {'worst':>9} {'diverged':>9}",
    ]
    for c in out["distribution"]["per_case"]:
        lines.append(
            f"  {c['case']:<28} {_fmt(c['mean']):>9} {_fmt(c['std']):>7} {_fmt(c['max']):>9} "
            f"{c['n_diverged']:>4}/{c['n']}"
        )
    lines.append(f"  {out['optimizer']}")
    return out, "\n".join(lines)


def register(sub, common) -> None:
    p = sub.add_parser(
        "tune",
        parents=[common],
        help="robust gains over noise seeds and an uncertainty set",
        description="Choose Lambda (CTC) or K_P, K_I, K_D (PID-FF) minimising the expected or "
        "worst-case Eq. 24 over noise seeds and plant cases, the same seeds for "
        "every candidate.",
    )
    p.add_argument("--controller", choices=CONTROLLERS, default="ctc", help="ctc (tunes Lambda) or pid-ff")
    p.add_argument(
        "--uncertainty",
        type=_unit_interval,
        default=0.25,
        help="relative half-width of the box on Theta, d, tau, static set (default 0.25)",
    )
    p.add_argument(
        "--set",
        choices=SETS,
        default="corners",
        help="corners: nominal + 16 corners of the box (default); axes: nominal + each at +-u",
    )
    p.add_argument("--seeds", type=opt.positive_int, default=10, help="noise seeds 0..N-1 (default 10)")
    p.add_argument(
        "--objective",
        choices=OBJECTIVES,
        default="mean",
        help="mean over cases and seeds, or worst per-case mean (default mean)",
    )
    p.add_argument(
        "--lambda-bounds",
        type=_bounds,
        default=LAMBDA_BOUNDS,
        help=f"Lambda search interval LOW,HIGH in 1/s (default {LAMBDA_BOUNDS[0]:g},{LAMBDA_BOUNDS[1]:g})",
    )
    p.add_argument("--maxfev", type=opt.positive_int, default=60, help="most objective evaluations (default 60)")
    p.add_argument(
        "--actuator",
        choices=ACTUATORS,
        default=None,
        help=f"reading of Eq. 17 (default: the nominal model's, '{TABLE2.actuator}' for Table 2)",
    )
    p.add_argument(
        "--inverse-gain",
        choices=INVERSE_GAINS,
        default="consistent",
        help="Eq. 23 gain: consistent 2/(A L) or the printed 2L/A (default consistent)",
    )
    opt.add_params_option(p)
    p.add_argument(
        "--duration",
        type=opt.positive_float,
        default=PAPER_DURATION,
        help=f"simulated time, s (default {PAPER_DURATION:g})",
    )
    p.add_argument("--backend", choices=BACKENDS, default="numba", help="numba (compiled, default) or python")
    p.add_argument("--scheduler", default=None, help="Dask scheduler address (tcp://host:port), or 'local'")
    p.set_defaults(func=_tune)
