"""``looplab bsm1 steady-state`` and ``looplab bsm1 simulate`` (the BSM1 benchmark runs)."""

from __future__ import annotations

HELP = "BSM1 activated-sludge benchmark: steady state, dry/rain/storm runs, the days 7-14 evaluation"


def _positive(name):
    import argparse  # argparse reports an ArgumentTypeError's own text (a ValueError as "invalid conv value")

    def conv(v):
        try:
            x = float(v)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name}={v!r}: must be a number") from None
        if not (x > 0 and x < float("inf")):
            raise argparse.ArgumentTypeError(f"{name}={v!r}: must be a finite number > 0")
        return x

    return conv


def _steady(args):
    from .model import effluent, reactor, settler_tss
    from .simulate import steady_state

    if args.influent != "constant":
        raise ValueError(
            f"--influent={args.influent!r}: the steady state needs the constant influent (allowed: constant)"
        )
    ss = steady_state(args.days, method=args.method, backend=args.backend)
    x = ss["x"]
    payload = {
        "influent": "constant",
        "days": ss["days"],
        "method": ss["method"],
        "engine_days": ss["engine_days"],
        "residual": ss["residual"],
        "effluent": {k: float(v) for k, v in effluent(x).items()},
        "reactors": [{k: float(v) for k, v in reactor(x, r).items()} for r in range(1, 6)],
        "settler_tss": [float(v) for v in settler_tss(x)],
    }
    e = payload["effluent"]
    lines = [
        f"BSM1 open loop, constant influent, steady state ({ss['method']}: {ss['engine_days']:g} d on the engine"
        + (", then Newton)" if ss["method"] == "polish" else ")")
        + f"; max |dx/dt| = {ss['residual']:.2e}",
        "effluent [g/m3]: " + ", ".join(f"{k} {v:.4f}" for k, v in e.items()),
    ]
    for r, d in enumerate(payload["reactors"], 1):
        lines.append(f"reactor {r}: " + ", ".join(f"{k} {v:.4g}" for k, v in d.items()))
    lines.append("settler TSS (top..bottom) [g/m3]: " + ", ".join(f"{v:.2f}" for v in payload["settler_tss"]))
    return payload, "\n".join(lines)


def _simulate(args):
    from .benchmark import benchmark_run

    try:
        out = benchmark_run(
            influent_kind=args.influent,
            control=args.control,
            path=args.influent_file,
            days=args.days,
            Ts=args.Ts,
            sensor=args.sensor,
            backend=args.backend,
            jacobian_every=args.jacobian_every,
            start=args.start,
        )
    except ValueError as exc:
        msg = str(exc).splitlines()[0] if str(exc) else ""
        if args.influent_file and msg.startswith("influent file"):  # --json names the option and the file
            from ...cli.options import OptionError

            raise OptionError("--influent-file", args.influent_file, msg) from None
        raise
    out.pop("result")
    ev = out["evaluation"]
    a = ev["effluent_avg"]
    origin = "the steady state" if out["start"] == "steady-state" else "a first 14-day dry run"
    text = "\n".join(
        [
            f"BSM1 {args.influent} influent, control {args.control}, {args.days:g} d from {origin}, "
            f"evaluation days {ev['window_d'][0]:g}-{ev['window_d'][1]:g} ({out['wall_s']:.1f} s)",
            f"EQ {ev['eq']:.1f} kg PU/d | AE {ev['ae']:.2f} kWh/d (Eq. 35, K_La in 1/h) "
            f"[{ev['ae_bsm1_2008']:.1f} by the 2008 formula] | PE {ev['pe']:.1f} kWh/d [{ev['pe_bsm1_2008']:.1f}]",
            "effluent averages [g/m3]: " + ", ".join(f"{k} {v:.3f}" for k, v in a.items()),
            "violations (% of time): "
            + ", ".join(f"{k} {v['percent']:.2f} ({v['count']}x)" for k, v in ev["violations"].items()),
        ]
    )
    return out, text


def register(sub, common) -> None:
    from .influent import KINDS
    from .simulate import CONTROLS

    p = sub.add_parser("steady-state", parents=[common], help="open-loop steady state under the constant influent")
    p.add_argument("--influent", default="constant", choices=["constant"], help="influent (constant only; the default)")
    p.add_argument("--days", type=_positive("--days"), default=200.0, help="days of constant influent (default 200)")
    p.add_argument(
        "--method",
        default="polish",
        choices=["polish", "engine"],
        help="polish: 10 d on the engine then Newton (default); engine: all days on the engine (minutes)",
    )
    p.add_argument(
        "--backend", default="numba", choices=["numba", "python"], help="numba (compiled, default) or python"
    )
    p.set_defaults(func=_steady)
    p = sub.add_parser(
        "simulate", parents=[common], help="a dynamic influent from the steady state, days 7-14 evaluated"
    )
    p.add_argument(
        "--influent",
        default="dry",
        choices=[k for k in KINDS if k != "constant"],
        help="the BSM1 dynamic influent: dry, rain (shipped files) or storm (--influent-file) (default dry)",
    )
    p.add_argument("--influent-file", default=None, metavar="FILE", help="the influent file (needed for storm)")
    p.add_argument(
        "--control",
        default="default",
        choices=list(CONTROLS),
        help="default: the BSM1 default strategy (PI on S_O,5 by K_La5, PI on S_NO,2 by Q_intr); open-loop: "
        "the commands (K_La1-5, Q_intr, Q_r, Q_w) held at BSM1's open-loop values (default default)",
    )
    p.add_argument(
        "--days",
        type=_positive("--days"),
        default=14.0,
        help="simulated days (default 14); evaluated: days 7-14, or the second half of a shorter run",
    )
    p.add_argument(
        "--Ts", type=_positive("--Ts"), default=None, help="controller period / ROS2 step, d (default 1/2880 d = 30 s)"
    )
    p.add_argument(
        "--sensor",
        default="ideal",
        choices=["ideal", "cost2002"],
        help="nitrate sensor: ideal or cost2002 (10 min dead time, sd 0.1 g N/m3) (default ideal)",
    )
    p.add_argument(
        "--start",
        default="steady-state",
        choices=["steady-state", "dry-after-dry"],
        help="closed loop: from the constant influent's equilibrium (default), or after a first 14-day dry run "
        "(the protocol)",
    )
    p.add_argument(
        "--jacobian-every",
        type=int,
        default=1,
        help="ROS2 steps on one Jacobian (default 1; 5 keeps the 14-day averages within 0.03 %% at 30 s)",
    )
    p.add_argument(
        "--backend", default="numba", choices=["numba", "python"], help="numba (compiled, default) or python"
    )
    p.set_defaults(func=_simulate)
