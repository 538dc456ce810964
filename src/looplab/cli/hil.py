"""``looplab hil serve`` (the virtual rig on a pseudo-terminal) and ``looplab hil run``.

Without ``--plant`` both are the double-rotor testbed's (its options: ``--params``,
``--lambda``, ...); with ``--plant NAME`` (a registered plant, or one a ``--plugin`` file
registers) any plant with one output and one input, under any controller, its settings
given as ``--set NAME=VALUE``: the rig serves the plant of the settings, the host runs the
controller on the plant's default scenario (:func:`looplab.deploy.hil.case.case_for`).
"""

from __future__ import annotations

import argparse
import json
import sys

from ..plants.birotor.model import ACTUATORS, TABLE2
from ..plants.birotor.setup import PAPER_SIGMA
from . import options as opt


def _plant(args):
    p = opt.load_params_file(args.params, "--params") if args.params else TABLE2
    if args.actuator:
        p = p.replace(actuator=args.actuator)
    return p


def _prob(name):
    def conv(text):
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name}={text!r}: must be a probability in [0, 1]") from None
        if not 0.0 <= v <= 1.0:
            raise argparse.ArgumentTypeError(f"{name}={text!r}: must be a probability in [0, 1]")
        return v

    return conv


def _generic_case(args):
    """The registered (or plugin) plant's case of ``--plant``, ``--controller``, ``--set``."""
    from ..deploy.hil.case import case_for
    from .systems import _assignments, _models

    if args.params or getattr(args, "actuator", None):
        raise ValueError(
            "--params/--actuator: the birotor's; with --plant give the plant's settings as --set NAME=VALUE"
        )
    _, pm, cm = _models(args)
    return case_for(pm, cm.name, _assignments(args.set))


def _generic_rig(args, lockstep):
    from ..deploy.hil.virtual_rig import RigCore

    case = _generic_case(args)
    s = case.run
    return RigCore(
        case.plant,
        seed=args.seed,
        sensors=case.sensors,
        substeps=s.substeps,
        integrator=s.integrator,
        lockstep=lockstep,
    )


def _serve(args):
    from ..deploy.hil.virtual_rig import serve_pty

    if args.lockstep_timeout <= 0:
        raise ValueError(f"--lockstep-timeout={args.lockstep_timeout!r}: must be > 0")
    if args.plant is not None:
        rig = _generic_rig(args, lockstep=not args.realtime)
    else:
        from .rig_birotor import virtual_rig

        rig = virtual_rig(_plant(args), seed=args.seed, sigma=args.sigma, lockstep=not args.realtime)

    def announce(path):
        # first line of stdout, alone, so a script can read it: PORT=$(... | head -1)
        print(path, flush=True)
        print(
            f"looplab hil serve: virtual rig on {path} ({'real time' if args.realtime else 'lock-step'}, "
            f"seed {args.seed}); Ctrl-C stops",
            file=sys.stderr,
            flush=True,
        )

    try:
        serve_pty(
            rig,
            realtime=args.realtime,
            once=args.once,
            lockstep_timeout=args.lockstep_timeout,
            announce=announce,
            log=sys.stderr if args.verbose else _Null(),
        )
    except KeyboardInterrupt:  # Ctrl-C is how a server is stopped: report what it served
        from ..core.interrupt import consumed

        consumed()
    payload = {"runs": rig.runs, "events": rig.events[-50:], "seed": args.seed, "realtime": args.realtime}
    return payload, f"served {rig.runs} run(s)"


class _Null:
    def write(self, s):
        return len(s)

    def flush(self):
        pass


BIROTOR_CONTROLLERS = ("ctc", "pid-ff")


def _birotor_case(args):
    from .rig_birotor import paper_case

    args.controller = args.controller or "ctc"
    if args.controller not in BIROTOR_CONTROLLERS:
        raise ValueError(
            f"--controller {args.controller!r}: allowed {', '.join(BIROTOR_CONTROLLERS)} (or give --plant NAME)"
        )
    if not (args.duration > 5.0):
        raise ValueError(f"--duration={args.duration!r}: must be > 5 s (the start-up lasts 5 s)")
    return paper_case(_plant(args), args.controller, args.lam, args.duration)


def _host_case(args):
    if args.plant is None:
        if args.duration is None:
            args.duration = 85.0
        return _birotor_case(args)
    if args.duration is not None:  # the scenario's run length, as --set duration=... gives it
        args.set = [*(args.set or []), f"duration={args.duration!r}"]
    return _generic_case(args)


def _window(case) -> tuple:
    r = case.run
    return r.metric_window or (r.t_control, r.duration)


def _run(args):
    from ..deploy.hil.host import HostCore, run_serial
    from ..deploy.hil.transport import FaultPlan, FaultyTransport, SerialTransport

    opt.check_output(args.events, "--events")
    case = _host_case(args)
    if not args.disconnect_after > 0:
        raise ValueError(f"--disconnect-after={args.disconnect_after!r}: must be > 0 s")
    host = HostCore(case, grace=args.grace, disconnect_s=args.disconnect_after)
    tr = SerialTransport(args.port, baudrate=args.baud)
    faults = FaultPlan(
        drop=args.fault_drop,
        corrupt=args.fault_corrupt,
        duplicate=args.fault_duplicate,
        delay=args.fault_delay,
        seed=args.fault_seed,
    )
    import time

    t_start = time.monotonic()
    link = (
        FaultyTransport(tr, faults, lambda: time.monotonic() - t_start)
        if any((args.fault_drop, args.fault_corrupt, args.fault_duplicate, args.fault_delay))
        else tr
    )
    try:
        res = run_serial(host, link)
    finally:
        tr.close()
    if res.status == "no_rig":
        raise ValueError(f"--port {args.port}: no answer to HELLO (is `looplab hil serve` running there?)")
    if res.status == "refused":
        raise ValueError(f"--port {args.port}: {res.events[-1]['detail']}")
    m = res.metrics
    birotor = args.plant is None
    payload = {
        "status": m["status"],
        "iae": m["iae"],
        "metrics": m,
        "events": res.events,
        "controller": args.controller if birotor else case.ctrl.name,
        "lambda": args.lam if birotor and args.controller == "ctc" else None,
        "port": args.port,
    }
    if not birotor:
        payload["plant"] = case.plant.name
    if args.save:
        from ..store import save_result

        payload["run_id"] = save_result(res, kind="hil", store=args.store)
    if args.events:
        payload["events_file"] = args.events
        with open(args.events, "w") as fh:
            json.dump(res.events, fh, indent=1)
    counts = {}
    for ev in res.events:
        counts[ev["event"]] = counts.get(ev["event"], 0) + 1
    mode = "lock-step" if res.meta["lockstep"] else "real time"
    if birotor:
        iae = "n/a" if m["iae"] is None else f"{m['iae']:.3f} deg*s"
        lines = [
            f"hil run on {args.port}: {args.controller}"
            + (f" lambda={args.lam}" if args.controller == "ctc" else "")
            + f", {m['ticks_commanded']} ticks ({mode})",
            f"Eq. 24 IAE (5..{_window(case)[1]:g} s, {m['iae_on']}): {iae}, coverage {m['coverage']:.3f}",
            f"status: {m['status']}; held {m['ticks_held']}, safe {m['ticks_safe']}, "
            f"max |u| {m['max_abs_u']:.3g} s (limit {m['u_max']:.3g} s)",
        ]
    else:
        lines = _generic_lines(case, m, f"hil run on {args.port}", mode)
    lines.append("events: " + (", ".join(f"{k} x{v}" for k, v in counts.items()) or "none"))
    if args.save:
        lines.append(f"saved as run {payload['run_id']}")
    payload["exit_code"] = 0 if m["status"] in ("ok", "degraded") else 1
    return payload, "\n".join(lines)


def _generic_lines(case, m, head, mode) -> list:
    """The report of a generic plant's run, in the plant's own units."""
    p = case.plant
    yu, uu = p.units.get(p.outputs[0], ""), p.units.get(p.inputs[0], "")
    t0, t1 = _window(case)
    iae = "n/a" if m["iae"] is None else f"{m['iae']:.6g}"
    return [
        f"{head}: {case.ctrl.name} on {p.name}, {m['ticks_commanded']} ticks ({mode})",
        f"IAE of {p.outputs[0]} ({t0:g}..{t1:g}, {m['iae_on']}): {iae} {yu}*{p.units.get('time', 's')}".rstrip()
        + f", coverage {m['coverage']:.3f}",
        f"status: {m['status']}; held {m['ticks_held']}, safe {m['ticks_safe']}, "
        f"max |{p.inputs[0]}| {m['max_abs_u']:.3g} {uu} (limit {m['u_max']:.3g} {uu})".rstrip(),
    ]


def _bench(args):
    from ..deploy.hil.bench import run_in_process
    from ..deploy.hil.host import HostCore
    from ..deploy.hil.transport import FaultPlan

    birotor = args.plant is None
    case = _host_case(args)
    if birotor:
        from .rig_birotor import virtual_rig

        plant = _plant(args)
        rig = virtual_rig(plant, seed=args.seed)
    else:
        plant = None
        rig = _generic_rig(args, lockstep=False)
    kw = dict(
        drop=args.drop,
        corrupt=args.corrupt,
        duplicate=args.duplicate,
        delay=args.delay,
        delay_s=args.delay_s,
        start_at=0.1,
        disconnect_at=args.disconnect_at,
    )
    res, rig, _ = run_in_process(
        HostCore(case, grace=args.grace),
        rig,
        to_rig=FaultPlan(seed=2 * args.fault_seed, **kw),
        to_host=FaultPlan(seed=2 * args.fault_seed + 1, **kw),
    )
    m = res.metrics
    counts = {}
    for ev in res.events + rig.events:
        counts[ev["event"]] = counts.get(ev["event"], 0) + 1
    payload = {
        "status": m["status"],
        "iae": m["iae"],
        "metrics": m,
        "event_counts": counts,
        "faults": kw,
        "seed": args.seed,
        "fault_seed": args.fault_seed,
    }
    if args.save:
        from ..store import save_result

        payload["run_id"] = save_result(res, kind="hil", store=args.store, params=plant)
    events = "events (host and rig): " + (", ".join(f"{k} x{v}" for k, v in counts.items()) or "none")
    if birotor:
        iae = "n/a" if m["iae"] is None else f"{m['iae']:.3f} deg*s"
        text = (
            f"in-process HIL (virtual clock), {args.controller}, seed {args.seed}, fault seed {args.fault_seed}\n"
            f"Eq. 24 IAE: {iae} ({m['iae_on']}), coverage {m['coverage']:.4f}, status {m['status']}\n"
            f"ticks safe {m['ticks_safe']}, held {m['ticks_held']}, max |u| {m['max_abs_u']:.3g} s "
            f"(limit {m['u_max']:.3g})\n" + events
        )
    else:
        payload["plant"] = case.plant.name
        head = f"in-process HIL (virtual clock), seed {args.seed}, fault seed {args.fault_seed}"
        text = "\n".join([*_generic_lines(case, m, head, "virtual clock"), events])
    if args.save:
        text += f"\nsaved as run {payload['run_id']}"
    return payload, text


def _host_controller_options(p) -> None:
    """``--controller``, the plant options and ``--lambda`` of the host (``run`` and ``bench``)."""
    p.add_argument(
        "--controller",
        default=None,
        help="the host's controller: ctc (gain --lambda) or pid-ff (Table 3) (default ctc); "
        "with --plant any of its controllers (default: the plant's)",
    )
    _plant_options(p)
    p.add_argument(
        "--lambda",
        dest="lam",
        type=opt.positive_float,
        default=opt.DEFAULT_LAMBDA,
        help=f"CTC gain Lambda, 1/s (default {opt.DEFAULT_LAMBDA:g})",
    )


def _plant_options(p) -> None:
    p.add_argument(
        "--plant",
        default=None,
        help="a registered plant with one output and one input (default: the double-rotor testbed)",
    )
    p.add_argument("--set", action="append", metavar="NAME=VALUE", help="with --plant: a setting (repeatable)")
    p.add_argument("--plugin", action="append", metavar="FILE.py", help="a file that registers more plants")


def register(sub, common):
    p = sub.add_parser(
        "serve",
        parents=[common],
        help="serve the simulated testbed on a pseudo-terminal",
        description="Run the simulated double-rotor testbed as a serial device. The first "
        "line of stdout is the device path to pass to `hil run --port`.",
    )
    p.add_argument("--params", help="parameter file (TOML) of the simulated rig (default: Table 2)")
    p.add_argument("--controller", default=None, help="with --plant: the controller whose settings --set takes")
    _plant_options(p)
    p.add_argument("--actuator", choices=ACTUATORS, help="actuator reading of Eq. 17 (default: the parameter file's)")
    p.add_argument("--seed", type=int, default=0, help="sensor-noise seed (default 0)")
    p.add_argument("--sigma", type=float, default=PAPER_SIGMA, help=f"sensor noise, deg (default {PAPER_SIGMA})")
    p.add_argument(
        "--realtime",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="answer at the controller period in real time (default), or lock-step: as fast as the host answers",
    )
    p.add_argument(
        "--lockstep-timeout",
        type=float,
        default=1.0,
        help="lock-step: seconds to wait for a command before counting it missing (default 1)",
    )
    p.add_argument("--once", action="store_true", help="exit after one run")
    p.add_argument("--verbose", action="store_true", help="log the rig's events on stderr")
    p.set_defaults(func=_serve)

    p = sub.add_parser(
        "run",
        parents=[common],
        help="run a controller against a serial port",
        description="Run looplab's controller against PORT (the virtual rig or a board "
        "speaking docs/hil-protocol.md), record the run, print Eq. 24. Exit status: 0 ok or degraded, "
        "1 the run failed (diverged, link lost, safe stop), 2 bad input.",
    )
    p.add_argument("--port", required=True, help="serial device, e.g. /dev/pts/3 or /dev/ttyACM0")
    p.add_argument("--baud", type=int, default=115200, help="serial line rate, bit/s (default 115200)")
    _host_controller_options(p)
    p.add_argument(
        "--duration", type=float, default=None, help="run length, s (default 85; with --plant: its scenario's)"
    )
    p.add_argument("--params", help="parameter file (TOML): the controller's model (default: Table 2)")
    p.add_argument("--actuator", choices=ACTUATORS, help=argparse.SUPPRESS)
    p.add_argument(
        "--grace",
        type=float,
        default=0.5,
        help="periods a measurement may be late before the tick counts as missing (0..1, default 0.5)",
    )
    p.add_argument(
        "--disconnect-after",
        type=float,
        default=0.5,
        help="seconds without a measurement that end the run as link_lost (default 0.5)",
    )
    p.add_argument("--save", action="store_true", help="save the run in the runs store")
    p.add_argument("--store", help="runs store directory (default $LOOPLAB_STORE or results/)")
    p.add_argument("--events", help="also write the event log to this JSON file")
    for name in ("drop", "corrupt", "duplicate", "delay"):
        p.add_argument(
            f"--fault-{name}",
            type=_prob(f"--fault-{name}"),
            default=0.0,
            help=f"inject: probability to {name} each frame the host sends, 0..1 (default 0)",
        )
    p.add_argument("--fault-seed", type=int, default=0, help="seed of the injected faults' random draws (default 0)")
    p.set_defaults(func=_run)

    p = sub.add_parser(
        "bench",
        parents=[common],
        help="host and virtual rig in one process, with link faults",
        description="Run the HIL host against the virtual rig in one process on a virtual "
        "clock (deterministic), injecting faults into both directions.",
    )
    _host_controller_options(p)
    p.add_argument(
        "--duration", type=float, default=None, help="run length, s (default 85; > 5; with --plant: its scenario's)"
    )
    p.add_argument("--params", help="parameter file (TOML) of the rig and the controller's model (default: Table 2)")
    p.add_argument(
        "--actuator", choices=ACTUATORS, help="reading of Eq. 17, rig and model (default: the parameter file's)"
    )
    p.add_argument("--seed", type=int, default=0, help="the rig's sensor-noise seed (default 0)")
    p.add_argument(
        "--grace",
        type=float,
        default=0.5,
        help="periods a measurement may be late before the tick counts as missing (0..1, default 0.5)",
    )
    for name in ("drop", "corrupt", "duplicate", "delay"):
        p.add_argument(
            f"--{name}",
            type=_prob(f"--{name}"),
            default=0.0,
            help=f"probability to {name} a frame, each direction, 0..1 (default 0)",
        )
    p.add_argument("--delay-s", type=float, default=0.024, help="extra latency of a delayed frame, s (default 0.024)")
    p.add_argument("--disconnect-at", type=float, default=None, help="cut the link at this time, s (default: never)")
    p.add_argument(
        "--fault-seed",
        type=int,
        default=0,
        help="seed of the injected faults' random draws (default 0; one stream per direction)",
    )
    p.add_argument("--save", action="store_true", help="save the run in the runs store (docs/runs.md)")
    p.add_argument("--store", help="runs store directory (default $LOOPLAB_STORE, else results/)")
    p.set_defaults(func=_bench)
