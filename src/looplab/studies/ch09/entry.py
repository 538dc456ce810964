"""``looplab reproduce ch09``: chapter 9 (Tamura & Ohmori), adaptive PID for MIMO tracking."""

from __future__ import annotations

import sys
import time

from ...registry import Study, register_study


@register_study
class Ch09(Study):
    name = "ch09"
    summary = "book ch. 9: adaptive PID for asymptotic tracking of MIMO systems, both examples, assumptions checked"
    default_out = "results/ch09"

    def run(self, args):
        self.headless()
        from .report import write_report
        from .study import json_payload, reproduce

        out, quick, backend = self.options(args)
        say = None if args.json else (lambda msg: print(f"looplab reproduce ch09: {msg}", file=sys.stderr))
        t0 = time.perf_counter()
        res = reproduce(quick=quick, backend=backend, progress=say)
        cmd = f"looplab reproduce ch09 --out {out} --backend {backend}" + (" --quick" if quick else "")
        paths = write_report(res, out, cmd)
        payload = json_payload(res, str(paths["report_md"]))
        payload["report_html"] = str(paths["report_html"])
        lines = [f"report: {paths['report_md']} (and report.html)"]
        for name, v in payload["examples"].items():
            lines.append(
                f"{name}: assumptions "
                + ", ".join(f"{k} {'holds' if ok else 'fails'}" for k, ok in v["assumptions"].items())
                + f"; case {v['case']}; |e_y({v['duration']:g} s)| = "
                + ", ".join(f"{x:.2e}" for x in v["abs_e_y_final"])
                + f"; max |u| = {v['max_abs_u']:.3g} ({v['status']})"
            )
        s = payload["claims_score"]
        lines.append(f"claims: {s['text']}; wall {time.perf_counter() - t0:.1f} s")
        return payload, "\n".join(lines)
