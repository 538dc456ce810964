"""``looplab reproduce ch02``: visual PID of a redundant planar 3-RRR parallel robot."""

from __future__ import annotations

from ...registry import Study, register_study


@register_study
class Ch02(Study):
    name = "ch02"
    summary = "book ch. 2: saturated-integral visual PID of a redundant 3-RRR robot, kinematics, workspace, (47)-(48)"
    default_out = "results/ch02"
    # plain numpy (the rig's multirate loop in plants/rrr3/sim.py): nothing to compile, so "auto"
    # (the study's own: engine/auto.py) finds no binding and runs interpreted
    default_backend = "auto"

    def run(self, args):
        self.headless()
        from .study import reproduce, summary_text

        out, quick, _ = self.options(args)
        payload = reproduce(out, quick=quick)
        return payload, summary_text(payload)
