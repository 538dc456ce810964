"""``looplab birotor simulate | sweep | robustness``: the paper's double-rotor testbed.

``--set NAME=VALUE`` alters the simulated plant (and the sensor/run settings) while the
controller keeps the nominal model: Table 2, or the ``--params`` file. Metrics are on the
true angle; ``iae_5_85`` is Eq. 24 (deg s) over [5 s, min(85 s, duration)).

``simulate`` is a thin alias of ``looplab simulate birotor``: its options become the
registry's settings (``--lambda`` -> ``controller.lam``, ``--gains`` -> ``controller.kp``...,
``--set theta=...`` -> ``plant.theta``, ``--no-noise`` -> ``scenario.sigma=0``) and the run
is ``Birotor.simulate`` (``--set alpha0`` -> ``scenario.x0.angle``); only ``--params`` keeps
the set-up's own run (the registry's birotor has no controller's model apart from Table 2).
"""

from __future__ import annotations

import sys
from dataclasses import fields

from ..engine.result import siso_metrics, write_trace_csv
from ..plants.birotor import beyond
from ..plants.birotor.model import ACTUATORS, INVERSE_GAINS, TABLE2
from ..plants.birotor.setup import CONTROLLERS, PAPER_LAMBDAS, BirotorScenario, trace_frame
from ..plants.birotor.setup import simulate as run_scenario
from ..signals.reference import PAPER_DURATION
from . import options as opt

BACKENDS = ("numba", "python")
EQ24_START = 5.0  # s, the lower limit of Eq. 24
MAX_DURATION = 1e4  # s: keeps the recorded trace (14 columns per 16 ms period) well under 100 MB
DEFAULT_SEEDS = 100
#: the noise seed of one run, as `looplab simulate birotor`'s: the Eq. 24 case the docs quote (38.995 deg s)
DEFAULT_SEED = 1


def _add_model_options(p, with_set=True, single_run=False) -> None:
    p.add_argument(
        "--actuator",
        choices=ACTUATORS,
        default=None,
        help=f"reading of Eq. 17 for the plant (default: the nominal model's, '{TABLE2.actuator}' for Table 2)",
    )
    p.add_argument(
        "--inverse-gain",
        choices=INVERSE_GAINS,
        default="consistent",
        help="Eq. 23 gain: consistent 2/(A L) or the printed 2L/A (default consistent)",
    )
    opt.add_params_option(p)
    if with_set:
        opt.add_set_option(p)
    if single_run:
        opt.add_backend_option(p)
    else:
        p.add_argument("--backend", choices=BACKENDS, default="numba", help="numba (compiled, default) or python")
    p.add_argument(
        "--duration",
        type=opt.positive_float,
        default=PAPER_DURATION,
        help=f"simulated time, s (default {PAPER_DURATION:g}; {EQ24_START:g} < duration <= {MAX_DURATION:g})",
    )


def _base_scenario(args, **extra) -> tuple[BirotorScenario, dict]:
    """The scenario of the common options, and the plant changes of ``--set``."""
    if args.duration <= EQ24_START:
        raise ValueError(
            f"--duration {args.duration:g}: must be > {EQ24_START:g} s (Eq. 24 starts at {EQ24_START:g} s)"
        )
    if args.duration > MAX_DURATION:
        raise ValueError(f"--duration {args.duration:g}: must be <= {MAX_DURATION:g} s")
    nominal = opt.nominal_params(args.params, args.actuator)
    plant_ch, scen_ch = opt.split_assignments(getattr(args, "set", []))
    plant = opt.altered_plant(nominal, plant_ch)
    window = (EQ24_START, min(PAPER_DURATION, args.duration))
    s = BirotorScenario(
        plant=plant,
        model=nominal,
        inverse_gain=args.inverse_gain,
        duration=args.duration,
        metric_window=window,
        **scen_ch,
        **extra,
    )
    return s, plant_ch


def _fmt(v, spec=".3f") -> str:
    return "-" if v is None else format(v, spec)


# -- simulate ---------------------------------------------------------------------------
#: exit status of a run that diverged (the metrics are not defined); 0 otherwise
EXIT_DIVERGED = 3


#: this command's ``--set`` names that are a state of the generic scenario's initial state
#: (``scenario.x0.NAME``): the initial angle
X0_SETS = {"alpha0": "angle"}


def _uses_own_path(args, scen_ch: dict) -> bool:
    """Whether this run needs a piece the generic path lacks: ``--params`` (the registry's
    birotor keeps Table 2 as the controller's model)."""
    return args.params is not None


def _generic_settings(args, plant_ch: dict, scen_ch: dict, pid) -> dict:
    """The qualified settings of ``looplab simulate birotor --set`` that this command's options
    say (``controller.lam``, ``plant.theta``, ``scenario.duration``, ...)."""
    settings: dict = {}
    if args.actuator is not None:  # the nominal model's reading; a --set actuator=... alters the plant's
        settings["plant.actuator"] = args.actuator
    settings.update({f"plant.{k}": v for k, v in plant_ch.items()})
    settings["scenario.duration"] = args.duration
    # Eq. 24's window ends with a shorter run (the registry's default scenario keeps 5-85 s)
    settings["scenario.metric_window"] = (EQ24_START, min(PAPER_DURATION, args.duration))
    settings.update({f"scenario.x0.{X0_SETS[k]}" if k in X0_SETS else f"scenario.{k}": v for k, v in scen_ch.items()})
    if args.no_noise:
        settings["scenario.sigma"] = 0.0
    if args.controller == "pid-ff":
        settings.update({f"controller.{f.name}": getattr(pid, f.name) for f in fields(pid)})
    else:
        settings["controller.lam"] = args.lam
        settings["controller.inverse_gain"] = args.inverse_gain
        settings.update({f"controller.{k}": v for k, v in beyond.settings_from_args(args).items() if k != "lam"})
    return settings


def _generic_run(args, plant_ch: dict, scen_ch: dict, pid, seed: int):
    """The run of ``looplab simulate birotor`` (the registry's ``Birotor.simulate``) with this
    command's options: (result, simulated plant, PID-FF gains or None)."""
    from .. import registry as R

    pm = R.plant("birotor")
    cm = R.get_controller(args.controller, pm)
    settings = _generic_settings(args, plant_ch, scen_ch, pid)
    p, c, sc = R.split_settings(settings, pm, cm, pm.scenario())
    r = pm.simulate(p, cm, c, sc, seed=seed, backend=args.backend)
    return r, p, (c if args.controller == "pid-ff" else None)


def _own_run(args, s: BirotorScenario, spec, seed: int):
    """The set-up's own run (:func:`looplab.plants.birotor.setup.simulate`) of ``s`` for what
    the generic path lacks (:func:`_uses_own_path`)."""
    r = run_scenario(s, seed=seed, backend=args.backend, spec=spec)
    return r, s.plant, (s.pid if s.controller == "pid-ff" else None)


def _simulate(args):
    """``looplab birotor simulate``: a thin alias of ``looplab simulate birotor`` (its options
    translated into the registry's settings), with this command's own payload and text."""
    opt.check_output(args.save_trace, "--save-trace")
    opt.check_output(args.plot, "--plot", kind="figure")
    if args.save:
        from ..store import RunStore

        RunStore(args.store)  # a store that cannot be made: one line now, not after the run
    spec = beyond.spec_from_args(args)  # smc, ctc-rfpt: a bad value names its option, before any work
    pid = beyond.pid_gains_from_args(args)  # pid-ff: the --gains set (Table 3 by default)
    plant_ch, scen_ch = opt.split_assignments(getattr(args, "set", []))
    if args.no_noise and "sigma" in scen_ch:
        raise ValueError(f"--set sigma={scen_ch['sigma']!r}: --no-noise already sets sigma=0; give one of them")
    extra = {"controller": "ctc" if spec is not None else args.controller, "lam": args.lam}
    if pid is not None:
        extra["pid"] = pid
    if args.no_noise:
        extra["sigma"] = 0.0
    # the duration, the plant's and the scenario's values checked before any work, with the
    # messages naming this command's options; the run itself is the generic path's
    s, _ = _base_scenario(args, **extra)
    seed = None if args.no_noise else (DEFAULT_SEED if args.seed is None else args.seed)
    run_seed = 0 if seed is None else seed  # no noise: sigma 0, the seed draws nothing that counts
    if _uses_own_path(args, scen_ch):
        r, plant, pid = _own_run(args, s, spec, run_seed)
    else:
        r, plant, pid = _generic_run(args, plant_ch, scen_ch, pid, run_seed)
    desc = dict(r.meta["scenario"])  # the BirotorScenario that ran (its describe())
    controller = desc["controller"] if spec is None else spec.name
    is_ctc = desc["controller"] == "ctc"  # smc and ctc-rfpt run on the CTC's scenario: its Lambda shown
    lam, inverse_gain = desc["lam"], desc["inverse_gain"]
    window = tuple(desc["metric_window"])
    m = siso_metrics(r.metrics)
    payload = {
        "controller": controller,
        "iae_5_85": m["iae"],
        "ise": m["ise"],
        "itae": m["itae"],
        "max_abs_error": m["max_abs_error"],
        "iae_control": m["iae_control"],
        "saturated_fraction": m["saturated_fraction"],
        "total_variation_u": m["total_variation_u"],
        "status": m["status"],
    }
    if m["status"] == "diverged":
        payload["t_diverged"] = m["t_stop"]
        payload["exit_code"] = EXIT_DIVERGED
    payload.update(
        metric_window=list(window),
        seed=seed,
        **opt.backend_fields(args.backend),  # what ran ("auto": numba where cached, else python)
        plant_changes=plant_ch,
        scenario=desc,
    )
    if is_ctc:
        payload["lambda"] = lam
    if pid is not None:
        payload["gains"] = args.gains or "table3"
        payload["pid_gains"] = {"kp": pid.kp, "ki": pid.ki, "kd": pid.kd, "td": pid.td, "Ts": pid.Ts}
    if spec is not None:
        payload["controller_params"] = dict(r.meta["controller_params"])
    if m["status"] == "ok":
        payload["step_metrics"] = {"y": r.step_metrics()["alpha"]}  # the single output's name here
    frame = trace_frame(r) if (args.save_trace or args.save) else None  # the single-output layout
    if args.save_trace:
        write_trace_csv(frame, args.save_trace)  # headers with units: "alpha [deg]"
        payload["trace"] = args.save_trace
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        title = (
            f"birotor (actuator {plant.actuator}) under {controller}"
            + (f", Lambda = {lam:g} 1/s, inverse gain {inverse_gain}" if is_ctc else "")
            + (", no noise" if seed is None else f", seed {seed}")
            + (", plant " + ", ".join(f"{k}={v}" for k, v in plant_ch.items()) if plant_ch else "")
        )
        fig = r.plot(title=title)
        fig.savefig(args.plot, dpi=120)
        payload["plot"] = args.plot
    if args.save:
        from ..store import save_result

        payload["run_id"] = save_result(r, kind="simulation", store=args.store, params=plant, frame=frame, metrics=m)
    head = f"birotor {controller}" + (f" Lambda={lam:g}" if is_ctc else "")
    if pid is not None:
        head += f" gains {payload['gains']} (K_P={pid.kp:.4g} s/deg, K_I={pid.ki:.4g} 1/s, K_D={pid.kd:.4g} s)"
    if spec is not None:
        head += " (" + ", ".join(f"{k}={v}" for k, v in payload["controller_params"].items()) + ")"
    head += f", actuator {plant.actuator}, inverse gain {inverse_gain}, " + (
        "no noise" if seed is None else f"seed {seed}"
    )
    if plant_ch:
        head += ", plant " + ", ".join(f"{k}={v}" for k, v in plant_ch.items())
    lines = [head]
    if m["status"] == "diverged":
        lines.append(f"  status              DIVERGED at t = {m['t_stop']:.3f} s (metrics not defined)")
    else:
        lines.append("  status              ok")
        w0, w1 = window
        lines += [
            f"  IAE {w0:g}-{w1:g} s (Eq. 24) {m['iae']:10.3f} deg s",
            f"  ISE                 {m['ise']:10.3f} deg^2 s",
            f"  ITAE                {m['itae']:10.3f} deg s^2",
            f"  max |e|             {m['max_abs_error']:10.3f} deg",
            f"  saturated           {100 * m['saturated_fraction']:10.1f} % of control periods",
            f"  total variation u   {m['total_variation_u']:10.3e} s",
        ]
        sm = payload["step_metrics"]["y"]["summary"]
        if sm["steps"]:
            never = "never"
            lines.append(
                f"  steps after 5 s     {sm['steps']}: worst rise "
                + (never if sm["rise_time_max"] is None else f"{sm['rise_time_max']:.3f} s")
                + ", settling (2 % band) "
                + (never if sm["settling_time_max"] is None else f"{sm['settling_time_max']:.3f} s")
                + f", overshoot {sm['overshoot_pct_max']:.1f} %, steady-state error "
                f"{sm['steady_state_error_max']:.3f} deg"
            )
    for key in ("trace", "plot", "run_id"):
        if key in payload:
            lines.append(f"  {key:<19} {payload[key]}")
    return payload, "\n".join(lines)


# -- sweep ------------------------------------------------------------------------------
def _progress(args) -> bool:
    return (not args.json) and sys.stderr.isatty()


def _sweep(args):
    from ..studies.birotor.sweep import lambda_sweep

    s, plant_ch = _base_scenario(args, controller="ctc")
    out = lambda_sweep(
        args.lambdas, args.seeds, base=s, backend=args.backend, progress=_progress(args), scheduler=args.scheduler
    )
    out["metric"] = "iae_5_85"
    out["metric_window"] = list(s.metric_window)
    out["plant_changes"] = plant_ch
    w0, w1 = s.metric_window
    lines = [
        f"CTC Lambda sweep: Eq. 24 IAE over {w0:g}-{w1:g} s (deg s), {out['seeds']} noise seeds, "
        f"actuator {s.plant.actuator}, inverse gain {s.inverse_gain}",
        f"  {'Lambda':>7} {'mean':>10} {'std':>9} {'min':>10} {'max':>10} {'diverged':>9}",
    ]
    for row in out["rows"]:
        lines.append(
            f"  {row['lambda']:7.3g} {_fmt(row['mean']):>10} {_fmt(row['std']):>9} {_fmt(row['min']):>10} "
            f"{_fmt(row['max']):>10} {row['n_diverged']:>4}/{row['n']}"
        )
    lines.append(f"  best Lambda: {out['best_lambda'] if out['best_lambda'] is not None else 'none (all diverged)'}")
    return out, "\n".join(lines)


# -- robustness -------------------------------------------------------------------------
def _robustness(args):
    from ..studies.birotor.robustness import robustness_table

    s, _ = _base_scenario(args)
    out = robustness_table(
        args.seeds,
        base=s,
        backend=args.backend,
        factor=args.factor,
        tau_factor=args.tau_factor,
        progress=_progress(args),
        scheduler=args.scheduler,
    )
    out["metric"] = "iae_5_85"
    out["metric_window"] = list(s.metric_window)
    w0, w1 = s.metric_window

    def cell(sm):
        first = f"first at {sm['first_divergence_s']:.1f} s" if sm["n_diverged"] else ""
        if sm["n_diverged"] and sm["n_diverged"] >= sm["n"]:  # no run left to average
            return f"diverged {sm['n_diverged']}/{sm['n']} ({first})"
        txt = f"{_fmt(sm['mean'], '.2f')} +- {_fmt(sm['std'], '.2f')}"
        if sm["n_diverged"]:
            txt += f" ({sm['n_diverged']}/{sm['n']} diverged, {first})"
        return txt

    lines = [
        f"Fig. 16: plant altered, controllers keep the nominal model; Eq. 24 IAE {w0:g}-{w1:g} s (deg s), "
        f"{out['seeds']} seeds, actuator {s.plant.actuator}",
        f"  {'case':<13} {'CTC (Lambda=' + format(out['lambda'], 'g') + ')':<36} PID-FF (Table 3)",
    ]
    for row in out["cases"]:
        lines.append(f"  {row['case']:<13} {cell(row['ctc']):<36} {cell(row['pid-ff'])}")
    return out, "\n".join(lines)


def register(sub, common) -> None:
    p = sub.add_parser(
        "simulate",
        parents=[common],
        help="one closed-loop run and its metrics",
        description="Simulate the paper's trajectory once; prints Eq. 24 and the other metrics. "
        f"Exit status: 0 ok, {EXIT_DIVERGED} the run diverged (metrics not defined), 2 bad input.",
    )
    p.add_argument(
        "--controller",
        choices=CONTROLLERS + tuple(beyond.BEYOND),
        default="ctc",
        help="ctc (Computed Torque Control, Eqs. 10, 23; gain --lambda), pid-ff (PID with the static-curve "
        "feedforward; --gains), smc (sliding mode, Eq. 13) or ctc-rfpt (CTC with the RFPT block) (default ctc)",
    )
    beyond.add_options(p)
    beyond.add_gains_option(p)
    p.add_argument(
        "--lambda",
        dest="lam",
        type=opt.positive_float,
        default=opt.DEFAULT_LAMBDA,
        help=f"CTC gain Lambda, 1/s (default {opt.DEFAULT_LAMBDA:g}, the paper's simulated optimum)",
    )
    noise = p.add_mutually_exclusive_group()
    # default None, then DEFAULT_SEED: argparse takes "--seed 1" for the default 1 and would let it
    # pass with --no-noise
    noise.add_argument(
        "--seed",
        type=opt.nonneg_int,
        default=None,
        help=f"sensor-noise seed (default {DEFAULT_SEED}, as looplab simulate birotor)",
    )
    noise.add_argument("--no-noise", action="store_true", help="noise-free sensor")
    _add_model_options(p, single_run=True)
    p.add_argument("--save-trace", metavar="FILE.csv", default=None, help="write the time series (CSV)")
    p.add_argument("--plot", metavar="FILE.png", default=None, help="write a plot of reference, angle and u")
    p.add_argument("--save", action="store_true", help="save the run in the runs store (docs/runs.md)")
    p.add_argument("--store", metavar="DIR", default=None, help="runs store (default $LOOPLAB_STORE, else results/)")
    p.set_defaults(func=_simulate)

    p = sub.add_parser(
        "sweep",
        parents=[common],
        help="CTC Lambda sweep over noise seeds (Fig. 8-9)",
        description="Eq. 24 mean and spread per Lambda over noise seeds, and the best Lambda.",
    )
    p.add_argument(
        "--lambdas",
        type=opt.lambda_list,
        default=list(PAPER_LAMBDAS),
        help="comma-separated Lambdas, 1/s, each once (default the paper's 1.75,2,2.25,2.5,2.75,3)",
    )
    p.add_argument(
        "--seeds", type=opt.positive_int, default=DEFAULT_SEEDS, help=f"number of noise seeds (default {DEFAULT_SEEDS})"
    )
    p.add_argument("--scheduler", default=None, help="Dask scheduler address, or 'local'")
    _add_model_options(p)
    p.set_defaults(func=_sweep)

    p = sub.add_parser(
        "robustness",
        parents=[common],
        help="CTC and PID-FF on altered plants (Fig. 16)",
        description="Both controllers keep the nominal model while the plant is altered.",
    )
    p.add_argument(
        "--seeds", type=opt.positive_int, default=DEFAULT_SEEDS, help=f"number of noise seeds (default {DEFAULT_SEEDS})"
    )
    p.add_argument("--factor", type=opt.positive_float, default=0.25, help="relative change (default 0.25)")
    p.add_argument("--tau-factor", type=opt.positive_float, default=2.5, help="dead-time multiplier (default 2.5)")
    p.add_argument("--scheduler", default=None, help="Dask scheduler address, or 'local'")
    _add_model_options(p, with_set=False)
    p.set_defaults(func=_robustness)
