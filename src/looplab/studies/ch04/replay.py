"""Replay a controller over a recorded run: its internal state per period (the gains of
Figs. 17 and 19), and a check that the replay commands what the run commanded."""

from __future__ import annotations

import numpy as np

from ...engine.frame import F_R, F_Y, N_FRAME
from ...engine.mimo import SystemResult
from ...engine.system import SystemController


def replay(ctrl: SystemController, res: SystemResult, fields: dict, backend: str = "python") -> dict:
    """Step ``ctrl`` (interpreted) through the measurements and references of ``res`` (recorded
    every period, control from t = 0) on ``backend`` (``"numba"``: the step's compiled twin,
    bit-identical) and return ``{name: trace}`` of the state entries
    ``fields`` (name -> index), plus ``"u"`` (the replayed command of input 0) and
    ``"max_command_mismatch"`` (largest |replayed - recorded| command: 0 for an exact replay)."""
    if res.meta.get("controller") != ctrl.name:
        raise ValueError(f"replay: the run was made with {res.meta.get('controller')!r}, not {ctrl.name!r}")
    ny = len(res.output_names)
    n = len(res.time)
    step = ctrl.step
    if backend == "numba":
        from ...core.kernel import compiled

        step = compiled(step)
    s = ctrl.state0.copy()
    frame = np.zeros((N_FRAME, ny))
    u = np.zeros(len(res.input_names))
    out: dict = {k: np.zeros(n) for k in fields}  # the traces, then the mismatch (a float)
    uu = np.zeros(n)
    ym = np.column_stack([res.signals[f"{o}_meas"] for o in res.output_names])
    yr = np.column_stack([res.signals[f"{o}_ref"] for o in res.output_names])
    for k in range(n):
        frame[F_Y] = ym[k]
        frame[F_R] = yr[k]
        step(s, ctrl.params, frame, u)
        for name, i in fields.items():
            out[name][k] = s[i]
        uu[k] = u[0]
    out["u"] = uu
    out["max_command_mismatch"] = float(np.max(np.abs(uu - res.signals[res.input_names[0]])))
    return out
