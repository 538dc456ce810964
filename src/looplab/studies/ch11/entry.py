"""``looplab reproduce ch11``: the DNN-PID against the conventional PID on a pneumatic-muscle arm."""

from __future__ import annotations

from ...registry import Study, register_study


@register_study
class Ch11(Study):
    name = "ch11"
    summary = "book ch. 11: online DNN gain-scheduling PID (SIG, HYP) against the PID on a pneumatic-muscle arm"
    default_out = "results/ch11"
    # a few dozen single runs, no batch: interpreted, a 40 s run costs ~1.5 s of CPU and --quick
    # (24 runs of 4 s and the figure) ~10 s on this 2-core machine; compiled, the first compile
    # alone is ~20 s, the full study then 11 s (`--backend numba`, the same bits). "auto"
    # (engine/auto.py): interpreted until a background compile has cached every binding a run
    # made, compiled from then on
    default_backend = "auto"

    def run(self, args):
        self.headless()
        from .study import reproduce

        out, quick, backend = self.options(args)
        return reproduce(out, quick=quick, backend=backend)
