"""``looplab tune pid`` (classical rules for a SISO plant, with margins) and ``looplab tune
multiloop`` (BLT, Ziegler-Nichols, SIMC per loop and the data-driven loop-shaping design
on the Wood-Berry column)."""

from __future__ import annotations

import argparse
import math

from .options import operating_value

PLANTS_ML = ("wood-berry", "wood-berry-ch07")
METHODS_ML = ("blt", "zn", "simc", "ddls")


def _fmt(v, spec=".4g") -> str:
    return "-" if v is None or (isinstance(v, float) and not math.isfinite(v)) else format(v, spec)


def _pid(args):
    from ..tuning import pid_rules as R

    if args.rule not in R.RULES:
        raise ValueError(f"--rule {args.rule!r}: allowed {', '.join(R.RULES)}")
    at = {}
    for k, v in args.at or []:
        if k in at:
            raise ValueError(f"--at {k}: given twice")
        at[k] = v
    if args.plugin:
        from .. import registry

        for path in args.plugin:
            registry.load_plugins(path)
    plant = R.parse_plant(args.plant, at=at or None)
    _check_stable_for_rule(plant, args.plant, args.rule, R.RULES)
    g = R.tune(
        plant,
        args.rule,
        args.form,
        lam=args.lam,
        tau_c=args.tau_c,
        phase_margin=args.phase_margin,
        ti_ratio=args.ti_ratio,
    )
    mg = R.margins(plant, g)
    payload = {
        "plant": {"num": list(plant.num), "den": list(plant.den), "delay": plant.delay, "text": args.plant},
        "rule": g.rule,
        "form": g.form,
        "kp": g.kp,
        "ki": g.ki,
        "kd": g.kd,
        "Ti": None if not math.isfinite(g.Ti) else g.Ti,
        "Td": g.Td,
        "model": g.model,
        "margins": mg,
    }
    lines = [f"{g.rule} {g.form} for {args.plant}"]
    tu = (plant.point or {}).get("time_unit", "time unit")
    if plant.point is not None:
        payload["plant"]["operating_point"] = plant.point
        pt = plant.point
        if "outputs" in pt:
            lines.append(
                "  linearised at "
                + ", ".join(f"{k} = {v:.4g}" for k, v in pt["outputs"].items())
                + " with "
                + ", ".join(f"{k} = {v:.4g}" for k, v in pt["inputs"].items())
            )
        else:
            lines.append(f"  {pt['how']}")
    lines.append(
        f"  plant: ({_poly(plant.num)}) / ({_poly(plant.den)})" + (f" e^(-{plant.delay:g} s)" if plant.delay else "")
    )
    lines += [
        f"  kp = {g.kp:.4g}   ki = {g.ki:.4g}   kd = {g.kd:.4g}   (Ti = {_fmt(g.Ti)}, Td = {_fmt(g.Td)})",
        "  model: " + ", ".join(f"{k} = {_fmt(v) if isinstance(v, float) else v}" for k, v in g.model.items()),
        f"  margins: GM = {_fmt(mg['gm'])} ({_fmt(mg['gm_db'], '.3g')} dB) at {_fmt(mg['wcg'])} rad/{tu}, "
        f"PM = {_fmt(mg['pm_deg'], '.3g')} deg at {_fmt(mg['wcp'])} rad/{tu}, Ms = {mg['ms']:.3g}, "
        f"closed loop {'stable' if mg['stable'] else 'UNSTABLE'}",
    ]
    return payload, "\n".join(lines)


def _check_stable_for_rule(plant, text: str, rule: str, rules) -> None:
    """The step-response rules (all but zn-ultimate and pidtune) model the plant by its
    open-loop step response: an unstable plant has none, so say that, not what the model's
    fit then trips over ("T=-1.0: must be > 0")."""
    step_rules = [r for r in rules if r not in ("zn-ultimate", "pidtune")]
    if rule not in step_rules:
        return
    poles = [p for p in plant.poles() if p.real > 1e-9 * max(1.0, abs(p))]
    if not poles:
        return
    p = max(poles, key=lambda z: z.real)
    at = f"{p.real:.4g}" if abs(p.imag) <= 1e-9 * max(1.0, abs(p)) else f"{p.real:.4g} +- {abs(p.imag):.4g}j"
    raise ValueError(
        f"--plant {text!r}: the plant is unstable (pole at s = {at}); --rule {rule} tunes from the open-loop "
        f"step response and needs a stable plant (so do {', '.join(r for r in step_rules if r != rule)})"
    )


def _poly(c) -> str:
    n = len(c) - 1
    terms = [f"{v:.4g}" + (f" s^{n - k}" if n - k > 1 else " s" if n - k == 1 else "") for k, v in enumerate(c) if v]
    return " + ".join(terms).replace("+ -", "- ") or "0"


def _plant_ml(name: str):
    from ..plants import wood_berry as W  # registers both columns (looplab list, simulate)
    from ..tuning.multiloop import wood_berry_matrix

    if name not in PLANTS_ML:
        raise ValueError(f"--plant {name!r}: allowed {', '.join(PLANTS_ML)}")
    return wood_berry_matrix({"wood-berry": W.WoodBerry, "wood-berry-ch07": W.WoodBerryCh07}[name].Params())


def _multiloop(args):
    from ..tuning import multiloop as M

    if args.method not in METHODS_ML:
        raise ValueError(f"--method {args.method!r}: allowed {', '.join(METHODS_ML)}")
    G = _plant_ml(args.plant)
    if args.method == "ddls":
        return _ddls(args)
    K = {"blt": M.blt, "zn": M.zn_per_loop, "simc": M.simc_per_loop}[args.method](G)
    ev = M.evaluate(G, K)
    payload = {
        "plant": args.plant,
        "method": args.method,
        "k_c": list(K.kc),
        "tau_i": list(K.tau_i),
        "k_p": list(K.kp),
        "k_i": list(K.ki),
        "rga": M.rga(G.dc()).tolist(),
        "info": K.info,
        "evaluation": ev,
    }
    lines = [
        f"{args.method} multi-loop PI on {args.plant} (time in min)",
        "  k_c   = " + ", ".join(f"{v:.4g}" for v in K.kc),
        "  tau_I = " + ", ".join(f"{v:.4g}" for v in K.tau_i) + " min",
    ]
    if args.method == "blt":
        lines.append(f"  F = {K.info['F']:.4g}, L_cm = {K.info['Lcm_db']:.3g} dB at {K.info['w_peak']:.3g} rad/min")
    lines.append(
        f"  RGA(0)[0,0] = {payload['rga'][0][0]:.4g}; max sigma(S_I) = {ev['max_sigma_S_I']:.3g}, "
        f"max sigma(T_I) = {ev['max_sigma_T_I']:.3g}, L_cm = {ev['Lcm_db']:.3g} dB, "
        f"closed loop {'stable' if ev['stable'] else 'UNSTABLE'}"
    )
    return payload, "\n".join(lines)


def _ddls(args):
    from ..studies.ch07.experiment import DesignOptions, design_from_engine

    if args.plant != "wood-berry-ch07":
        raise ValueError(
            f"--plant {args.plant!r} with --method ddls: the chapter's design needs the sign-changed column "
            "(use --plant wood-berry-ch07)"
        )
    opts = DesignOptions(variant=args.variant, noise_var=args.noise_var, seed=args.seed, substeps=1)
    out = design_from_engine(opts, backend=args.backend)
    K = out["gains"]
    payload = {
        "plant": args.plant,
        "method": "ddls",
        "variant": args.variant,
        "k_p": list(K.kp),
        "k_i": list(K.ki),
        "k_d": list(K.kd),
        "lowpass": K.tf,
        "options": out["options"],
        "lp": out["lp"],
        "evaluation": out["evaluation"],
    }
    lines = [
        f"data-driven loop shaping ({args.variant}) on {args.plant}, noise variance {args.noise_var:g}, seed {args.seed}",
        "  k_p = " + ", ".join(f"{v:.4g}" for v in K.kp),
        "  k_i = " + ", ".join(f"{v:.4g}" for v in K.ki),
    ]
    if args.variant == "pid":
        lines.append("  k_d = " + ", ".join(f"{v:.4g}" for v in K.kd) + f"   (times 1/({K.tf:g} s + 1))")
    ev = out["evaluation"]
    lines.append(
        f"  max sigma(S_I) = {ev['max_sigma_S_I']:.3g}, max sigma(T_I) = {ev['max_sigma_T_I']:.3g}, "
        f"closed loop {'stable' if ev['stable'] else 'UNSTABLE'}"
    )
    return payload, "\n".join(lines)


def _nonneg(text):
    v = float(text)
    if not (math.isfinite(v) and v >= 0):
        raise argparse.ArgumentTypeError(f"{text!r} is not allowed: must be a number >= 0")
    return v


def _pos(text):
    v = float(text)
    if not (math.isfinite(v) and v > 0):
        raise argparse.ArgumentTypeError(f"{text!r} is not allowed: must be a number > 0")
    return v


def register(sub, common) -> None:
    from ..tuning.pid_rules import RULES

    p = sub.add_parser(
        "pid",
        parents=[common],
        help="classical PID tuning rules for a SISO plant, with margins",
        description="Tune a P/PI/PID for a SISO plant by a classical rule; margins by python-control "
        "on the exact loop (dead time evaluated exactly).",
    )
    p.add_argument(
        "--plant",
        required=True,
        help="'tf: 1/(s+1)^3', 'tf: 12.8*exp(-1*s)/(16.7*s+1)', 'fopdt: k=1, T=2, theta=0.5', "
        "'plant: NAME, OUTPUT, INPUT' (a registered plant's element; a nonlinear one linearised at --at) "
        "or 'step: FILE.csv, u=1' (a FOPDT fit of a recorded step)",
    )
    p.add_argument(
        "--at",
        action="append",
        type=operating_value,
        metavar="NAME=VALUE",
        help="'plant:' form: the operating point, an output or input at a value (repeatable; default: each "
        "output the plant's scenario references, at its first set point)",
    )
    p.add_argument(
        "--plugin",
        action="append",
        metavar="FILE.py",
        help="import a module that registers plants (repeatable; also LOOPLAB_PLUGINS)",
    )
    p.add_argument("--rule", required=True, help=f"one of {', '.join(RULES)}")
    p.add_argument("--form", default=None, choices=("P", "PI", "PID"), help="controller form (default: the rule's)")
    p.add_argument(
        "--lam",
        type=_pos,
        default=None,
        help="imc: closed-loop time constant, plant's time unit (default max(theta, 0.1 T))",
    )
    p.add_argument(
        "--tau-c", dest="tau_c", type=_pos, default=None, help="simc: tau_c, plant's time unit (default theta)"
    )
    p.add_argument("--phase-margin", type=_pos, default=None, help="pidtune: target phase margin, deg (default 60)")
    p.add_argument(
        "--ti-ratio",
        type=_pos,
        default=None,
        help="pidtune: keep the integral corner 1/Ti at or above wc/TI_RATIO (default 3; larger for "
        "oscillatory plants)",
    )
    p.set_defaults(func=_pid)

    p = sub.add_parser(
        "multiloop",
        parents=[common],
        help="multi-loop PI/PID for the Wood-Berry column: BLT, ZN, SIMC or data-driven loop shaping",
        description="Decentralised PI tuning of a 2x2 column with dead times, evaluated with the dead "
        "times exact (max singular values of S_I, T_I; Luyben's biggest log modulus).",
    )
    p.add_argument(
        "--plant",
        default="wood-berry",
        help="wood-berry (Wood and Berry 1973) or wood-berry-ch07 (the chapter-7 variant of Eq. 53), the "
        "registered plants of those names (default wood-berry)",
    )
    p.add_argument("--method", required=True, help=f"one of {', '.join(METHODS_ML)}")
    p.add_argument(
        "--variant", default="pi", choices=("pi", "pid"), help="ddls: Eq. 54 PI or Eq. 55 PID + lowpass (default pi)"
    )
    p.add_argument(
        "--noise-var", type=_nonneg, default=1e-4, help="ddls: measurement-noise variance, (mol %%)^2 (default 1e-4)"
    )
    p.add_argument("--seed", type=int, default=0, help="ddls: noise seed (default 0)")
    p.add_argument(
        "--backend", default="python", choices=("python", "numba"), help="ddls: engine backend (default python)"
    )
    p.set_defaults(func=_multiloop)

    p = sub.add_parser(
        "robust",
        parents=[common],
        help="robust gains of any plant's controller over seeds and a box on named plant parameters",
        description="Choose the named gains of a controller minimising the mean or worst IAE over noise "
        "seeds and the +-u box on named plant parameters, the same seeds for every candidate "
        "(looplab.tuning.robust; one gain: bounded Brent on --bounds, several: Nelder-Mead in log-gains).",
    )
    p.add_argument("--plant", required=True, help="a registered plant (or one a --plugin file registers)")
    p.add_argument("--controller", default=None, help="its controller (default: the plant's)")
    p.add_argument("--gains", default="kp,ki", help="the controller settings to tune, comma-separated (default kp,ki)")
    p.add_argument("--vary", required=True, help="the plant parameters the box spans, comma-separated")
    p.add_argument("--uncertainty", type=_unit, default=0.2, help="relative half-width of the box (default 0.2)")
    p.add_argument(
        "--cases", choices=("corners", "axes"), default="corners", help="the box's corners (default) or its axes"
    )
    p.add_argument("--seeds", type=int, default=5, help="noise seeds 0..N-1 (default 5)")
    p.add_argument("--objective", choices=("mean", "worst"), default="mean", help="mean (default) or worst case")
    p.add_argument("--bounds", type=_interval, default=None, help="one gain: its search interval LOW,HIGH")
    p.add_argument("--maxfev", type=int, default=60, help="most objective evaluations (default 60)")
    p.add_argument("--set", action="append", metavar="NAME=VALUE", help="a setting (repeatable): the start gains, ...")
    p.add_argument("--plugin", action="append", metavar="FILE.py", help="a file that registers more plants")
    p.add_argument("--backend", choices=("numba", "python"), default="numba", help="numba (default) or python")
    p.add_argument("--scheduler", default=None, help="Dask scheduler address (tcp://host:port), or 'local'")
    p.set_defaults(func=_robust)


def _unit(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not allowed: must be a number in [0, 1)") from None
    if not 0.0 <= v < 1.0:
        raise argparse.ArgumentTypeError(f"{text!r} is not allowed: must be a number in [0, 1)")
    return v


def _interval(text: str) -> tuple:
    parts = text.split(",")
    try:
        lo, hi = (float(s) for s in parts)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not allowed: give LOW,HIGH (e.g. 0.1,2)") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo < hi):
        raise argparse.ArgumentTypeError(f"{text!r} is not allowed: need 0 < LOW < HIGH")
    return lo, hi


def _robust(args):
    """``looplab tune robust --plant NAME --gains kp,ki --vary J,R``."""
    from ..tuning.robust import tune_plant
    from .systems import _assignments, _models

    if args.seeds < 1:
        raise ValueError(f"--seeds={args.seeds!r}: must be a whole number >= 1")
    _, pm, cm = _models(args)
    split = [n.strip() for n in (args.gains or "").split(",") if n.strip()]
    vary = [n.strip() for n in (args.vary or "").split(",") if n.strip()]
    out = tune_plant(
        pm, cm.name, gains=split, vary=vary, uncertainty=args.uncertainty, seeds=args.seeds,
        objective=args.objective, kind=args.cases, settings=_assignments(args.set), bounds=args.bounds,
        backend=args.backend, maxfev=args.maxfev, scheduler=args.scheduler,
    )  # fmt: skip
    d, ref = out["distribution"]["overall"], out["reference"]
    gains = ", ".join(f"{k} = {v:.4g}" for k, v in out["gains"].items())
    lines = [
        f"robust tuning of {cm.name} on {pm.name}: {args.objective} IAE over {args.seeds} seed(s) x "
        f"{len(out['set']['cases'])} plants ({args.cases} of +-{100 * args.uncertainty:g}% on {', '.join(vary)})",
        f"  chosen: {gains}   objective {_fmt(out['value'])}",
        f"  start ({', '.join(f'{k} = {v:.4g}' for k, v in ref['gains'].items())}): objective {_fmt(ref['value'])}",
        f"  chosen gains over all runs: mean {_fmt(d['mean'])}, worst {_fmt(d['max'])}, diverged "
        f"{d['n_diverged']}/{d['n']}",
    ]
    lines += [f"  {c['case']:<28} {_fmt(c['mean']):>10}" for c in out["distribution"]["per_case"]]
    lines.append(f"  {out['optimizer']}")
    return out, "\n".join(lines)
