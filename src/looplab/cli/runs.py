"""``looplab runs list|show|export|gc`` and ``looplab compare A B``."""

from __future__ import annotations

import argparse

from . import options as opt


def _store(args):
    from ..store import RunStore

    return RunStore(args.store)


def _fmt(v, spec=".3f"):
    return "-" if v is None else format(v, spec)


def _list(args):
    st = _store(args)
    rows = st.list(kind=args.kind)
    orphans = st.orphans()
    payload = {"store": str(st.root), "runs": rows, "orphans": [p.name for p in orphans]}
    if not rows:
        text = f"no runs in {st.root}"
    else:
        lines = [
            f"{'id':<23} {'created':<25} {'kind':<10} {'controller':<10} {'seed':>5} {'IAE':>9} "
            f"{'status':<9} {'rows':>6}"
        ]
        for r in rows:
            flag = "" if r["trace_present"] else "  (trace file missing)"
            lines.append(
                f"{r['id']:<23} {r['created']:<25} {r['kind']:<10} {r['controller'] or '-':<10} "
                f"{'-' if r['seed'] is None else r['seed']:>5} {_fmt(r['iae']):>9} "
                f"{r['status'] or '-':<9} {r['n_rows']:>6}{flag}"
            )
        text = "\n".join(lines)
    if orphans:
        text += (
            f"\n{len(orphans)} file(s) in {st.traces} belong to no run (interrupted saves); "
            "`looplab runs gc` removes them"
        )
    return payload, text


def _show(args):
    rec = _store(args).get(args.id)
    counts = {}
    for ev in rec["events"]:
        counts[ev.get("event")] = counts.get(ev.get("event"), 0) + 1
    payload = dict(rec)
    if not args.events:
        payload["events"] = counts
    m = rec["metrics"]
    lines = [
        f"run {rec['id']} ({rec['kind']}, {rec['created']})",
        f"controller: {rec['controller'] or '-'}; seed: {'-' if rec['seed'] is None else rec['seed']}",
        f"Eq. 24 IAE: {_fmt(rec['iae'])} deg*s; status: {rec['status'] or '-'}",
        f"trace: {rec['trace']} ({rec['n_rows']} rows, sha256 {rec['sha256'][:12]}...)",
        f"looplab {rec['looplab_version']}, git {rec['git_rev'] or 'unknown'}",
    ]
    other = {k: v for k, v in m.items() if k not in ("iae", "status") and not isinstance(v, dict)}
    if other:
        lines.append(
            "metrics: " + ", ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in other.items())
        )
    if counts:
        lines.append("events: " + ", ".join(f"{k} x{v}" for k, v in counts.items()))
    return payload, "\n".join(lines)


def _export(args):
    opt.check_output(args.output, "-o")
    out = _store(args).export_csv(args.id, args.output)
    return {"id": args.id, "output": str(out)}, f"wrote {out}"


def _gc(args):
    gone = _store(args).gc()
    return {"removed": [p.name for p in gone]}, f"removed {len(gone)} orphan file(s)"


def _import(args):
    from ..store.rig_log import log_run

    opt.check_input(args.log, "log")
    opt.check_input(args.params, "--params")
    try:
        df, metrics = log_run(args.log, window=args.window)
    except ValueError as exc:  # a bad row or header: --json names the log and its path
        raise opt.OptionError("log", args.log, str(exc).splitlines()[0] if str(exc) else "bad log") from None
    meta = {"source_file": str(args.log), "controller": args.controller, "note": args.note}
    if args.controller == "ctc":
        meta["lambda"] = args.lam
    if args.params:
        meta["parameters"] = opt.load_params_file(args.params, "--params").as_dict()
    rid = _store(args).save(df, args.kind, meta, metrics)
    iae = "-" if metrics["iae"] is None else f"{metrics['iae']:.3f} deg*s"
    text = (
        f"imported {args.log} as run {rid} ({args.kind}, {len(df)} rows, {df['time'].iloc[-1]:.2f} s)\n"
        f"Eq. 24 IAE on the measured angle: {iae}; status {metrics['status']}; "
        f"overruns {metrics['overruns']}"
    )
    return {"run_id": rid, "metrics": metrics, "rows": len(df)}, text


def _window(text):
    try:
        a, b = (float(x) for x in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"--window={text!r}: expected START,END in seconds, e.g. 5,85") from None
    if not b > a:
        raise argparse.ArgumentTypeError(f"--window={text!r}: need START < END")
    return (a, b)


def _plant_of(st, rid) -> str | None:
    """The plant a stored run names (``meta["scenario"]["plant"]``: any registered or user
    plant's run); None for the double-rotor testbed's records, which predate the field."""
    scen = (st.get(rid).get("meta") or {}).get("scenario") or {}
    plant = scen.get("plant") if isinstance(scen, dict) else None
    return plant if isinstance(plant, str) else None


def _compare(args):
    from ..store.compare import compare_runs

    opt.check_output(args.plot, "--plot", kind="figure")
    st = _store(args)
    out = compare_runs(st, args.a, args.b, window=args.window, plot=args.plot)
    a, b = out["a"], out["b"]
    w = f"{args.window[0]:g}..{args.window[1]:g} s"
    plants = {_plant_of(st, r["id"]) for r in (a, b)} - {None, "birotor"}
    # the testbed's words and units (Eq. 24 on the angle, deg) unless a run is another plant's
    what, unit, out_unit, signal = ("IAE", "", "", "output") if plants else ("Eq. 24 IAE", " deg*s", " deg", "angle")
    out["plants"] = sorted(plants)

    def line(r):
        return (
            f"{r['id']} ({r['kind']}, {r['controller'] or '-'}): {what} over {w} = "
            f"{_fmt(r['iae_trace'])}{unit} on {r['angle']} (stored {_fmt(r['iae_stored'])}, "
            f"coverage {r['coverage']:.3f})" + (f"; {r['note']}" if r["note"] else "")
        )

    lines = [
        "A " + line(a),
        "B " + line(b),
        f"IAE A - B: {_fmt(out['iae_difference'])}{unit}; RMS {signal} difference: "
        f"{_fmt(out['rms_angle_difference'])}{out_unit}",
    ]
    if plants:
        lines.insert(0, "plant: " + ", ".join(sorted(plants)))
    if args.plot:
        lines.append(f"wrote {out['plot']}")
    return out, "\n".join(lines)


def register(sub, common):
    store = argparse.ArgumentParser(add_help=False)
    store.add_argument("--store", help="store directory (default $LOOPLAB_STORE, else results/)")
    gp = sub.add_parser("runs", help="the store of saved runs: list, show, export")
    rs = gp.add_subparsers(dest="subcommand", metavar="SUBCOMMAND", parser_class=type(gp))
    gp.set_defaults(_group_parser=gp)

    p = rs.add_parser("list", parents=[common, store], help="list saved runs, newest first")
    p.add_argument("--kind", choices=("simulation", "hil", "rig"), help="only the runs of this kind (default: all)")
    p.set_defaults(func=_list)
    p = rs.add_parser("show", parents=[common, store], help="metadata and metrics of one run")
    p.add_argument("id", help="run id (a unique prefix is enough)")
    p.add_argument("--events", action="store_true", help="with --json: the full event log")
    p.set_defaults(func=_show)
    p = rs.add_parser("export", parents=[common, store], help="write a run's trace as CSV")
    p.add_argument("id", help="run id (a unique prefix is enough)")
    p.add_argument("-o", "--output", required=True, help="CSV file to write")
    p.set_defaults(func=_export)
    p = rs.add_parser(
        "import",
        parents=[common, store],
        help="store a board's run log (CSV) as a run",
        description="Store the log an exported board program streams on its USB serial "
        "(t_ms,alpha_deg,r_deg,setpoint_deg,u_us,u1_us,u2_us,overruns,fault).",
    )
    p.add_argument("log", help="the board's CSV log")
    p.add_argument(
        "--kind", choices=("rig", "hil", "simulation"), default="rig", help="what the log records (default rig)"
    )
    p.add_argument(
        "--controller", choices=("ctc", "pid-ff"), default=None, help="what ran on the board (default: not recorded)"
    )
    p.add_argument(
        "--lambda",
        dest="lam",
        type=float,
        default=None,
        help="the CTC gain Lambda the board ran, 1/s, kept with --controller ctc (default: not recorded)",
    )
    p.add_argument("--params", help="the parameter file the board program was exported with (default: none recorded)")
    p.add_argument("--note", default="", help="free text kept with the run (default: none)")
    p.add_argument("--window", type=_window, default=(5.0, 85.0), help="Eq. 24 window START,END, s (default 5,85)")
    p.set_defaults(func=_import)
    p = rs.add_parser("gc", parents=[common, store], help="remove files left by interrupted saves")
    p.set_defaults(func=_gc)

    p = sub.add_parser(
        "compare",
        parents=[common, store],
        help="overlay two saved runs, Eq. 24 of each",
        description="Overlay runs A and B (e.g. simulation and experiment, Fig. 8 style) "
        "and give Eq. 24 for each and their difference.",
    )
    p.add_argument("a", help="run A's id (a unique prefix is enough)")
    p.add_argument("b", help="run B's id")
    p.add_argument("--plot", help="write the overlay as PNG")
    p.add_argument("--window", type=_window, default=(5.0, 85.0), help="metric window START,END s (default 5,85)")
    p.set_defaults(func=_compare)
