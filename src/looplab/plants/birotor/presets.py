"""Named parameter sets of the birotor's controllers beyond the paper's Table 3: what
``looplab birotor simulate --controller pid-ff --gains NAME`` selects, and the tuned
values that ``looplab reproduce birotor-compare --quick`` uses instead of tuning again.

Each set names the command that produced it. The tuned ones come from looplab's robust
objective (:mod:`looplab.tuning.robust`: mean Eq. 24 over the nominal plant and Fig. 16's
cases, 16 common noise seeds, at most 80 evaluations), run by the full comparison
``looplab reproduce birotor-compare --out results/birotor-compare --seeds 40`` on
2026-12-16 (its report lists them under "Controllers"; docs/birotor-compare.md).
"""

from __future__ import annotations

from dataclasses import replace

from .pid_ff import TABLE3, PIDFFGains

_FULL_RUN = "looplab reproduce birotor-compare --seeds 40 (2026-12-16)"

#: PID-FF gains by name. K_P in s/deg, K_I in 1/s, K_D in s (the ideal form of Table 3);
#: T_D and the period stay Table 3's.
PID_FF_GAINS: dict[str, PIDFFGains] = {
    # the paper's Table 3 (the default)
    "table3": TABLE3,
    # robust.tune("pid-ff", 0.0, kind="axes"): the nominal plant only
    "tuned-nominal": replace(
        TABLE3,
        kp=2.7686710363056855e-05,
        ki=0.1045692685574895,
        kd=0.16492122492786296,
        source=f"looplab robust tuning on the nominal plant; {_FULL_RUN}",
    ),
    # robust.tune("pid-ff", 0.25, kind="corners"): the 16 corners of the +-25 % box
    "tuned-box": replace(
        TABLE3,
        kp=1.9243131775041988e-05,
        ki=0.9297540244289547,
        kd=0.22756702732509643,
        source=f"looplab robust tuning over the +-25 % box (16 corners); {_FULL_RUN}",
    ),
    # the paper's "less aggressive" PID (Section 4) by the stated criterion "no overshoot
    # peaks": of the grid K_P x (0.5 .. 8), K_I x (1 .. 0.02) of Table 3, the set with the
    # lowest noise-free Eq. 24 whose largest overshoot at the trajectory's steps is <= 2 %
    # (looplab.studies.birotor_compare.contenders.gentle_pid; any run of
    # 'looplab reproduce birotor-compare', the grid is noise free). No set with both
    # factors <= 1 qualifies, so K_P is raised.
    "no-peaks": replace(
        TABLE3,
        kp=4.0 * TABLE3.kp,
        ki=0.02 * TABLE3.ki,
        source="no overshoot peaks: K_P x 4, K_I x 0.02 of Table 3 (birotor-compare's grid, overshoot <= 2 %)",
    ),
}

#: the robust-tuned parameters of the other controllers (same run as the PID-FF sets):
#: ``looplab birotor simulate --controller ctc --lambda 2.5464``, ``--controller smc
#: --lambda 2.5348 --k 519.82 --w 192.94``, ``--controller ctc-rfpt --rfpt-ac 2.5347e-8
#: --rfpt-t-acc 0.17523``
TUNED = {
    "ctc-tuned": {"lambda": 2.5464024851280165},
    "smc-tuned": {"lam": 2.5347711711440155, "k": 519.8173259824812, "w": 192.9394451315263},
    "ctc-rfpt-tuned": {"a_c": 2.5346500703757825e-08, "t_acc": 0.17522717447499897},
}


def pid_ff_gains(name: str) -> PIDFFGains:
    """The PID-FF set ``name`` of :data:`PID_FF_GAINS`; ValueError naming the allowed ones."""
    if name not in PID_FF_GAINS:
        raise ValueError(f"--gains {name!r}: allowed {', '.join(PID_FF_GAINS)}")
    return PID_FF_GAINS[name]
