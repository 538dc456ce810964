"""``looplab reproduce ch05``: PID against PD with gravity compensation on a hydraulic Gough-Stewart platform."""

from __future__ import annotations

import sys

from ...registry import Study, register_study


@register_study
class Ch05(Study):
    name = "ch05"
    summary = (
        "book ch. 5: classical PID vs PD with gravity compensation (PDGC) on a hydraulic 6-DOF Gough-Stewart platform"
    )
    default_out = "results/ch05"
    # the runs are plain numpy (the platform's 13-body dynamics and six valve-cylinders at 1 ms):
    # no engine kernel is compiled, so the backend does not matter ("auto" finds no binding and
    # runs interpreted)
    default_backend = "auto"

    def run(self, args):
        self.headless()
        from .study import reproduce

        out, quick, _ = self.options(args)
        say = (
            None
            if getattr(args, "json", False)
            else (lambda msg: print(f"looplab reproduce ch05: {msg}", file=sys.stderr))
        )
        return reproduce(out, quick=quick, progress=say)
