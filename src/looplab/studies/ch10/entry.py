"""``looplab reproduce ch10``: pre-compensated hybrid fuzzy-PID of a proportional hydraulic cylinder."""

from __future__ import annotations

from ...registry import Study, register_study


@register_study
class Ch10(Study):
    name = "ch10"
    summary = "book ch. 10: PID, pre-compensated PID and hybrid fuzzy-PID on a hydraulic cylinder with a dead zone"
    default_out = "results/ch10"
    # a few dozen single runs of a few seconds, no batch: interpreted, `reproduce ch10` takes
    # 109 s (--quick 26 s); compiled on a cold cache --quick alone took 184 s, all compiles
    # (2-core AMD EPYC, quiet). The study's "auto" (engine/auto.py): interpreted until a background
    # compile has cached every binding a run made, compiled from then on (the same bits)
    default_backend = "auto"

    def run(self, args):
        self.headless()
        from .study import reproduce

        out, quick, backend = self.options(args)
        return reproduce(out, quick=quick, backend=backend)
