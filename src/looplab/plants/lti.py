"""Bring your own linear plant: any python-control ``StateSpace`` or ``TransferFunction``,
MIMO included, with dead times per input, per output or per input-output pair.

MATLAB's conventions: ``input_delay`` (InputDelay, one per input), ``output_delay``
(OutputDelay, one per output) and ``io_delay`` (IODelay, a matrix ny x nu). For an LTI
plant all three add up per pair, ``theta_ij = in_j + io_ij + out_i``, and the plant is
built exactly from them: if the total depends on the input alone, the system keeps one
realisation whose input channels are the delayed inputs; otherwise every nonzero
element ``G_ij`` gets its own minimal realisation driven by the channel "input j delayed
by theta_ij", and output i sums its row. A fractional dead time is exact (the engine
splits an inner step at each switching instant).

A discrete system (``dt > 0``) becomes a discrete plant of that sample time; its delays
must then be whole samples.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

# the kernels and packing live in the engine (a controller reads a linear plant's matrices)
from ..engine.lti_mimo import lti_matrices, lti_mimo_deriv, lti_mimo_output, pack_lti
from ..engine.system import SystemPlant

__all__ = ["from_lti", "lti_matrices", "lti_mimo_deriv", "lti_mimo_output", "pack_lti"]


def _delays(name: str, v: Any, n: int) -> np.ndarray:
    a = np.zeros(n) if v is None else np.asarray(v, dtype=float)
    if a.ndim == 0:
        a = np.full(n, float(a))
    if a.shape != (n,):
        raise ValueError(f"{name}={np.asarray(v).tolist()!r}: need {n} dead time(s)")
    if not np.isfinite(a).all() or (a < 0).any():
        raise ValueError(f"{name}={a.tolist()!r}: dead times must be finite and >= 0")
    return a


def _names(given, default: Sequence[str], kind: str) -> tuple:
    if given is None:
        return tuple(default)
    given = (given,) if isinstance(given, str) else tuple(given)
    if len(given) != len(default):
        raise ValueError(f"{kind}={list(given)!r}: need {len(default)} name(s)")
    return given


def from_lti(
    sys,
    input_delay=None,
    output_delay=None,
    io_delay=None,
    name: str | None = None,
    inputs: Sequence[str] | None = None,
    outputs: Sequence[str] | None = None,
    u_min=None,
    u_max=None,
    units: dict | None = None,
    x0=None,
) -> SystemPlant:
    """A :class:`~looplab.engine.system.SystemPlant` of a python-control LTI system.

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction
        Continuous (``dt = 0``) or discrete.
    input_delay, output_delay : sequence of float, optional
        Dead time per input / per output (the system's time unit).
    io_delay : array (ny, nu), optional
        Dead time per input-output pair.
    name, inputs, outputs : optional
        Names; default the system's own signal names.
    u_min, u_max : optional
        Command limits per input (or one for all).
    units : dict, optional
        Units by signal name (``"time"`` for the time axis).
    x0 : optional
        Initial state (default zero; only for a single realisation).
    """
    import control

    if isinstance(sys, control.TransferFunction):
        tf = sys
        ss = None
    elif isinstance(sys, control.StateSpace):
        ss, tf = sys, None
    else:
        raise ValueError(f"plant: {type(sys).__name__} is not a python-control StateSpace or TransferFunction")
    ny, nu = sys.noutputs, sys.ninputs
    if sys.dt is True:
        raise ValueError("plant: a discrete system needs a numeric sample time dt (dt=True is not enough)")
    dt = float(sys.dt or 0.0)  # python-control: 0 or None continuous, > 0 discrete
    din = _delays("input_delay", input_delay, nu)
    dout = _delays("output_delay", output_delay, ny)
    dio = np.zeros((ny, nu)) if io_delay is None else np.asarray(io_delay, dtype=float).reshape(ny, nu)
    if not np.isfinite(dio).all() or (dio < 0).any():
        raise ValueError(f"io_delay={dio.tolist()!r}: dead times must be finite and >= 0")
    total = din[None, :] + dio + dout[:, None]
    in_names = _names(inputs, sys.input_labels, "inputs")
    out_names = _names(outputs, sys.output_labels, "outputs")
    single = bool(np.all(np.abs(total - total[0:1, :]) <= 1e-12))
    if single:
        s = ss if ss is not None else control.tf2ss(tf)
        A, B, C, D = (np.asarray(m, dtype=float) for m in (s.A, s.B, s.C, s.D))
        nx = A.shape[0]
        channels = tuple((j, float(total[0, j])) for j in range(nu))
        states = tuple(f"x{i}" for i in range(nx))
        x_init = np.zeros(nx) if x0 is None else np.asarray(x0, dtype=float).reshape(nx)
    else:
        if x0 is not None:
            raise ValueError("x0: only for a plant with one realisation (delays that depend on the input alone)")
        blocks: list = []
        chans: list[tuple[int, float]] = []
        snames: list[str] = []
        for i in range(ny):
            for j in range(nu):
                g = tf[i, j] if tf is not None else control.ss2tf(ss[i, j])  # type: ignore[index]
                if np.allclose(np.asarray(g.num[0][0], dtype=float), 0.0):
                    continue
                r = control.tf2ss(g)
                blocks.append((i, r))
                chans.append((j, float(total[i, j])))
                snames += [f"x{i}{j}_{k}" for k in range(r.nstates)]
        nx = sum(r.nstates for _, r in blocks)
        nc = len(blocks)
        A, B, C, D = np.zeros((nx, nx)), np.zeros((nx, nc)), np.zeros((ny, nx)), np.zeros((ny, nc))
        o = 0
        for c, (i, r) in enumerate(blocks):
            n = r.nstates
            A[o : o + n, o : o + n] = r.A
            B[o : o + n, c] = np.asarray(r.B).ravel()
            C[i, o : o + n] = np.asarray(r.C).ravel()
            D[i, c] = float(np.asarray(r.D).ravel()[0])
            o += n
        channels = tuple(chans)
        states = tuple(snames)
        x_init = np.zeros(nx)
    cnames = (
        tuple(f"{in_names[j]}_applied" for j, _ in channels)
        if single
        else tuple(f"{in_names[j]}->{out_names[i]}" for (i, _), (j, _) in zip(blocks, channels))
    )
    return SystemPlant(
        lti_mimo_deriv,
        lti_mimo_output,
        pack_lti(A, B, None, C, D),
        x_init,
        states,
        in_names,
        out_names,
        channels=channels,
        u_min=() if u_min is None else u_min,
        u_max=() if u_max is None else u_max,
        kind="discrete" if dt else "continuous",
        sample_time=float(dt or 0.0),
        name=name or (sys.name or "lti"),
        units=units or {},
        channel_names=cnames,
    )
