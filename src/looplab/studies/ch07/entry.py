"""``looplab reproduce ch07``: book chapter 7 (Saeki and Kishi), Section 5 and the classical
multi-loop tunings of the Wood-Berry column."""

from __future__ import annotations

import sys
import time
from pathlib import Path

from ...registry import Study, register_study

#: the shared ``--seeds`` default (100, the birotor's) is read as this study's own 20
SHARED_SEEDS_DEFAULT = 100
SEEDS = 20
QUICK_SEEDS = 3


@register_study
class Ch07(Study):
    name = "ch07"
    summary = (
        "book ch. 7 (Saeki & Kishi): data-driven multi-loop PID on Wood-Berry (Eqs. 54-55) vs BLT, ZN, SIMC; "
        "the filters against db10 (Figs. 4-5); Section 6 on a hovering stand-in"
    )
    default_out = "results/ch07"

    def run(self, args):
        self.headless()
        from .report import dump_json, write
        from .study import payload, run_all

        out = Path(getattr(args, "out", None) or self.default_out)
        quick = bool(getattr(args, "quick", False))
        seeds = getattr(args, "seeds", None)
        seeds = (QUICK_SEEDS if quick else SEEDS) if seeds in (None, SHARED_SEEDS_DEFAULT) else int(seeds)
        # the interpreted engine: a run of the column costs ~0.4 s, less than compiling the kernels
        backend = "python" if quick else getattr(args, "backend", "python") or "python"
        t0 = time.perf_counter()
        if not getattr(args, "json", False):
            print(f"looplab reproduce ch07: {seeds} noise seeds, backend {backend}", file=sys.stderr)
        res = run_all(quick=quick, seeds=seeds, backend=backend)
        cmd = f"looplab reproduce ch07 --out {out}" + (" --quick" if quick else "") + f" --seeds {seeds}"
        paths = write(res, out, cmd, backend)
        pl = payload(res)
        pl["report_md"] = str(paths["report_md"])
        pl["report_html"] = str(paths["report_html"])
        pl["wall_s"] = time.perf_counter() - t0
        dump_json(pl, out)
        d = pl
        lines = [
            f"report: {paths['report_md']} (and report.html, figures, comparison.csv, ch07.json in {out})",
            f"PI (Eq. 54 printed 0.279, 0.0698 / 0.0368, 0.00834): k_p = {d['pi']['k_p'][0]:.4g}, {d['pi']['k_p'][1]:.4g}; "
            f"k_i = {d['pi']['k_i'][0]:.4g}, {d['pi']['k_i'][1]:.4g}",
            "PID+LP (Eq. 55 printed 0.383, 0.118 / 0.0798, 0.0246 / 0.477, 0.247): k_p = "
            + ", ".join(f"{v:.4g}" for v in d["pid"]["k_p"])
            + "; k_i = "
            + ", ".join(f"{v:.4g}" for v in d["pid"]["k_i"])
            + "; k_d = "
            + ", ".join(f"{v:.4g}" for v in d["pid"]["k_d"]),
            f"BLT: k_c = {d['blt']['k_c'][0]:.4g}, {d['blt']['k_c'][1]:.4g}; tau_I = {d['blt']['tau_i'][0]:.4g}, "
            f"{d['blt']['tau_i'][1]:.4g} min (F = {d['blt']['F']:.4g})",
            f"claims (docs/claims.md): {d['claims_score']['text']}; "
            + "; ".join(
                f"reading {name}: {r['matched']}/{r['total']}"
                + (f", {r['untested']} not judged" if r["untested"] else "")
                for name, r in d["readings"].items()
                if not r["default"]
            )
            + f"; looplab's additions (BLT, db10, hovering stand-in): {d['claims_score']['additions']['matched']}/"
            f"{d['claims_score']['additions']['total']}; wall {pl['wall_s']:.1f} s",
            "db10 (Figs. 4-5): best alpha {:.3f} (the text: 0.5), rho {:.4f} at 0.5; hovering stand-in (Sect. 6): "
            "noise-free design k_p {}; {} of {} noisy designs stable".format(
                d["wavelet"]["best"]["alpha"],
                d["wavelet"]["at_text_alpha"]["rho"],
                ", ".join(f"{v:.4g}" for v in d["hover"]["noise_free"].get("gains", {}).get("k_p", [])) or "none",
                d["hover"]["n_stable"],
                d["hover"]["n_seeds"],
            ),
        ]
        return pl, "\n".join(lines)
