"""``looplab reproduce birotor``: the CTC paper's simulation studies (Varga et al. 2021),
figures, claims and report."""

from __future__ import annotations

import sys
import time
from pathlib import Path

from ...registry import Study, register_study


@register_study
class Birotor(Study):
    name = "birotor"
    summary = "the CTC paper's simulation studies (Varga et al. 2021): figures, claims, report"
    default_out = "results/birotor"

    def run(self, args):
        self.headless()
        from .report import write_report
        from .reproduce import claims_json, reproduce

        out, _, backend = self.options(args)
        seeds = args.seeds or 100
        quick = bool(getattr(args, "quick", False))
        t0 = time.perf_counter()
        say = None if args.json else (lambda msg: print(f"looplab reproduce birotor: {msg}", file=sys.stderr))
        res = reproduce(
            seeds=seeds,
            other_seeds=args.other_seeds,
            backend=backend,
            euler_seeds=args.euler_seeds,
            readings=args.readings,
            quick=quick,
            progress=say,
        )
        cmd = (
            f"looplab reproduce birotor --out {out} --seeds {seeds} --other-seeds {args.other_seeds} "
            f"--backend {backend}" + (" --quick" if quick else "")
        )
        if say:
            say(f"studies done in {res['timing_s']:.1f} s; writing the report")
        paths = write_report(res, Path(out), command=cmd)
        wall = time.perf_counter() - t0
        payload = claims_json(res, paths["report_md"])
        payload["report_html"] = str(paths["report_html"])
        payload["wall_s"] = wall
        per = res["readings_scores"]
        lines = [
            f"report: {paths['report_md']} (and {paths['report_html'].name}, figures and CSV in {paths['out']})",
            f"claims: {res['claims_score']['text']} (docs/claims.md; default reading stated before the run)",
            "per reading: "
            + ", ".join(f"{rd} {per[rd]['matched']}/{per[rd]['total']}" for rd in per)
            + f"; {res['best_of_readings']['text']}",
            f"wall time {wall:.1f} s",
        ]
        return payload, "\n".join(lines)
