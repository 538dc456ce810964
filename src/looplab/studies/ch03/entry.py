"""``looplab reproduce ch03``: PID and PID + roll-moment rejection of a pneumatic active roll control."""

from __future__ import annotations

from ...registry import Study, register_study


@register_study
class Ch03(Study):
    name = "ch03"
    summary = "book ch. 3: passive vs PID vs PID + roll-moment rejection on a 14-DOF vehicle (step steer, DLC)"
    default_out = "results/ch03"
    # a few dozen single 10-s runs of 1000 periods, no batch: interpreted (about 1.2 s a run on a
    # quiet 2-core machine); a compile of the 29-state plant costs more than --quick's six runs.
    # "auto" (engine/auto.py): interpreted until a background compile has cached every binding a
    # run made, compiled from then on (the same bits)
    default_backend = "auto"

    def run(self, args):
        self.headless()
        from .study import reproduce

        out, quick, backend = self.options(args)  # --backend, else the study's own (python)
        return reproduce(out, quick=quick, backend=backend)
