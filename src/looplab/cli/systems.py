"""``looplab list | simulate PLANT | sweep PLANT``: commands derived from the registry.

Every registered plant and controller is reachable without a line here naming it:
``simulate`` resolves ``--set NAME=VALUE`` against the plant's parameters, the
controller's parameters and the scenario's fields (:func:`looplab.registry.split_settings`).
``--plugin FILE.py`` (or ``LOOPLAB_PLUGINS``) imports modules that register more plants.
"""

from __future__ import annotations

import inspect
import itertools
import math
import re
import time
from typing import Any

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

        try:
            pm = load_plant(args.plant)
        except ValueError as exc:  # --json names the plant file and its path
            from .options import OptionError

            raise OptionError("plant", args.plant, str(exc).splitlines()[0] if str(exc) else "bad plant file") from None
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
    from .options import backend_fields

    payload = {
        "plant": pm.name,
        "controller": cm.name,
        "seed": args.seed,
        **backend_fields(args.backend),  # what ran ("auto": numba where cached, else python)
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
    for key in ("trace", "plot"):  # where the files went
        if key in payload:
            lines.append(f"  {key}: {payload[key]}")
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
    if args.scheduler is not None:  # a typo must not wait for the plant's set-up
        from ..engine.distributed import check_scheduler
        from .options import OptionError

        try:
            check_scheduler(args.scheduler)
        except ValueError as exc:
            raise OptionError("scheduler", args.scheduler, "--" + str(exc)) from None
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
    from ..core import progress

    t0 = time.perf_counter()
    with progress.label(f"sweep {pm.name}"):  # a bar over the runs at a terminal (core/progress.py)
        res = pm.batch(runs, seeds, backend=args.backend, scheduler=args.scheduler)
    wall = time.perf_counter() - t0
    import statistics  # here: only a sweep's summary needs it (decimal, fractions: ~2 ms of a start)

    rows = []
    n = len(seeds)
    for i, pt in enumerate(points):
        ok = [m["iae"] for m in res[i] if m["status"] == "ok"]
        # exactly rounded: runs that agree to the bit give sd 0 (not 1e-14 of a rounded sum)
        mean = statistics.fmean(ok) if ok else None
        sd = statistics.stdev(ok) if len(ok) > 1 and all(map(math.isfinite, ok)) else None
        rows.append({**pt, "iae_mean": mean, "iae_sd": sd, "runs": n, "diverged": n - len(ok)})
    payload = {
        "plant": pm.name,
        "controller": cm.name,
        "seeds": n,
        "backend": args.backend,
        "scheduler": args.scheduler,
        "rows": rows,
        "runs": n * len(points),
        "batch_wall_s": wall,
    }
    head = [k for k, _ in axes]
    lines = ["  ".join(f"{h:>14}" for h in [*head, "IAE mean", "IAE sd", "diverged"])]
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
    if getattr(args, "plant", None):
        return _list_plant(R, args.plant, args.controller)
    if getattr(args, "controller", None):
        raise ValueError(f"--controller {args.controller!r}: give the plant too (looplab list PLANT --controller NAME)")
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
        f"  {n:<16} {m.summary}"
        + (f" (own controllers: {', '.join(sorted(m.controllers))})" if m.controllers else "")
        + (f" (scenarios: {', '.join(m.scenarios())})" if m.scenarios() else "")
        for n, m in plants.items()
    ]
    lines += ["controllers (any plant):"] + [f"  {n:<16} {m.summary}" for n, m in ctrls.items()]
    lines += ["studies (looplab reproduce NAME):"] + [f"  {n:<16} {m.summary}" for n, m in studies.items()]
    lines.append("looplab list PLANT: a plant's parameters (defaults, units, bounds), controllers and scenarios")
    return payload, "\n".join(lines)


# -- looplab list PLANT: what `simulate PLANT --set` takes ------------------------------------
_SECTION = re.compile(r"^(Attributes|Parameters)\n-{3,}\n", re.M)
_SETTABLE_SCENARIO = None  # the Scenario fields --set takes: registry.split_settings's


def _doc_entries(cls) -> dict:
    """name -> (description, shared): the numpydoc ``Attributes``/``Parameters`` entries of a
    dataclass and its bases; ``shared`` when one entry names several fields (``c0, c1 : float``)."""
    out: dict = {}
    for klass in reversed(cls.__mro__):
        doc = klass.__dict__.get("__doc__")
        if not doc:
            continue
        text = inspect.cleandoc(doc)
        m = _SECTION.search(text)
        if not m:
            continue
        names, desc = None, []  # type: ignore[var-annotated]

        def flush(names, desc):
            if names:
                d = " ".join(desc).strip()
                parts = _top_level_parts(_first_sentence(d))
                # "sigma, oversample : noise, readings per period": one part each; but "zeta_wide,
                # zeta_narrow : Damping of ... filters, 1" is one text with its unit
                each = len(names) > 1 and len(parts) == len(names) and not any(_unit_like(p) for p in parts)
                for i, n in enumerate(names):
                    out[n] = (parts[i], False) if each else (d, len(names) > 1)

        for line in text[m.end() :].splitlines():
            if line and not line.startswith(" "):
                if re.fullmatch(r"-{3,}", line.strip()):  # the next section's underline
                    names = None
                    break
                flush(names, desc)
                names, desc = [n.strip() for n in line.split(" : ")[0].split(",")], []
            elif line.strip():
                desc.append(line.strip())
            else:
                flush(names, desc)
                names, desc = None, []
        flush(names, desc)
    return out


def _top_level_parts(text: str) -> list[str]:
    """``text`` split at the commas outside parentheses."""
    parts, depth, cur = [], 0, ""
    for ch in text:
        depth += ch in "([{"
        depth -= ch in ")]}"
        if ch == "," and depth == 0:
            parts.append(cur.strip())
            cur = ""
        else:
            cur += ch
    return [*parts, cur.strip()]


def _first_sentence(text: str) -> str:
    return re.split(r"(?<=[a-z0-9)\]`])\.\s+(?=[A-Z`(])", text, maxsplit=1)[0].rstrip(".")


#: words a unit is made of besides short symbols (kg, m3, deg, ...)
_UNIT_WORDS = {"per", "min", "mol", "degC", "kWh", "output", "command", "unit", "units", "time"}
_NOT_UNIT_WORDS = {"or", "and", "the", "of", "a", "an", "to", "at", "if", "in", "on", "by", "is"}


def _unit_like(text: str) -> bool:
    """``kg m^2``, ``N m s/deg``, ``mol % per lb/min``, ``1``: short symbols, numbers and a few
    words; not a word such as ``quantisation``."""
    text = text.strip()
    if not (0 < len(text) <= 20 and re.fullmatch(r"[A-Za-z0-9^/%*. \-]+", text)):
        return False
    if text.startswith(".") or "..." in text:  # a list of units ("s, s/deg, ... s/deg^4"), one per field
        return False
    tokens = [t for t in re.split(r"[ /*^.\-]+", text) if t]
    if not tokens or len(text.split()) > 4 or _NOT_UNIT_WORDS & set(tokens):  # "A" is an ampere, "a" a word
        return False
    return all(t.isdigit() or t == "%" or t in _UNIT_WORDS or re.fullmatch(r"[A-Za-z]{1,3}\d?", t) for t in tokens)


def _unit(desc: str) -> str | None:
    """The unit a description ends its first sentence with (``Viscous damping, N m s/deg.``),
    or None when it names none."""
    head = _first_sentence(desc)
    if ", " not in head:
        return None
    tail = re.sub(r"\s*\([^()]*\)", "", head.rsplit(", ", 1)[1]).split(";")[0].strip()
    return tail if _unit_like(tail) else None


def _bound_text(message: str, name: str) -> str | None:
    """``"theta=0: must be > 0"`` -> ``"> 0"``; the message's own words where it is not a
    plain inequality; None when the message is about another field."""
    m = re.match(rf"\s*{re.escape(name)}=\S+?:\s*(.*)", message)
    if not m:
        return None
    text = m.group(1).strip().rstrip(".")
    interval = re.search(r"in \s*[\[(]\s*-?[\d.e+-]+\s*,\s*-?[\d.e+-]+\s*[\])]", text)
    if interval:
        return interval.group(0)
    ineq = re.findall(r"([<>]=?)\s*(-?\d[\d.e+-]*)", text)
    if len(ineq) == 1:
        return f"{ineq[0][0]} {ineq[0][1]}"
    return text


def _bounds(cls, name: str, default, base: dict) -> str | None:
    """The bounds ``cls`` enforces on ``name``, found by asking it: the messages of the
    values it refuses among 0, -1 and (a float) 1e12, or an unknown word (text)."""
    if isinstance(default, bool) or not (isinstance(default, (int, float, str))):
        return None
    if isinstance(default, str):
        probes: list = ["nosuch"]
    else:  # a whole number is a count or an order: no huge probe (it may size an array)
        probes = [0, -1] if isinstance(default, int) else [0.0, -1.0, 1e12]
    found = []
    for v in probes:
        try:
            cls(**{**base, name: v})
        except (ValueError, TypeError) as exc:
            t = _bound_text(str(exc).splitlines()[0] if str(exc) else "", name)
            if t and t not in found:
                found.append(t)
    return "; ".join(found) or None


def _field_rows(cls, defaults: dict | None = None, only=None, time_unit: str | None = None, specs=None) -> list[dict]:
    """One row per field of the dataclass ``cls``: name, default, unit, bounds, description; a
    field holding a nested record (BSM1's ``asm1``) as one row per field of it, by dotted path.
    Unit, bounds and meaning are the declared ones (:func:`looplab.core.params.param`); a
    field declared without them falls back to its docstring's unit and to asking the class
    which values it refuses. ``specs``: declared specs by name for a class that has none."""
    import dataclasses

    from ..core.jsonable import to_jsonable
    from ..core.params import default_of, spec_of

    defaults = dict(defaults or {})
    rows: list[dict] = []

    def walk(klass, inst, prefix: str, base: dict):
        docs = _doc_entries(klass)
        for f in dataclasses.fields(klass):
            path = prefix + f.name
            if only is not None and path not in only:
                continue
            if path in defaults:
                d = defaults[path]
            elif inst is not None:
                d = getattr(inst, f.name)
            else:
                d = default_of(f)
                d = None if d is dataclasses.MISSING else d
            if dataclasses.is_dataclass(d) and not isinstance(d, type):
                walk(type(d), d, path + ".", {})
                continue
            spec = spec_of(f) or (specs or {}).get(path)
            desc = docs.get(f.name, ("where the values come from" if f.name == "source" else "", False))[0]
            if spec is not None and spec.doc:
                desc = spec.doc
            numeric: Any = isinstance(d, (int, float)) and not isinstance(d, bool)
            numeric = numeric or (isinstance(d, tuple) and d and all(isinstance(v, (int, float)) for v in d))
            if spec is not None and spec.unit:
                unit = spec.unit
            else:
                unit = _unit(desc) if (desc and numeric) else None  # a shared entry's unit is every field's
            if unit is None and time_unit and f.name in ("Ts", "duration", "t_control", "signal_dt", "metric_window"):
                unit = time_unit  # "Time is in the plant's time unit" (Scenario)
            if unit == "time unit" and time_unit:
                unit = time_unit
            if spec is not None:  # declared: its bounds, no probing
                bounds = spec.bounds_text()
            else:
                bounds = _bounds(klass, f.name, d, base)
            rows.append(
                {
                    "name": path,
                    "default": to_jsonable(d),
                    "unit": unit,
                    "bounds": bounds,
                    "description": desc,
                }
            )

    walk(cls, None, "", defaults)
    return rows


def _list_plant(R, name: str, controller: str | None):
    """``looplab list PLANT``: the names ``simulate PLANT --set`` takes, with their defaults."""
    import dataclasses

    pm = R.plant(name)
    ctrl = controller or pm.default_controller
    cm = R.get_controller(ctrl, pm)
    try:
        system = pm.system(pm.Params())
        units = dict(getattr(system, "units", None) or {})
        signals = {
            k: [{"name": n, "unit": units.get(n)} for n in getattr(system, k, ())]
            for k in ("outputs", "inputs", "disturbances")
        }
    except Exception:  # a plant that cannot build its records here: its parameters still list
        units, signals = {}, {}
    tu = units.get("time")
    scen = pm.scenario()
    settable = [
        f.name for f in dataclasses.fields(R.Scenario) if f.name not in ("reference", "noise", "disturbances", "signal")
    ]
    # the Scenario's bounds: those --set checks before any work (registry.split_settings); the
    # other fields are bounded by the engine's run-time checks only, so none is shown for them
    specs = R.scenario_specs()
    scen_rows = _field_rows(R.Scenario, R.describe(scen), only=settable, time_unit=tu, specs=specs)
    for r in scen_rows:
        r["bounds"] = r["bounds"] if r["name"] in specs else None
    generic = R.controllers()
    usable = {n: c.summary for n, c in pm.controllers.items()}
    usable.update({n: c.summary for n, c in generic.items() if not c.plants or pm.name in c.plants})
    crow = _field_rows(cm.Params, pm.controller_defaults(cm.name), time_unit=tu)
    payload = {
        "plant": pm.name,
        "summary": pm.summary,
        "source": pm.source,
        "time_unit": tu,
        "parameters": _field_rows(pm.Params),
        "signals": signals,
        "default_controller": pm.default_controller,
        "controllers": dict(sorted(usable.items())),
        "controller": {
            "name": cm.name,
            "settings": {r["name"]: {k: v for k, v in r.items() if k != "name"} for r in crow},
        },
        "scenarios": ["default", *pm.scenarios()],
        "scenario": {
            "reference": R.describe(scen).get("reference"),
            "fields": {r["name"]: {k: v for k, v in r.items() if k != "name"} for r in scen_rows},
        },
    }

    def table(rows):
        out = [] if rows else ["  (none)"]
        for r in rows:
            d = r["default"]
            shown = ",".join(f"{v:g}" if isinstance(v, float) else str(v) for v in d) if isinstance(d, list) else d
            shown = f"{shown:g}" if isinstance(shown, float) else str(shown)
            shown = shown if len(shown) <= 14 else shown[:11] + "..."
            out.append(
                f"  {r['name']:<16} {shown:<14} {r['unit'] or '-':<16} {r['bounds'] or '-':<14} "
                + _first_sentence(r["description"])[:70]
            )
        return out

    head = f"  {'name':<16} {'default':<14} {'unit':<16} {'bounds':<14} meaning"
    lines = [f"{pm.name}: {pm.summary}", f"  source: {pm.source}" if pm.source else ""]
    if tu:
        lines.append(f"  time unit: {tu}")
    for k in ("outputs", "inputs", "disturbances"):
        if signals.get(k):
            lines.append(
                f"  {k}: " + ", ".join(s["name"] + (f" [{s['unit']}]" if s["unit"] else "") for s in signals[k])
            )
    lines += [
        "plant parameters (--set plant.NAME=VALUE, or NAME where no other role has it; the defaults are the source's):",
        head,
        *table(payload["parameters"]),
    ]
    lines.append(f"controllers (--controller; default {pm.default_controller}):")
    lines += [f"  {n:<16} {s}" for n, s in payload["controllers"].items()]
    lines += [
        f"settings of controller {cm.name} (--set controller.NAME=VALUE; --controller NAME here lists another's):",
        head,
        *table(crow),
    ]
    lines.append("scenarios (--scenario): " + ", ".join(payload["scenarios"]))
    lines += ["scenario fields (--set scenario.NAME=VALUE; of the default scenario):", head, *table(scen_rows)]
    return payload, "\n".join(ln for ln in lines if ln)


def register(sub, common) -> None:
    from .options import positive_int

    def plugin(p):
        p.add_argument(
            "--plugin",
            action="append",
            metavar="FILE.py",
            help="import a module that registers plants or controllers (repeatable; also LOOPLAB_PLUGINS)",
        )

    p = sub.add_parser(
        "list",
        parents=[common],
        help="the registered plants, controllers and studies; with PLANT: what simulate PLANT --set takes",
        description="Without PLANT: the registered plants, controllers and studies. With PLANT: the plant's "
        "parameters (default, unit where its docstring gives one, the bounds it enforces), its signals, the "
        "controllers that run on it with the settings of one of them, its scenarios and the scenario fields: "
        "every name 'looplab simulate PLANT --set NAME=VALUE' takes.",
    )
    p.add_argument("plant", nargs="?", default=None, help="a registered plant (default: list them all)")
    p.add_argument(
        "--controller",
        default=None,
        metavar="NAME",
        help="with PLANT: list this controller's settings (default: the plant's default controller)",
    )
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
            "tuple values are comma-separated. 'looplab list PLANT' shows the names, defaults and units."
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
        if name == "simulate":
            from .options import add_backend_option

            add_backend_option(p)
        else:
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
            p.add_argument(
                "--scheduler",
                default=None,
                metavar="local|tcp://HOST:PORT",
                help="run the batch on a Dask cluster: 'local' (two worker processes on this machine) or "
                "a dask-scheduler's address; the numbers equal the run without it, bit for bit "
                "(README: running a large sweep on a cluster)",
            )
            p.set_defaults(func=_sweep)
