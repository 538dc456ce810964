"""``looplab reproduce ch01``: book chapter 1 (Wahab, Katebi, Balderud), the BSM1 benchmark
under multivariable PI control."""

from __future__ import annotations

import time

from ...registry import Study, register_study


@register_study
class Ch01(Study):
    name = "ch01"
    summary = "book ch. 1 (Wahab, Katebi, Balderud): BSM1 under multivariable PI (M1-M4), printed checks, Table 6"
    default_out = "results/ch01"

    def run(self, args):
        self.headless()
        from .study import run_study

        out, quick, backend = self.options(args)
        t0 = time.perf_counter()
        payload = run_study(out, quick=quick, backend=backend)
        payload["wall_s"] = time.perf_counter() - t0
        rows = payload["claims"]
        sc = payload["claims_score"]
        lines = [f"report: {payload['report_md']} (and report.html, ch01.json in {out})"]
        lines += [
            f"  [{r['origin']}, {r['reading']}] {r['claim']}: source {r['source_value']} | ours {r['ours']} | "
            f"{r['tolerance']} | {r['verdict']}"
            for r in rows
        ]
        add = sc["additions"]
        lines.append(
            f"{sc['text']} (default reading {payload['default_reading']!r}; looplab's additions "
            f"{add['matched']}/{add['total']}); wall {payload['wall_s']:.1f} s"
        )
        return payload, "\n".join(lines)
