"""``looplab reproduce TARGET``: rerun a source's studies and write its report.

Targets are a dispatch table (:data:`TARGETS`): each maps to a handler
``(args) -> (payload, text)``; a new source adds one entry and its options.
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # headless: the report is written to files

from ..engine.simulate import BACKENDS  # noqa: E402
from .options import nonneg_int, positive_int  # noqa: E402


def _birotor(args):
    from ..report.birotor import write_report
    from ..studies.birotor.reproduce import claims_json, reproduce

    t0 = time.perf_counter()
    say = None if args.json else (lambda msg: print(f"looplab reproduce birotor: {msg}", file=sys.stderr))
    res = reproduce(seeds=args.seeds, other_seeds=args.other_seeds, backend=args.backend,
                    euler_seeds=args.euler_seeds, readings=args.readings, progress=say)
    cmd = "looplab reproduce birotor " + " ".join(args._argv) if getattr(args, "_argv", None) else \
        f"looplab reproduce birotor --out {args.out} --seeds {args.seeds} --other-seeds {args.other_seeds} " \
        f"--backend {args.backend}"
    if say:
        say(f"studies done in {res['timing_s']:.1f} s; writing the report")
    paths = write_report(res, Path(args.out), command=cmd)
    wall = time.perf_counter() - t0
    payload = claims_json(res, paths["report_md"])
    payload["report_html"] = str(paths["report_html"])
    payload["wall_s"] = wall
    c = res["counts"]
    lines = [f"report: {paths['report_md']} (and {paths['report_html'].name}, figures and CSV in {paths['out']})",
             f"default reading: {res['default_reading']}; most claims reproduced by: {res['best_reading']}",
             "simulation claims matched per reading: " + ", ".join(
                 f"{rd} {c[rd]['simulation_matched']}/{c[rd]['simulation_testable']}" for rd in res["readings"]),
             f"wall time {wall:.1f} s"]
    return payload, "\n".join(lines)


def _ch06(args):
    from ..studies.ch06.study import cli_run

    # --out defaults to the birotor folder; ch06 writes to its own unless told otherwise
    out = "results/ch06" if args.out == "results/birotor" else args.out
    return cli_run(out, args.backend)


#: target -> handler; ``reproduce ch06`` and later sources add entries here
TARGETS = {"birotor": _birotor, "ch06": _ch06}
TARGET_HELP = {"birotor": "the CTC paper's simulation studies (Varga et al. 2021): figures, claims, report",
               "ch06": "book chapter 6 (Blachuta & Grygiel): Table 2, curves over h and noise, claims, Monte Carlo"}


def _readings(text: str) -> list[str]:
    """``"delay/consistent,lag/printed"`` -> a list of readings (each checked)."""
    import argparse

    from ..studies.birotor.readings import READINGS, parse

    items = [t.strip() for t in text.split(",")]
    for t in items:
        try:
            parse(t)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{t!r} is not a reading; allowed: {', '.join(READINGS)}") from None
    return items


def _dispatch(args):
    return TARGETS[args.target](args)


def register(sub, common) -> None:
    p = sub.add_parser("reproduce", parents=[common], help="rerun a source's studies and write its report",
                       description="Rerun the studies of a source and write report.md, report.html, PNG figures "
                                   "and their CSV data. Targets: " + "; ".join(f"{k}: {v}"
                                                                              for k, v in TARGET_HELP.items()))
    p.add_argument("target", choices=sorted(TARGETS), help="what to reproduce")
    p.add_argument("--out", default="results/birotor", help="output folder (default results/birotor)")
    p.add_argument("--seeds", type=positive_int, default=100,
                   help="noise seeds of the Monte Carlo figures under the default reading (default 100)")
    p.add_argument("--other-seeds", type=positive_int, default=20,
                   help="noise seeds under each other reading (default 20)")
    p.add_argument("--euler-seeds", type=nonneg_int, default=None,
                   help="seeds of the Euler/0.016 s headline (default: --other-seeds; 0 skips it)")
    p.add_argument("--readings", type=_readings, default=None,
                   help="comma-separated readings ACTUATOR/GAIN to compare (default: all six; the default reading "
                        "is always included)")
    p.add_argument("--backend", choices=BACKENDS, default="numba", help="numba (compiled, default) or python")
    p.set_defaults(func=_dispatch)
