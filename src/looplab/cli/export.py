"""``looplab export circuitpython | micropython``: the controller as a board program.

    looplab export circuitpython --controller ctc --lambda 2.75 --params rig.toml -o code.py

The program's controller functions are looplab's simulation kernels (copied by
``inspect.getsource``); the hardware settings come from the ``[board]`` table of the
parameter file or the options (see :mod:`looplab.deploy.export.program`).
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from ..deploy.export.program import CONTROLLERS, SETPOINT_SOURCES, TARGETS, BoardConfig, ExportSpec, generate
from ..plants.birotor import beyond
from ..plants.birotor.model import INVERSE_GAINS
from . import options as opt


def _pins(text: str) -> tuple:
    if text.strip().lower() == "none":
        return ()
    items = tuple(s.strip() for s in text.split(","))
    if len(items) != 2 or not all(items):
        raise argparse.ArgumentTypeError(f"{text!r}: give two pins A,B (e.g. D2,D3) or 'none'")
    return items


def _export(args):
    opt.check_output(args.output, "-o")
    if args.plant is not None:  # a registered plant's generic controller (e.g. --plant srm --controller fpid)
        from .. import registry as R
        from ..deploy.export.generic import export_plant
        from .systems import _assignments

        R.load_plugins(None)
        for path in args.plugin or []:
            R.load_plugins(path)
        return export_plant(args.plant, args.controller, _assignments(args.set), args.target, args.output, args.check)
    if args.controller not in CONTROLLERS:
        raise ValueError(f"--controller {args.controller!r}: allowed {', '.join(CONTROLLERS)} (or give --plant NAME)")
    opt.check_input(args.check_plant, "--check-plant")
    nominal = opt.nominal_params(args.params)
    esc = args.esc_pins or (None, None)
    board = BoardConfig.from_file(
        args.params,
        sensor_zero_v=args.sensor_zero_v,
        angle_per_volt=args.angle_per_volt,
        adc_ref_v=args.adc_ref_v,
        divider=args.divider,
        pulse_base=args.pulse_base,
        pwm_freq=args.pwm_freq,
        sensor_pin=args.sensor_pin,
        esc1_pin=esc[0],
        esc2_pin=esc[1],
        knob_pins=args.knob_pins,
    )
    spec = ExportSpec(
        target=args.target,
        controller=args.controller,
        lam=args.lam,
        params=nominal,
        period=args.period,
        oversample=args.oversample,
        spinup=args.spinup,
        arm=args.arm,
        setpoint=args.setpoint,
        knob_deg=args.knob_deg,
        inverse_gain=args.inverse_gain,
        log_every=args.log_every,
        board=board,
        beyond=beyond.spec_from_args(args),
    )
    src = generate(spec)
    out = Path(args.output)
    tmp = out.with_name(out.name + ".tmp")
    tmp.write_text(src)
    os.replace(tmp, out)
    payload = {
        "target": spec.target,
        "controller": spec.controller,
        "output": str(out),
        "period_s": spec.Ts,
        "oversample": spec.oversample,
        "spinup_s": spec.spinup,
        "lines": src.count("\n"),
        "model_source": nominal.source,
        "setpoint": spec.setpoint,
    }
    if spec.controller == "ctc":
        payload["lambda"] = spec.lam
    if spec.beyond is not None:
        payload["controller_params"] = repr(spec.beyond)
    check_text = ""
    if args.check:
        from .rig_birotor import check_program

        plant = None if args.check_plant is None else opt.load_params_file(args.check_plant, "--check-plant")
        c = check_program(src, spec, seed=args.seed, plant=plant)
        payload["check"] = c
        rows = (
            ([("simulator, exact model", c["iae_exact_model"])] if "iae_exact_model" in c else [])
            + [("simulator", c["iae_simulator"])]
            + [
                (f"board, {k.removeprefix('iae_board_').replace('_', ' ')}", c[k])
                for k in c
                if k.startswith("iae_board_")
            ]
        )
        check_text = (
            "\ncheck: Eq. 24 (deg s) of the paper's 85 s run on "
            + ("the exported model" if plant is None else args.check_plant)
            + ", actuator '"
            f"{c['scenario']['actuator']}', seed {args.seed}:\n"
            + "\n".join(f"  {name:28s} {v:.6f}" for name, v in rows)
        )
        if "micropython_max_rel_diff" in c:
            check_text += (
                f"\n  MicroPython step vs CPython: max relative difference "
                f"{c['micropython_max_rel_diff']:.3g} over {c['micropython_steps']} periods"
            )
        else:
            check_text += f"\n  MicroPython: {c['micropython']}"
    text = (
        f"wrote {out} ({payload['lines']} lines): {spec.controller}"
        + (f", Lambda = {spec.lam:g}" if spec.controller == "ctc" else "")
        + f", period {spec.Ts * 1000:g} ms, {spec.oversample} readings/period, for {spec.target}; "
        f"model: {nominal.source}"
    ) + check_text
    return payload, text


def register(sub, common) -> None:
    p = sub.add_parser(
        "export",
        help="write a board program (CircuitPython / MicroPython) running a controller",
        description="Write a self-contained board program that runs the simulated controller.",
    )
    targets = p.add_subparsers(dest="target", metavar="TARGET", parser_class=type(p))
    p.set_defaults(_group_parser=p)
    for target in TARGETS:
        t = targets.add_parser(
            target, parents=[common], help=f"program for {target}", description=f"Board program for {target}."
        )
        t.add_argument(
            "--controller", default="ctc", help="ctc (default), pid-ff, smc or ctc-rfpt; with --plant: its controller"
        )
        t.add_argument(
            "--plant",
            default=None,
            help="a registered plant (e.g. srm): export its --controller (e.g. fpid) as a generic program",
        )
        t.add_argument("--set", action="append", metavar="NAME=VALUE", help="with --plant: a setting (repeatable)")
        t.add_argument("--plugin", action="append", metavar="FILE.py", help="a file that registers more plants")
        beyond.add_options(t)
        t.add_argument(
            "--lambda",
            dest="lam",
            type=opt.positive_float,
            default=opt.DEFAULT_LAMBDA,
            help=f"CTC gain Lambda, 1/s (default {opt.DEFAULT_LAMBDA:g} as simulate and hil run; "
            "the paper's rig ran 2.75)",
        )
        t.add_argument(
            "--inverse-gain",
            choices=INVERSE_GAINS,
            default="consistent",
            help="Eq. 23 gain reading (default consistent 2/(A L))",
        )
        opt.add_params_option(t)
        t.add_argument(
            "--period",
            type=opt.positive_float,
            default=None,
            help="control period, s, whole ms (default 0.016 CTC, 0.008 PID-FF)",
        )
        t.add_argument("--oversample", type=opt.positive_int, default=50, help="sensor readings per period (50)")
        t.add_argument("--spinup", type=opt.nonneg_float, default=5.0, help="s at u = 0 before control (5)")
        t.add_argument("--arm", type=opt.nonneg_float, default=3.0, help="s of ESC arming at the bare base pulse (3)")
        t.add_argument(
            "--setpoint",
            choices=SETPOINT_SOURCES,
            default="knob",
            help="knob (knob + serial link, default) or schedule (the paper's trajectory)",
        )
        t.add_argument("--knob-deg", type=opt.positive_float, default=2.0, help="deg per knob detent (2)")
        t.add_argument("--log-every", type=opt.positive_int, default=1, help="log every n-th tick (1)")
        t.add_argument("--sensor-zero-v", type=opt.finite_float, default=None, help="sensor volts at 0 deg (2.5)")
        t.add_argument("--angle-per-volt", type=opt.positive_float, default=None, help="deg per sensor volt (36)")
        t.add_argument("--adc-ref-v", type=opt.positive_float, default=None, help="ADC full scale, V (3.3)")
        t.add_argument("--divider", type=opt.positive_float, default=None, help="sensor V per pin V (5/3.3)")
        t.add_argument(
            "--pulse-base", type=opt.positive_float, default=None, help="ESC pulse at u = 0 command, s (1e-3)"
        )
        t.add_argument("--pwm-freq", type=opt.positive_float, default=None, help="ESC PWM frequency, Hz (50)")
        t.add_argument("--sensor-pin", default=None, help="tilt sensor pin (A0)")
        t.add_argument("--esc-pins", type=_pins, default=None, help="ESC pins rotor1,rotor2 (D5,D6)")
        t.add_argument("--knob-pins", type=_pins, default=None, help="encoder pins A,B (D2,D3) or none")
        t.add_argument(
            "--check",
            action="store_true",
            help="also score the program: its loop against the simulated rig (double, float32, "
            "CircuitPython 30-bit floats, PWM duty steps) and its step in MicroPython",
        )
        t.add_argument("--seed", type=opt.nonneg_int, default=1, help="noise seed of --check (1)")
        t.add_argument(
            "--check-plant",
            default=None,
            metavar="TRUE.toml",
            help="--check on this plant instead of the exported model (e.g. the rig a synthetic log "
            "came from); adds the simulator's Eq. 24 with the exact model",
        )
        t.add_argument("-o", "--output", required=True, metavar="code.py", help="the program file to write")
        t.set_defaults(func=_export)
