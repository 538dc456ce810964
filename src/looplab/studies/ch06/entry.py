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

        out, quick, backend = self.options(args)
        return cli_run(out, backend, quick=quick, seeds=getattr(args, "seeds", None))
