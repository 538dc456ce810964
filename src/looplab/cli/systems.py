"""``looplab list | simulate PLANT | sweep PLANT``: commands derived from the registry.

Every registered plant and controller is reachable without a line here naming it:
``simulate`` resolves ``--set NAME=VALUE`` against the plant's parameters, the
controller's parameters and the scenario's fields (:func:`looplab.registry.split_settings`).
``--plugin FILE.py`` (or ``LOOPLAB_PLUGINS``) imports modules that register more plants.
"""

from __future__ import annotations

import itertools
import math
import time

BACKENDS = ("numba", "python")
STATUS_EXIT = {"ok": 0, "diverged": 3, "bad_command": 3}


def _assignments(items) -> dict:
    out = {}
    for it in items or []:
        if "=" not in it:
            raise ValueError(f"--set {it!r}: need NAME=VALUE")
        k, v = it.split("=", 1)
        k = k.strip()
        if k in out:
            raise ValueError(f"--set {k}: given twice")
        out[k] = v
    return out


def _models(args):
    from .. import registry as R

    R.load_plugins(None)
    for p in getattr(args, "plugin", None) or []:
        R.load_plugins(p)
    if args.plant.endswith(".toml"):
        from ..plants.from_file import load_plant

        pm = load_plant(args.plant)
    elif args.plant.split(":", 1)[0].strip().lower() in ("tf", "fopdt") and ":" in args.plant:
        pm = _text_plant(args.plant)
    else:
        pm = R.plant(args.plant)
    cm = R.get_controller(args.controller or pm.default_controller, pm)
    return R, pm, cm


def _text_plant(text: str):
    """``"tf: exp(-0.5*s)/(s+1)^3"`` or ``"fopdt: k=1, T=2, theta=0.5"`` (as ``tune pid
    --plant`` reads them) as a plant object: one input ``u``, one output ``y``."""
    import control

    from ..plants.lti import from_lti
    from ..registry import SystemModel
    from ..tuning.pid_rules import parse_plant

    sp = parse_plant(text)
    sys = control.tf(list(sp.num), list(sp.den), inputs=["u"], outputs=["y"])
    plant = from_lti(sys, io_delay=[[sp.delay]], name="plant")
    return SystemModel(plant, summary=f"the transfer function {text.partition(':')[2].strip()}")


def _summary(res) -> dict:
    m = res.metrics
    out = {"status": m["status"], "t_stop": m["t_stop"], "iae": m.get("iae")}
    for k in ("outputs", "inputs"):
        if k in m:
            out[k] = m[k]
    return out


def _simulate(args):
    from .options import check_output

    check_output(args.plot, "--plot", kind="figure")
    check_output(args.save_trace, "--save-trace")
    R, pm, cm = _models(args)
    p, c, s = R.split_settings(_assignments(args.set), pm, cm, pm.scenario_named(args.scenario))
    t0 = time.perf_counter()
    res = pm.simulate(p, cm, c, s, seed=args.seed, backend=args.backend)
    wall = time.perf_counter() - t0
    payload = {
        "plant": pm.name,
        "controller": cm.name,
        "seed": args.seed,
        "backend": args.backend,
        **_summary(res),
        "settings": R.describe(c),
        "scenario": R.describe(s),
        "sim_wall_s": wall,
    }
    payload["exit_code"] = STATUS_EXIT.get(res.metrics["status"], 3)
    if res.metrics["status"] == "ok":
        payload["step_metrics"] = res.step_metrics()
    if args.check_step:
        chk = pm.step_check(p, cm, c, s, seed=args.seed, backend=args.backend)
        payload["step_check"] = chk
    if args.save_trace:
        from ..engine.result import write_trace_csv

        write_trace_csv(res, args.save_trace)  # headers with units: "alpha [deg]"
        payload["trace"] = args.save_trace
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        res.plot().savefig(args.plot, dpi=120)
        payload["plot"] = args.plot
    lines = [
        f"{pm.name} under {cm.name}: status {res.metrics['status']}"
        + (f" at t = {res.metrics['t_stop']:g}" if res.metrics["status"] != "ok" else "")
    ]
    for name, v in res.metrics.get("outputs", {}).items():
        if v["iae"] is not None:
            lines.append(f"  {name}: IAE {v['iae']:.6g}, ISE {v['ise']:.6g}, max |e| {v['max_abs_error']:.6g}")
    tu = getattr(res, "units", {}).get("time", "s")
    for name, sm in payload.get("step_metrics", {}).items():
        lines.append(_step_line(name, sm, tu))
    if "step_check" in payload:
        sc = payload["step_check"]
        order = "-" if sc["observed_order"] is None else f"{sc['observed_order']:.2f}"
        verdict = "ok" if sc["ok"] else "too coarse"
        lines.append(
            f"  inner step: {sc['substeps']} per period ({sc['integrator']}), "
            f"error ~{sc['error_estimate']:.2g} (observed order {order}): {verdict} "
            f"against {sc['tolerance']:.2g}"
        )
    return payload, "\n".join(lines)


def _step_line(name: str, sm: dict, tu: str) -> str:
    """One line of an output's step figures (the worst over its steps)."""
    s = sm["summary"]
    if not s["steps"]:
        return f"  {name}: no set-point step"

    def f(v, unit=""):
        return "never" if v is None else f"{v:.4g}{unit}"

    return (
        f"  {name}: {s['steps']} step(s): rise {f(s['rise_time_max'], ' ' + tu)}, settling "
        f"({100 * s['settling_band']:g} % band) {f(s['settling_time_max'], ' ' + tu)}, overshoot "
        f"{f(s['overshoot_pct_max'], ' %')}, undershoot {f(s['undershoot_pct_max'], ' %')}, steady-state error "
        f"{f(s['steady_state_error_max'], ' ' + sm['unit'] if sm['unit'] else '')} (worst step)"
    )


def _values(text: str) -> list[str]:
    """``a,b,c`` -> [a, b, c]; ``a,b;c,d`` -> [a,b | c,d] (``;`` separates tuple values)."""
    sep = ";" if ";" in text else ","
    vals = [v.strip() for v in text.split(sep) if v.strip()]
    if len(set(vals)) != len(vals):
        raise ValueError(f"--vary {text!r}: a value is listed twice")
    return vals


def _sweep(args):
    R, pm, cm = _models(args)
    base = _assignments(args.set)
    axes = []
    for it in args.vary or []:
        if "=" not in it:
            raise ValueError(f"--vary {it!r}: need NAME=V1,V2,...")
        k, v = it.split("=", 1)
        if k in base or any(k == a for a, _ in axes):
            raise ValueError(f"--vary {k}: also given by --set or another --vary")
        axes.append((k.strip(), _values(v)))
    if not axes:
        raise ValueError("--vary: give at least one NAME=V1,V2,... to sweep")
    seeds = list(range(1, args.seeds + 1))
    scenario = pm.scenario_named(args.scenario)
    points, runs = [], []
    for combo in itertools.product(*[vals for _, vals in axes]):
        st = {**base, **{k: v for (k, _), v in zip(axes, combo)}}
        p, c, s = R.split_settings(st, pm, cm, scenario)
        points.append(dict(zip([k for k, _ in axes], combo)))
        runs.append((p, cm, c, s))
    t0 = time.perf_counter()
    res = pm.batch(runs, seeds, backend=args.backend)
    wall = time.perf_counter() - t0
    rows = []
    n = len(seeds)
    for i, pt in enumerate(points):
        ok = [m["iae"] for m in res[i] if m["status"] == "ok"]
        mean = sum(ok) / len(ok) if ok else None
        sd = math.sqrt(sum((v - mean) ** 2 for v in ok) / (len(ok) - 1)) if len(ok) > 1 else None
        rows.append({**pt, "iae_mean": mean, "iae_sd": sd, "runs": n, "diverged": n - len(ok)})
    payload = {
        "plant": pm.name,
        "controller": cm.name,
        "seeds": n,
        "backend": args.backend,
        "rows": rows,
        "runs": n * len(points),
        "batch_wall_s": wall,
    }
    head = [k for k, _ in axes]
    lines = ["  ".join(f"{h:>14}" for h in head + ["IAE mean", "IAE sd", "diverged"])]
    for r in rows:
        cells = [str(r[h]) for h in head] + [
            "-" if r["iae_mean"] is None else f"{r['iae_mean']:.6g}",
            "-" if r["iae_sd"] is None else f"{r['iae_sd']:.3g}",
            f"{r['diverged']}/{n}",
        ]
        lines.append("  ".join(f"{c:>14}" for c in cells))
    return payload, "\n".join(lines)


def _list(args):
    from .. import registry as R

    R.load_plugins(None)
    for p in getattr(args, "plugin", None) or []:
        R.load_plugins(p)
    plants = R.plants()
    ctrls = R.controllers()
    studies = R.studies()
    payload = {
        "plants": {
            n: {
                "summary": m.summary,
                "source": m.source,
                "default_controller": m.default_controller,
                "own_controllers": sorted(m.controllers),
                "scenarios": ["default", *m.scenarios()],
            }
            for n, m in plants.items()
        },
        "controllers": {n: m.summary for n, m in ctrls.items()},
        "studies": {n: m.summary for n, m in studies.items()},
    }
    lines = ["plants:"] + [
        f"  {n:<14} {m.summary}"
        + (f" (own controllers: {', '.join(sorted(m.controllers))})" if m.controllers else "")
        + (f" (scenarios: {', '.join(m.scenarios())})" if m.scenarios() else "")
        for n, m in plants.items()
    ]
    lines += ["controllers (any plant):"] + [f"  {n:<14} {m.summary}" for n, m in ctrls.items()]
    lines += ["studies (looplab reproduce NAME):"] + [f"  {n:<14} {m.summary}" for n, m in studies.items()]
    return payload, "\n".join(lines)


def register(sub, common) -> None:
    from .options import positive_int

    def plugin(p):
        p.add_argument(
            "--plugin",
            action="append",
            metavar="FILE.py",
            help="import a module that registers plants or controllers (repeatable; also LOOPLAB_PLUGINS)",
        )

    p = sub.add_parser("list", parents=[common], help="the registered plants, controllers and studies")
    plugin(p)
    p.set_defaults(func=_list)
    for name, helptext in (
        ("simulate", "simulate a registered plant under a controller"),
        ("sweep", "sweep settings of a registered plant over seeds (compiled batch)"),
    ):
        p = sub.add_parser(
            name,
            parents=[common],
            help=helptext,
            description=helptext + ". --set NAME=VALUE takes a plant parameter, a controller "
            "parameter or a scenario field (Ts, duration, substeps, integrator, sigma, ...); "
            "tuple values are comma-separated. 'looplab list' shows the names."
            + (
                " Exit status: 0 ok, 3 the run diverged or the controller gave a bad command, 2 bad input."
                if name == "simulate"
                else ""
            ),
        )
        p.add_argument(
            "plant",
            help="registered plant name (see 'looplab list'), or a plant file FILE.toml "
            "(a linear plant: docs/adding-a-plant.md)",
        )
        p.add_argument("--controller", default=None, help="controller name (default: the plant's)")
        p.add_argument("--set", action="append", metavar="NAME=VALUE", help="a setting (repeatable)")
        p.add_argument(
            "--scenario",
            default=None,
            metavar="NAME",
            help="one of the plant's named scenarios (default: its default; 'looplab list' names them)",
        )
        p.add_argument("--backend", choices=BACKENDS, default="numba", help="numba (compiled, default) or python")
        plugin(p)
        if name == "simulate":
            p.add_argument("--seed", type=int, default=1, help="noise seed (default 1)")
            p.add_argument("--plot", default=None, help="write a figure (PNG, PDF or SVG)")
            p.add_argument("--save-trace", default=None, help="write the traces as CSV")
            p.add_argument(
                "--check-step",
                action="store_true",
                help="also run with 2x and 4x the inner steps and report the step's error estimate "
                "(Richardson) and the observed order",
            )
            p.set_defaults(func=_simulate)
        else:
            p.add_argument(
                "--vary",
                action="append",
                metavar="NAME=V1,V2,...",
                help="values of a setting (repeatable: the grid of all combinations); a value listed "
                "twice is an error; separate tuple values with ';'",
            )
            p.add_argument("--seeds", type=positive_int, default=10, help="noise seeds per point (default 10)")
            p.set_defaults(func=_sweep)
