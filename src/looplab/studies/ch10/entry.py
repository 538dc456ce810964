"""``looplab reproduce ch10``: pre-compensated hybrid fuzzy-PID of a proportional hydraulic cylinder."""

from __future__ import annotations

from ...registry import Study, register_study


@register_study
class Ch10(Study):
    name = "ch10"
    summary = "book ch. 10: PID, pre-compensated PID and hybrid fuzzy-PID on a hydraulic cylinder with a dead zone"
    default_out = "results/ch10"

    def run(self, args):
        self.headless()
        from .study import reproduce

        out, quick, backend = self.options(args)
        return reproduce(out, quick=quick, backend=backend)
