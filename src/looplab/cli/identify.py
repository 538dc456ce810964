"""``looplab identify static | dynamic``: the testbed's model from rig logs; ``looplab identify
fit``: any plant's named parameters from a log of its inputs and outputs.

Rig logs are CSV files with columns ``time`` (s), ``u`` (signed command, s of pulse width)
and ``alpha`` (deg); see :mod:`looplab.identification.csvdata`. Both commands write a
parameter file (TOML, ``-o``) that every command reads with ``--params``::

    looplab identify static ramp.csv -o rig.toml
    looplab identify dynamic steps.csv --static rig.toml -o rig.toml --plot fig6.png
"""

from __future__ import annotations

import datetime as _dt

from ..identification.csvdata import parse_columns, read_rig_csv
from ..identification.dynamic import FIT_NAMES, fit_dynamic, parse_fit_names, plot_fit
from ..identification.static import MAX_ORDER, fit_static, ramp_lag
from ..identification.synthetic import STEP_ANGLES, ramp_data, step_data, write_csv
from ..plants.birotor.model import TABLE2
from ..plants.birotor.params_io import save_params
from . import options as opt

BACKENDS = ("numba", "python")


def _now() -> str:
    return _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%dT%H:%M:%SZ")


def _meta(path) -> dict:
    """The [meta] tables of an earlier parameter file, so a chain of fits keeps them all."""
    if path is None:
        return {}
    import tomllib
    from pathlib import Path

    meta = tomllib.loads(Path(path).read_text()).get("meta", {})
    return {k: v for k, v in meta.items() if k != "source" and isinstance(v, dict)}


def _read_csv(path, cols, min_points: int, option: str = "the rig log"):
    """The rig log, with file errors naming the file (a folder, a missing file, not UTF-8)."""
    opt.check_input(path, option)
    try:
        return read_rig_csv(path, cols, min_points=min_points)
    except UnicodeDecodeError as exc:
        raise opt.OptionError(
            option,
            path,
            f"{option} {str(path)!r}: not UTF-8 text (byte {exc.start} is 0x{exc.object[exc.start]:02x}); "
            "save the log as UTF-8 (or ASCII) CSV",
        ) from None
    except ValueError as exc:  # a missing column, a bad field: --json names the log and its path
        raise opt.OptionError(option, path, str(exc).splitlines()[0] if str(exc) else "bad rig log") from None


def _delay(text: str) -> str:
    if text == "model":
        return text
    opt.nonneg_float(text)
    return text


def _static(args):
    opt.check_output(args.output, "-o")
    opt.check_input(args.params, "--params")
    cols = parse_columns(args.columns)
    data = _read_csv(args.csv, cols, args.order + 3, "rig log")
    base = TABLE2 if args.params is None else opt.load_params_file(args.params, "--params")
    delay = ramp_lag(base) if args.delay == "model" else float(args.delay)
    ts = data.period(rel_tol=0.5) if delay else 0.0
    k = int(round(delay / ts)) if delay else 0
    fit = fit_static(data.alpha, data.u, order=args.order, level=args.level, delay_samples=k)
    params = fit.apply(base, source=f"identify static {data.path}")
    payload = {
        "file": data.path,
        **fit.summary(),
        "delay_s": k * ts,
        "coefficients": dict(zip([f"c{i}" for i in range(MAX_ORDER + 1)], fit.padded())),
    }
    if args.output:
        save_params(
            args.output,
            params,
            {**_meta(args.params), "static": {"data": data.path, "date": _now(), "delay_s": k * ts, **fit.summary()}},
        )
        payload["output"] = str(args.output)
    lines = [
        f"static curve u = F(alpha), order {fit.order}, {fit.n} samples of {data.path}"
        + (f", alpha paired with u {k * ts:.3g} s earlier" if k else ""),
        f"  angles {fit.alpha_range[0]:.1f} .. {fit.alpha_range[1]:.1f} deg (F is known only there)",
    ]
    for i, (c, se, (lo, hi)) in enumerate(zip(fit.coeffs, fit.stderr, fit.ci)):
        lines.append(f"  c{i} = {c: .4e}  +- {se:.2e}   {fit.level:.0%} CI [{lo: .4e}, {hi: .4e}]")
    lines.append(f"  R^2 = {fit.r2:.6f}, residual std = {fit.resid_std:.3e} s")
    if args.output:
        lines.append(f"wrote {args.output}")
    return payload, "\n".join(lines)


def _dynamic(args):
    opt.check_output(args.output, "-o")
    opt.check_output(args.plot, "--plot", kind="figure")
    opt.check_input(args.static, "--static")
    names = parse_fit_names(args.fit)
    cols = parse_columns(args.columns)
    data = _read_csv(args.csv, cols, 20, "rig log")
    start = TABLE2 if args.static is None else opt.load_params_file(args.static, "--static")
    if args.actuator:
        start = start.replace(actuator=args.actuator)
    fit = fit_dynamic(data, start, names, inner_step=args.inner_step, level=args.level, backend=args.backend)
    payload = {
        "file": data.path,
        **fit.summary(),
        "start": {n: getattr(start, n) for n in names},
        "actuator": start.actuator,
    }
    if args.output:
        save_params(
            args.output,
            fit.params.replace(source=f"identify dynamic {data.path}"),
            {
                **_meta(args.static),
                "dynamic": {"data": data.path, "date": _now(), "start_file": args.static, **fit.summary()},
            },
        )
        payload["output"] = str(args.output)
    if args.plot:
        plot_fit(data, fit, args.plot)
        payload["plot"] = str(args.plot)
    lines = [f"step responses of {data.path}: {fit.n} samples, Ts = {fit.Ts:.4g} s, actuator '{start.actuator}'"]
    for n, v, se, (lo, hi) in zip(fit.names, fit.values, fit.stderr, fit.ci):
        lines.append(f"  {n:7s}= {v: .5g}  +- {se:.2g}   {fit.level:.0%} CI [{lo:.5g}, {hi:.5g}]")
    lines.append(f"  rmse = {fit.rmse:.4g} deg after {fit.nfev} least-squares evaluations")
    if fit.at_bound:
        lines.append(
            f"  warning: {', '.join(fit.at_bound)} at a bound of the search; its interval is not meaningful "
            "(the record does not determine it, or the static curve is off)"
        )
    if args.output:
        lines.append(f"wrote {args.output}")
    if args.plot:
        lines.append(f"plot: {args.plot}")
    return payload, "\n".join(lines)


def _synthetic(args):
    opt.check_output(args.output, "-o")
    base = opt.nominal_params(args.params, args.actuator)
    plant_ch, scen_ch = opt.split_assignments(args.set)
    if scen_ch:
        raise ValueError(f"--set {', '.join(scen_ch)}: only plant parameters here (use --sigma for the noise)")
    plant = opt.altered_plant(base, plant_ch)
    if args.kind == "ramp":
        if len(args.alpha_range) != 2 or args.alpha_range[0] >= args.alpha_range[1]:
            raise ValueError(f"--alpha-range {args.alpha_range}: give lo,hi with lo < hi")
        lo, hi = args.alpha_range
        data = ramp_data(
            plant, alpha_range=(lo, hi), duration=args.duration, sigma=args.sigma, seed=args.seed, backend=args.backend
        )
    else:
        data = step_data(
            plant, angles=tuple(args.angles), hold=args.hold, sigma=args.sigma, seed=args.seed, backend=args.backend
        )
    note = (
        f"looplab identify synthetic {args.kind}: simulated rig, seed {args.seed}, sensor noise "
        f"{args.sigma:g} deg; plant: "
        + ", ".join(f"{k}={getattr(plant, k)!r}" for k in ("theta", "d", "tau", "t_rise", "actuator"))
    )
    write_csv(data, args.output, note)
    payload = {
        "kind": args.kind,
        "output": str(args.output),
        "rows": len(data),
        "seed": args.seed,
        "sigma": args.sigma,
        "plant": plant.as_dict(),
    }
    return payload, f"wrote {args.output}: {len(data)} rows ({args.kind}, {note.split(': ', 1)[1]})"


def _floats(text: str) -> list:
    try:
        vals = [float(s) for s in text.split(",") if s.strip()]
    except ValueError:
        import argparse

        raise argparse.ArgumentTypeError(f"{text!r}: give comma-separated numbers, e.g. 15,-15,25,0") from None
    if not vals or not all(abs(v) < 80 for v in vals):
        import argparse

        raise argparse.ArgumentTypeError(f"{text!r}: give comma-separated angles in (-80, 80) deg")
    return vals


def _level(text: str) -> float:
    v = opt.positive_float(text)
    if not v < 1:
        import argparse

        raise argparse.ArgumentTypeError(f"{text!r} is not allowed: a confidence level in (0, 1)")
    return v


def _order(text: str) -> int:
    v = opt.positive_int(text)
    if v > MAX_ORDER:
        import argparse

        raise argparse.ArgumentTypeError(f"order {text!r} is not allowed: 1..{MAX_ORDER} (the model holds c0..c4)")
    return v


def _fit_any(args):
    """``looplab identify fit LOG.csv --plant NAME --fit A,B``: any plant's named parameters."""
    from ..identification.fit import fit_parameters, read_log
    from .systems import _assignments, _models

    opt.check_input(args.csv, "log")
    args.controller = None
    R, pm, cm = _models(args)
    p, _, _ = R.split_settings(_assignments(args.set), pm, cm, pm.scenario())
    names = tuple(n.strip() for n in args.fit.split(",") if n.strip())
    try:
        log = read_log(args.csv, pm.system(p))
    except ValueError as exc:
        raise opt.OptionError("log", args.csv, str(exc).splitlines()[0]) from None
    fit = fit_parameters(pm, log, names, start=p, substeps=args.substeps, backend=args.backend)
    payload = {"plant": pm.name, "file": str(args.csv), "periods": len(log.time), "Ts": log.period, **fit.summary()}
    sets = " ".join(f"--set {n}={v!r}" for n, v in fit.values.items())
    rmse = ", ".join(f"{o} {v:.4g}" for o, v in fit.rmse.items())
    text = (
        f"identified {', '.join(names)} of {pm.name} from {args.csv} ({len(log.time)} periods of "
        f"{log.period:g}): {sets}\nRMS residual: {rmse} ({fit.nfev} evaluations; {fit.message})"
    )
    return payload, text


def register(sub, common) -> None:
    cols_help = "rename columns: NAME=HEADER pairs for time, u, alpha (e.g. alpha=angle,u=cmd)"
    p = sub.add_parser(
        "static",
        parents=[common],
        help="fit the static curve u = F(alpha) from a slow ramp",
        description="Fit u = F(alpha) (Eq. 22) to a slow-ramp rig log by linear least squares.",
    )
    p.add_argument("csv", metavar="RAMP.csv", help="rig log with columns time, u, alpha")
    p.add_argument("--order", type=_order, default=4, help=f"polynomial order, 1..{MAX_ORDER} (default 4)")
    p.add_argument("--columns", default=None, help=cols_help)
    p.add_argument("--level", type=_level, default=0.95, help="confidence level of the intervals (default 0.95)")
    p.add_argument(
        "--delay",
        type=_delay,
        default="0",
        metavar="SECONDS|model",
        help="pair alpha with u this much earlier (the actuator lag on the ramp); 'model': "
        "tau (+ t_rise for the lag/taylor readings) of --params or Table 2 (default 0, the paper's "
        "direct reading)",
    )
    opt.add_params_option(p)
    p.add_argument(
        "-o",
        "--output",
        default=None,
        metavar="rig.toml",
        help="write the parameter file (other fields from --params or Table 2)",
    )
    p.set_defaults(func=_static)

    p = sub.add_parser(
        "dynamic",
        parents=[common],
        help="fit Theta, d (tau, t_rise) to step responses",
        description="Fit the simulated open-loop response to recorded step responses (scipy.optimize.least_squares).",
    )
    p.add_argument("csv", metavar="STEPS.csv", help="rig log with columns time, u, alpha (uniform period)")
    p.add_argument(
        "--static",
        "--params",
        dest="static",
        default=None,
        metavar="rig.toml",
        help="parameter file with the static curve (from identify static) and the start values",
    )
    p.add_argument("--fit", default="theta,d", help=f"parameters to fit, from {', '.join(FIT_NAMES)} (default theta,d)")
    p.add_argument(
        "--actuator",
        choices=("delay", "lag", "taylor"),
        default=None,
        help="reading of Eq. 17 for the model (default: the start file's)",
    )
    p.add_argument("--columns", default=None, help=cols_help)
    p.add_argument("--level", type=_level, default=0.95, help="confidence level of the intervals (default 0.95)")
    p.add_argument(
        "--inner-step", type=opt.positive_float, default=0.004, help="plant integration step, s (default 0.004)"
    )
    p.add_argument("--backend", choices=BACKENDS, default="numba", help="numba (default) or python")
    p.add_argument("-o", "--output", default=None, metavar="rig.toml", help="write the parameter file")
    p.add_argument("--plot", default=None, metavar="fig.png", help="measured vs model plot (Fig. 6 style)")
    p.set_defaults(func=_dynamic)

    p = sub.add_parser(
        "fit",
        parents=[common],
        help="fit any plant's named parameters to a log of its inputs and outputs",
        description="Fit named parameters of a registered (or --plugin) plant to a CSV log with the "
        "columns time and the plant's inputs and outputs, by least squares on the general engine's "
        "open-loop run (looplab.identification.fit).",
    )
    p.add_argument("csv", metavar="LOG.csv", help="the log: time, then one column per plant input and output")
    p.add_argument("--plant", required=True, help="a registered plant (or one a --plugin file registers)")
    p.add_argument("--fit", required=True, help="the parameters to fit, comma-separated (each > 0 at the start)")
    p.add_argument("--set", action="append", metavar="NAME=VALUE", help="start values and fixed parameters")
    p.add_argument("--plugin", action="append", metavar="FILE.py", help="a file that registers more plants")
    p.add_argument("--substeps", type=opt.positive_int, default=None, help="inner steps per period (the scenario's)")
    p.add_argument("--backend", choices=BACKENDS, default="python", help="python (default) or numba")
    p.set_defaults(func=_fit_any)

    p = sub.add_parser(
        "synthetic",
        parents=[common],
        help="write a simulated rig log (ramp or steps) for trying the fits",
        description="Simulate the rig open loop from known parameters and write its log as CSV.",
    )
    p.add_argument("kind", choices=("ramp", "steps"), help="slow ramp (for static) or command steps (for dynamic)")
    p.add_argument(
        "-o", "--output", required=True, metavar="FILE.csv", help="the rig log to write: CSV with time, u, alpha"
    )
    opt.add_params_option(p)
    p.add_argument(
        "--actuator",
        choices=("delay", "lag", "taylor"),
        default=None,
        help="reading of Eq. 17 (default: the parameter file's)",
    )
    p.add_argument(
        "--set",
        dest="set",
        action="append",
        type=opt.assignment,
        default=[],
        metavar="NAME=VALUE",
        help="alter the simulated plant (names of BirotorParams)",
    )
    p.add_argument("--sigma", type=opt.nonneg_float, default=0.5, help="sensor noise per sample, deg (0.5)")
    p.add_argument("--seed", type=opt.nonneg_int, default=0, help="noise seed (0)")
    p.add_argument("--duration", type=opt.positive_float, default=300.0, help="ramp length, s (300)")
    p.add_argument("--alpha-range", type=_floats, default=[-50.0, 50.0], help="ramp angles lo,hi, deg (-50,50)")
    p.add_argument(
        "--angles",
        type=_floats,
        default=list(STEP_ANGLES),
        help="step targets, deg (" + ",".join(f"{a:g}" for a in STEP_ANGLES) + ")",
    )
    p.add_argument("--hold", type=opt.positive_float, default=8.0, help="s per step (8)")
    p.add_argument("--backend", choices=BACKENDS, default="numba", help="numba (default) or python")
    p.set_defaults(func=_synthetic)
