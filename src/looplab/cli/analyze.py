"""``looplab analyze PLANT --controller NAME [--at name=value ...] [--w0 name=value ...] [--plot FILE]``: the loop
linearised around an operating point, in the frequency domain.

Prints the operating point, the loop's gain, phase and delay margins per loop (SISO: also
python-control's ``stability_margins`` of the same loop), the sensitivity peaks and
whether the linearised closed loop is stable; ``--plot`` draws Bode magnitude and phase,
the Nyquist curve and (MIMO) the singular values. See :mod:`looplab.analysis.frequency`.

The birotor's own controllers: ``ctc``, ``pid-ff`` (at its own 8 ms period) and ``smc`` are
linearised as the engine runs them; ``ctc-rfpt`` is refused with the reason (its RFPT
block's ring buffer is a time-varying realisation, so one period's Jacobian is no LTI model).
"""

from __future__ import annotations

import math

from . import options as opt


def _plot(loop, info, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    tu = info["time_unit"]
    w = loop.grid(800)
    mimo = len(loop.inputs) > 1 or len(loop.outputs) > 1
    fig, ax = plt.subplots(2, 2, figsize=(11, 7.5))
    for i, name in enumerate(loop.inputs):
        L = loop.loop_at_a_time(i)(w)
        lab = f"loop at {name}" + (" (others closed)" if mimo else "")
        ax[0, 0].semilogx(w, 20 * np.log10(np.abs(L)), label=lab)
        ax[1, 0].semilogx(w, np.degrees(np.unwrap(np.angle(L))), label=lab)
        ax[0, 1].plot(L.real, L.imag, label=lab)
    ax[0, 0].axhline(0, color="k", lw=0.7, ls="--", label="0 dB")
    ax[1, 0].axhline(-180, color="k", lw=0.7, ls="--", label="-180 deg")
    ax[0, 1].plot([-1], [0], "r+", ms=12, mew=2, label="critical point -1")
    ax[0, 1].set_xlim(-3, 1.5)
    ax[0, 1].set_ylim(-2.5, 2.5)
    ax[0, 0].set_ylabel("|L| [dB]")
    ax[1, 0].set_ylabel("phase of L [deg]")
    ax[1, 0].set_xlabel(f"frequency [rad/{tu}]")
    ax[0, 1].set_xlabel("Re L")
    ax[0, 1].set_ylabel("Im L")
    ax[0, 1].set_title("Nyquist (up to the Nyquist frequency)", fontsize=9)
    ws, sv = loop.singular_values(w)
    for k in range(sv.shape[1]):
        ax[1, 1].semilogx(ws, 20 * np.log10(sv[:, k]), label=f"sigma_{k + 1}(L at the outputs)")
    ax[1, 1].set_ylabel("singular value [dB]")
    ax[1, 1].set_xlabel(f"frequency [rad/{tu}]")
    for a in ax.flat:
        a.grid(alpha=0.3)
        a.legend(fontsize=7, loc="best")
    at = ", ".join(f"{k} = {v:g}" for k, v in info["operating_point"]["given"].items())
    fig.suptitle(
        f"{info['plant']} under {info['controller']}, linearised at {at}, Ts = {info['Ts']:g} {tu} "
        "(exact ZOH loop, dead times exact)",
        fontsize=10,
    )
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _run(args):
    opt.check_output(args.plot, "--plot", kind="figure")
    at, w0 = {}, {}
    for k, v in args.at or []:
        if k in at:
            raise ValueError(f"--at {k}: given twice")
        at[k] = v
    for k, v in args.w0 or []:
        if k in w0:
            raise ValueError(f"--w0 {k}: given twice")
        w0[k] = v
    settings = {}
    for it in args.set or []:
        if "=" not in it:
            raise ValueError(f"--set {it!r}: need NAME=VALUE")
        k, v = it.split("=", 1)
        settings[k.strip()] = v
    from .. import registry as R
    from ..analysis.frequency import analyze_loop

    R.load_plugins(None)
    for path in args.plugin or []:
        R.load_plugins(path)

    loop, info = analyze_loop(args.plant, args.controller, at, settings, w0=w0)
    margins = loop.margins()
    sens = loop.sensitivity()
    stable = loop.stable()
    info.pop("lin")
    payload = {**info, "margins": margins, "sensitivity": sens, "closed_loop_stable": stable}
    mimo = len(loop.inputs) > 1 or len(loop.outputs) > 1
    if mimo:  # the singular values of the loop at the outputs, on a coarse grid (the plot has them finely)
        import numpy as np

        ws, sv = loop.singular_values(loop.grid(60))
        payload["singular_values"] = {"w": ws.tolist(), "sigma": sv.tolist(), "unit_w": f"rad/{info['time_unit']}"}
        k = int(np.argmin(np.abs(sv[:, -1] - 1.0)))
    if args.plot:
        _plot(loop, info, args.plot)
        payload["plot"] = args.plot
    tu = info["time_unit"]
    op = info["operating_point"]
    lines = [
        f"{info['plant']} under {info['controller']}, Ts = {info['Ts']:g} {tu}; linearised at "
        + ", ".join(f"{k} = {v:.4g}" for k, v in op["outputs"].items())
        + " with "
        + ", ".join(f"{k} = {v:.4g}" for k, v in op["inputs"].items()),
        f"  closed loop (linearised): {'stable' if stable else 'UNSTABLE'}",
    ]

    def f(v, spec=".4g"):
        return "-" if v is None else ("inf" if v == math.inf else format(v, spec))

    for m in margins:
        gm_db = None if m["gain_margin"] in (None, math.inf) else 20 * math.log10(m["gain_margin"])
        lines.append(
            f"  loop at {m['input']}: gain margin {f(m['gain_margin'])} ({f(gm_db, '.3g')} dB) at "
            f"{f(m['w_phase_crossover'])} rad/{tu}; phase margin {f(m['phase_margin'], '.4g')} deg at "
            f"{f(m['w_gain_crossover'])} rad/{tu}; delay margin {f(m['delay_margin'])} {tu}"
        )
        if "python_control" in m:
            pc = m["python_control"]
            lines.append(
                f"    python-control stability_margins: gain {f(pc['gain_margin'])}, phase {f(pc['phase_margin'])} deg"
            )
    lines.append(
        f"  sensitivity peak Ms = {sens['Ms']:.4g} at {sens['w_Ms']:.4g} rad/{tu}; "
        f"complementary Mt = {sens['Mt']:.4g} at {sens['w_Mt']:.4g} rad/{tu}"
    )
    if mimo:
        lines.append(
            f"  singular values of L at the outputs: sigma_max from {sv[:, 0].max():.4g} down to "
            f"{sv[:, 0].min():.4g}; sigma_min is 1 near {ws[k]:.3g} rad/{tu} (60-point grid; --plot for all)"
        )
    if args.plot:
        lines.append(f"  plot {args.plot}")
    return payload, "\n".join(lines)


def register(sub, common) -> None:
    p = sub.add_parser(
        "analyze",
        parents=[common],
        help="linearise a plant's loop at an operating point: margins, sensitivity, Bode/Nyquist",
        description="Linearise a registered plant and controller around an operating point (the plant "
        "exactly sampled under a zero-order hold, dead times exact) and print the loop's gain, phase and "
        "delay margins, sensitivity peaks and closed-loop stability; --plot draws Bode, Nyquist and "
        "singular values. The birotor's own ctc, pid-ff (at its 8 ms period) and smc are linearised as "
        "the engine runs them; ctc-rfpt is refused with the reason.",
    )
    p.add_argument("plant", help="registered plant name (see 'looplab list')")
    p.add_argument("--controller", default=None, help="controller name (default: the plant's)")
    p.add_argument(
        "--at",
        action="append",
        type=opt.operating_value,
        metavar="NAME=VALUE",
        help="operating point: an output or input at a value (repeatable; default: each output at "
        "the scenario's first set point)",
    )
    p.add_argument(
        "--w0",
        action="append",
        type=opt.operating_value,
        metavar="NAME=VALUE",
        help="a disturbance input's operating value, e.g. a tank's inflow (repeatable; default 0)",
    )
    p.add_argument("--set", action="append", metavar="NAME=VALUE", help="a plant or controller setting (repeatable)")
    p.add_argument("--plot", default=None, metavar="FILE.png", help="write Bode, Nyquist and singular values")
    p.add_argument(
        "--plugin",
        action="append",
        metavar="FILE.py",
        help="import a module that registers plants or controllers (repeatable; also LOOPLAB_PLUGINS)",
    )
    p.set_defaults(func=_run)
