"""``looplab reproduce ch06``: book chapter 6 (Blachuta & Grygiel), Table 2, the curves over
h and noise, claims and Monte Carlo."""

from __future__ import annotations

from ...registry import Study, register_study


@register_study
class Ch06(Study):
    name = "ch06"
    summary = "book chapter 6 (Blachuta & Grygiel): Table 2, curves over h and noise, claims, Monte Carlo"
    default_out = "results/ch06"

    def run(self, args):
        self.headless()
        from .study import cli_run

        quick = bool(getattr(args, "quick", False))
        return cli_run(args.out or self.default_out, args.backend, quick=quick, seeds=getattr(args, "seeds", None))
