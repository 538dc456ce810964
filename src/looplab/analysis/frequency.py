"""The loop in the frequency domain: open-loop response, gain, phase and delay margins,
sensitivity peaks and (MIMO) singular values, for any registered plant and controller.

The loop is the sampled one the engine simulates: the exact zero-order-hold plant
(:meth:`looplab.analysis.linearize.LinearPlant.discretize`, dead times exact, also
fractional ones) under the linearised controller, broken at the plant input, with the
convention ``L = -K P`` (the commands feed back with a minus sign; the closed loop is
stable when ``1 + L`` has no zeros outside the unit circle). SISO margins are python-control's
:func:`control.stability_margins` of that loop; :func:`margins_of` computes the same from
any frequency response (an exact ``exp(-j w d)`` included, no Padé approximant), and the
tests check the two against each other.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


def margins_of(fun, w) -> dict:
    """Gain, phase and delay margins of a SISO loop from its frequency response.

    Parameters
    ----------
    fun : callable
        ``fun(w) -> L(jw)`` for an array of frequencies (rad per time unit).
    w : array_like
        A dense increasing grid; crossings found on it are refined by root finding.

    Returns
    -------
    dict
        ``gain_margin`` (factor; inf when the phase never crosses -180 deg), ``phase_margin``
        (deg), ``w_phase_crossover``, ``w_gain_crossover`` (rad per time unit; None if none),
        ``delay_margin`` (time unit: phase margin / gain crossover; None if none). Where there are
        several crossings, the smallest margin is reported, as python-control does.
    """
    from scipy.optimize import brentq

    w = np.asarray(w, dtype=float)
    L = np.asarray(fun(w), dtype=complex)
    mag = np.abs(L)

    def mag_at(x):
        return float(abs(fun(np.array([x]))[0])) - 1.0

    def imag_at(x):
        return float(np.imag(fun(np.array([x]))[0]))

    wg = []
    for k in np.nonzero(np.diff(np.sign(mag - 1.0)) != 0)[0]:
        wg.append(brentq(mag_at, w[k], w[k + 1], xtol=1e-14, rtol=1e-14))
    wp = []
    im = L.imag
    for k in np.nonzero(np.diff(np.sign(im)) != 0)[0]:
        if L.real[k] < 0 or L.real[k + 1] < 0:
            x = brentq(imag_at, w[k], w[k + 1], xtol=1e-14, rtol=1e-14)
            if np.real(fun(np.array([x]))[0]) < 0:
                wp.append(x)
    gm, w_pc = math.inf, None
    for x in wp:
        g = 1.0 / abs(fun(np.array([x]))[0])
        if abs(math.log(g)) < abs(math.log(gm)) or gm == math.inf:
            gm, w_pc = g, x
    pm, w_gc, dm = math.inf, None, None
    for x in wg:
        ph = math.degrees(np.angle(fun(np.array([x]))[0]))
        p = (ph + 180.0) % 360.0
        p = p - 360.0 if p > 180.0 else p
        if abs(p) < abs(pm):
            pm, w_gc = p, x
    if w_gc is not None and w_gc > 0:
        dm = math.radians(pm) / w_gc
    return {
        "gain_margin": gm,
        "phase_margin": pm,
        "w_phase_crossover": w_pc,
        "w_gain_crossover": w_gc,
        "delay_margin": dm,
    }


@dataclass
class Loop:
    """A linearised sampled loop: plant ``P`` (commands to measurements) and controller
    ``K`` (measurements to commands, ``du = K dy``), both discrete python-control
    ``StateSpace`` at ``Ts``; ``inputs``, ``outputs`` name the plant's signals."""

    P: object
    K: object
    Ts: float
    inputs: tuple
    outputs: tuple

    @property
    def L(self):
        """The loop broken at the plant input, ``-K P`` (nu x nu)."""
        return -self.K * self.P

    @property
    def L_out(self):
        """The loop broken at the plant output, ``-P K`` (ny x ny)."""
        return -self.P * self.K

    def grid(self, n: int = 2000) -> np.ndarray:
        """Frequencies from 1e-4 of Nyquist to just under it (rad per time unit)."""
        wn = math.pi / self.Ts
        return np.logspace(math.log10(wn * 1e-4), math.log10(wn * 0.9999), n)

    def response(self, sys, w) -> np.ndarray:
        """(len(w), out, in) frequency response of a python-control system at ``w``."""
        # squeeze=False: always (out, in, len(w)), whatever python-control's squeeze default is
        # (with squeeze_frequency_response=True a one-input system came back (out, len(w)))
        fr = np.asarray(sys(np.exp(1j * np.asarray(w) * self.Ts), squeeze=False))
        return np.moveaxis(fr, -1, 0)

    def loop_at_a_time(self, i: int):
        """``fun(w)``: the loop broken at input ``i`` with every other loop closed,
        ``L_ii - L_io (I + L_oo)^-1 L_oi`` (``L = -K P``)."""
        nu = len(self.inputs)
        others = [j for j in range(nu) if j != i]

        def fun(w):
            R = self.response(self.L, w)
            out = np.empty(len(R), dtype=complex)
            for k, M in enumerate(R):
                if not others:
                    out[k] = M[i, i]
                    continue
                Loo = M[np.ix_(others, others)]
                out[k] = M[i, i] - M[i, others] @ np.linalg.solve(np.eye(len(others)) + Loo, M[others, i])
            return out

        return fun

    def margins(self) -> list[dict]:
        """Per loop (input): the margins of :func:`margins_of`; for a SISO loop also
        python-control's :func:`control.stability_margins` (``python_control``)."""
        import control

        w = self.grid()
        out = []
        for i, name in enumerate(self.inputs):
            m = margins_of(self.loop_at_a_time(i), w)
            m["input"] = name
            if len(self.inputs) == 1 and len(self.outputs) == 1:
                import warnings

                with warnings.catch_warnings():  # its fall-back to the frd method is announced, and fine
                    warnings.simplefilter("ignore", UserWarning)
                    gm, pm, _, wpc, wgc, _ = control.stability_margins(self.L, returnall=False)
                m["python_control"] = {
                    "gain_margin": float(gm),
                    "phase_margin": float(pm),
                    "w_phase_crossover": float(wpc),
                    "w_gain_crossover": float(wgc),
                }
            out.append(m)
        return out

    def sensitivity(self) -> dict:
        """Peaks over the grid: ``Ms = max sigma_max(S)``, ``Mt = max sigma_max(T)`` at the
        plant output (``S = (I + L_out)^-1``, ``T = I - S``), and where they are."""
        w = self.grid()
        R = self.response(self.L_out, w)
        ny = R.shape[1]
        s_max, t_max = np.empty(len(w)), np.empty(len(w))
        for k, M in enumerate(R):
            S = np.linalg.inv(np.eye(ny) + M)
            s_max[k] = np.linalg.svd(S, compute_uv=False)[0]
            t_max[k] = np.linalg.svd(np.eye(ny) - S, compute_uv=False)[0]
        ks, kt = int(s_max.argmax()), int(t_max.argmax())
        return {"Ms": float(s_max[ks]), "w_Ms": float(w[ks]), "Mt": float(t_max[kt]), "w_Mt": float(w[kt])}

    def singular_values(self, w=None) -> tuple[np.ndarray, np.ndarray]:
        """``(w, sigma)``: the singular values of ``L_out`` (len(w), ny), largest first."""
        w = self.grid(400) if w is None else np.asarray(w)
        R = self.response(self.L_out, w)
        return w, np.array([np.linalg.svd(M, compute_uv=False) for M in R])

    def frd(self, which: str = "L", w=None):
        """The loop's frequency response as a python-control ``FrequencyResponseData``:
        ``which`` ``"L"`` (at the plant input), ``"L_out"``, ``"S"`` or ``"T"`` (at the output)."""
        import control

        w = self.grid(800) if w is None else np.asarray(w, dtype=float)
        if which in ("L", "L_out"):
            R = self.response(self.L if which == "L" else self.L_out, w)
        elif which in ("S", "T"):
            Lo = self.response(self.L_out, w)
            eye = np.eye(Lo.shape[1])
            S = np.array([np.linalg.inv(eye + M) for M in Lo])
            R = S if which == "S" else np.array([eye - M for M in S])
        else:
            raise ValueError(f"which={which!r}: allowed L, L_out, S, T")
        return control.frd(np.moveaxis(R, 0, -1), w)

    def stable(self) -> bool:
        """The closed loop's poles inside the unit circle (``feedback(P, -K)``... as
        ``I - K P`` with the minus of ``du = K dy``)."""
        import control

        cl = control.feedback(self.P, self.K, sign=+1)
        return bool(np.all(np.abs(cl.poles()) < 1.0))


def _controller(pm, cm, c, s, plant):
    """The controller as the general engine runs it: ``cm.build(c, plant, Ts)``, unless the
    plant builds its own controllers for a loop itself. A plant model says so with two
    optional members, looked up here by name (the generic layer names no plant):

    * ``not_linearisable``: controller name -> why one period's Jacobian of that controller
      is no LTI model of it (then ``looplab analyze`` refuses it with the reason);
    * ``analysis_controller(controller, cparams, scenario)``: the
      :class:`~looplab.engine.system.SystemController` its own loop runs, or None for
      ``build``."""
    why = getattr(pm, "not_linearisable", {}).get(cm.name)
    if why:
        raise ValueError(f"--controller {cm.name}: the {pm.name} loop under it cannot be linearised: {why}")
    own = getattr(pm, "analysis_controller", None)
    ctrl = own(cm, c, s) if own is not None else None
    return ctrl if ctrl is not None else cm.build(c, plant, s.Ts)


def analyze_loop(
    plant_name: str,
    controller: str | None = None,
    at: dict | None = None,
    settings: dict | None = None,
    w0: dict | None = None,
):
    """The loop of a registered plant and controller, linearised around an operating point:
    ``(loop, info)`` with the :class:`Loop` and a dict of the operating point, the linear
    plant (``info["lin"]``: :class:`~looplab.analysis.linearize.LinearPlant`) and its channels.

    ``at`` names outputs or inputs and their values (default: each output at the scenario's
    first set point); ``settings`` are ``name=value`` plant or controller settings as
    ``looplab simulate --set`` takes them; ``w0`` the disturbance inputs' operating values
    by name (default 0)."""
    from .. import registry as R
    from .linearize import linearize_controller, linearize_plant

    pm = R.plant(plant_name)
    cm = R.get_controller(controller or pm.default_controller, pm)
    p, c, s = R.split_settings(settings or {}, pm, cm, pm.scenario())
    plant = pm.system(p)
    point = pm.set_points(plant.outputs) if not at else dict(at)
    lin = linearize_plant(plant, at=point, w0=w0 or None)
    ctrl = _controller(pm, cm, c, s, plant)
    # the controller's own period (a plant's own controller may run another than the scenario's)
    Ts = ctrl.Ts
    K = linearize_controller(ctrl, lin.y0, nu=len(plant.inputs))
    P = lin.discretize(Ts) if not lin.dt else lin.channel_ss()
    loop = Loop(P, K, Ts, plant.inputs, plant.outputs)
    info = {
        "plant": pm.name,
        "controller": cm.name,
        "Ts": Ts,
        "time_unit": plant.units.get("time", "s"),
        "operating_point": {
            "given": point,
            "states": dict(zip(plant.states, lin.x0.tolist())),
            "inputs": dict(zip(plant.inputs, lin.u0.tolist())),
            "outputs": dict(zip(plant.outputs, lin.y0.tolist())),
            "disturbances": dict(zip(plant.disturbances, [] if lin.w0 is None else lin.w0.tolist())),
        },
        "units": {n: plant.unit(n) for n in (*plant.inputs, *plant.outputs)},
        "linear_plant": {"A": lin.A.tolist(), "B": lin.B.tolist(), "C": lin.C.tolist(), "D": lin.D.tolist()},
        "channels": [
            {"input": plant.inputs[j], "dead_time": d, "name": n}
            for (j, d), n in zip(plant.channels, plant.channel_names)
        ],
        "lin": lin,
    }
    return loop, info
