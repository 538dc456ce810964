"""``looplab reproduce ch08``: the flexible arm's MPID, its criterion against K_vc and the SCG-trained surrogate."""

from __future__ import annotations

from ...registry import Study, register_study


@register_study
class Ch08(Study):
    name = "ch08"
    summary = "book ch. 8: modified PID of a flexible arm, criterion against K_vc, a 5-5-7-1 network trained by SCG"
    default_out = "results/ch08"
    # the full run is ~400 runs of 10 s in compiled batches (a compile of ~40 s on a cold cache,
    # then ~0.07 s a run); --quick runs three runs of a reduced model interpreted (no compile)
    # unless --backend says otherwise
    default_backend = "numba"

    def run(self, args):
        self.headless()
        from .study import reproduce

        out, quick, _ = self.options(args)
        given = getattr(args, "backend", None)  # None: not on the command line
        backend = given or ("python" if quick else self.default_backend)
        return reproduce(out, quick=quick, backend=backend)
