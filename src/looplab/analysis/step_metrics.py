"""Step-response figures of any recorded response (rise time, settling time, overshoot,
undershoot, peak, steady-state error per step of the reference): python-control's
:func:`control.step_info` definitions, computed in :mod:`looplab.engine.step_info` (a run's
result reports them, and the engine may not import analysis) and re-exported here."""

from __future__ import annotations

from ..engine.step_info import (
    BAND,
    RISE,
    declares_start_step,
    response_steps,
    step_info,
    step_segments,
    step_summary,
)

__all__ = ["BAND", "RISE", "declares_start_step", "response_steps", "step_info", "step_segments", "step_summary"]
