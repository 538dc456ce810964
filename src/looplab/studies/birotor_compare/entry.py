"""``looplab reproduce birotor-compare``: CTC, CTC + RFPT, sliding mode and PID-FF (paper's
and tuned) on the simulated double-rotor rig; see docs/birotor-compare.md."""

from __future__ import annotations

import sys

from ...registry import Study, register_study


@register_study
class BirotorCompare(Study):
    name = "birotor-compare"
    summary = "double-rotor testbed beyond the paper: CTC, CTC + RFPT, sliding mode, PID-FF (paper's and tuned)"
    default_out = "results/birotor-compare"

    def run(self, args):
        from .study import run_study

        out, quick, backend = self.options(args)
        seeds = min(int(getattr(args, "seeds", 40) or 40), 40)
        say = None if args.json else (lambda msg: print(f"looplab reproduce birotor-compare: {msg}", file=sys.stderr))
        p = run_study(out, seeds=seeds, quick=quick, backend=backend, say=say)
        pick = p["recommendation"]["pick"]
        lines = [
            f"report: {p['report_md']} (and report.html, table.csv, figures in {out})",
            f"{len(p['contenders'])} controllers x {len(p['cases'])} cases x {p['seeds']} seeds"
            + (" (--quick: presets, few seeds)" if quick else ""),
            "pick for the rig: "
            + (
                f"{pick['controller']} (worst-case mean Eq. 24 {pick['worst_mean']:.1f} deg s, {pick['worst_case']})"
                if pick
                else "none"
            ),
        ]
        sc = p["claims_score"]
        lines.append(
            f"claims: {sc['text']} (the paper's, default reading); looplab's additions "
            f"{sc['additions']['matched']}/{sc['additions']['total']}"
        )
        for r in p["claims"]:
            lines.append(f"{r['id']} [{r['origin']}, {r['reading']}] {r['controller']}: {r['verdict']}")
        lines.append(f"wall time {p['wall_s']:.1f} s")
        slim = {k: v for k, v in p.items() if k not in ("monte_carlo", "tau_boundary", "gentle_pid")}
        return slim, "\n".join(lines)
