"""Classical PID tuning rules for a SISO plant, with the margins of each result.

A plant is :class:`SisoPlant` (a rational python-control transfer function and a dead
time, evaluated exactly: ``e^{-j w theta}``, no Pade approximation in the frequency
response). Rules (all return :class:`PIDGains` in the parallel form
``C(s) = kp + ki/s + kd s``):

* ``zn`` (Ziegler-Nichols 1942, step response / reaction curve) on a FOPDT model
  ``k e^{-theta s}/(T s + 1)``: ``a = k theta / T``; P ``1/a``; PI ``0.9/a, Ti = 3 theta``;
  PID ``1.2/a, Ti = 2 theta, Td = theta/2``.
* ``zn-ultimate`` (Ziegler-Nichols ultimate sensitivity): P ``0.5 Ku``; PI ``0.45 Ku,
  Ti = Pu/1.2``; PID ``0.6 Ku, Ti = Pu/2, Td = Pu/8``, with ``Ku``, ``Pu`` from the exact
  phase crossover of the plant.
* ``cohen-coon`` (Cohen and Coon 1953), with ``r = theta/T``: P ``(T/(k theta))(1 + r/3)``;
  PI ``(T/(k theta))(0.9 + r/12), Ti = theta (30 + 3r)/(9 + 20r)``; PID
  ``(T/(k theta))(4/3 + r/4), Ti = theta (32 + 6r)/(13 + 8r), Td = 4 theta/(11 + 2r)``.
* ``imc`` (IMC / lambda tuning, Rivera, Morari and Skogestad 1986, Table 1): PI
  ``kp = T/(k (lambda + theta)), Ti = T``; PID (first-order Pade of the delay)
  ``kp = (T + theta/2)/(k (lambda + theta/2)), Ti = T + theta/2, Td = T theta/(2T + theta)``.
* ``simc`` (Skogestad 2003, Eqs. 20-21 with the half rule, Eq. 8-9): PI on the FOPDT
  ``kc = T/(k (tau_c + theta)), tau_I = min(T, 4 (tau_c + theta))``; PID on the SOPDT
  (``T1 >= T2``) in series form ``tau_D = T2``, converted to parallel form.
* ``amigo`` (Astrom and Hagglund 2006, "Advanced PID control", Eqs. 7.6 and 7.8; FOPDT):
  PI ``K = 0.15/k + (0.35 - theta T/(theta + T)^2) T/(k theta),
  Ti = 0.35 theta + 13 theta T^2/(T^2 + 12 theta T + 7 theta^2)``; PID
  ``K = (0.2 + 0.45 T/theta)/k, Ti = (0.4 theta + 0.8 T)/(theta + 0.1 T) theta,
  Td = 0.5 theta T/(0.3 theta + T)``.
* ``pidtune`` (a loop-shaping tuner in the spirit of MATLAB's ``pidtune``): given a target
  phase margin, the largest gain crossover at which a PI (or PID with ``Ti = 4 Td``) puts
  ``|L| = 1`` with that phase margin and the closed loop is stable (checked on a Pade
  approximation of order 12 of the delay; the margins are then the exact ones).

A plant is read from text by :func:`parse_plant`; ``plant: NAME, OUT, IN`` takes the element of
a registered plant, a nonlinear one linearised around an operating point by
:func:`looplab.analysis.linearize.linearize` (:func:`registered_element`,
:func:`linearized_element`, which also takes any ``SystemPlant`` such as
:func:`looplab.plants.function.from_function` builds).

The FOPDT model of a rational plant is Skogestad's half rule where it applies (real
stable poles, no zeros), else a least-squares fit of the step response
(:func:`fit_fopdt`). Margins: python-control's ``stability_margins`` on the loop's exact
frequency response (an FRD on a dense grid when there is a dead time).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from typing import Any

import numpy as np

RULES = ("zn", "zn-ultimate", "cohen-coon", "imc", "simc", "amigo", "pidtune")
FORMS = ("P", "PI", "PID")
#: the rules that give a P controller too
P_RULES = ("zn", "zn-ultimate", "cohen-coon")


@dataclass(frozen=True)
class SisoPlant:
    """``P(s) = num(s)/den(s) e^{-delay s}``.

    Attributes
    ----------
    num, den : tuple of float
        Polynomial coefficients, highest power first (python-control's convention).
    delay : float
        Dead time (the plant's time unit), >= 0.
    name : str
        A label for reports.
    point : dict or None
        Where a linearised plant came from: the operating point (states, inputs, outputs).
    """

    num: tuple
    den: tuple
    delay: float = 0.0
    name: str = "plant"
    point: dict | None = field(default=None, compare=False)

    def __post_init__(self):
        num = tuple(float(v) for v in np.atleast_1d(self.num))
        den = tuple(float(v) for v in np.atleast_1d(self.den))
        if not den or not any(den) or not all(map(math.isfinite, num + den)):
            raise ValueError(f"den={den!r}: must be finite coefficients, not all zero")
        if not (math.isfinite(self.delay) and self.delay >= 0):
            raise ValueError(f"delay={self.delay!r}: must be a finite number >= 0")
        den = np.trim_zeros(np.asarray(den), "f")
        num = np.trim_zeros(np.asarray(num), "f") if any(num) else np.zeros(1)
        if len(num) > len(den):
            raise ValueError(f"num={tuple(num)!r}: the plant must be proper (degree of num <= degree of den)")
        object.__setattr__(self, "num", tuple(num.tolist()))
        object.__setattr__(self, "den", tuple(den.tolist()))

    @property
    def tf(self):
        """The rational part as a python-control ``TransferFunction``."""
        import control

        return control.tf(list(self.num), list(self.den))

    def freq(self, w) -> np.ndarray:
        """The exact frequency response ``P(j w)`` (w in rad per time unit)."""
        s = 1j * np.asarray(w, dtype=float)
        return np.polyval(self.num, s) / np.polyval(self.den, s) * np.exp(-s * self.delay)

    @property
    def gain(self) -> float:
        """Steady-state gain ``P(0)``."""
        if self.den[-1] == 0:
            raise ValueError(f"{self.name}: has a pole at s = 0 (no steady-state gain)")
        return self.num[-1] / self.den[-1]

    def poles(self) -> np.ndarray:
        return np.roots(self.den)

    def zeros(self) -> np.ndarray:
        return np.roots(self.num) if len(self.num) > 1 else np.zeros(0)

    def step(self, t) -> np.ndarray:
        """Unit-step response on ``t``: python-control's response of the rational part on an
        equally spaced grid of ``max(4001, 4 len(t))`` points from 0 to the last time less the
        delay, linearly interpolated at ``t`` less the delay (exact up to that interpolation)."""
        import control

        t = np.asarray(t, dtype=float)
        tt = np.clip(t - self.delay, 0.0, None)
        # python-control wants an equally spaced grid: a fine one, interpolated
        grid = np.linspace(0.0, max(float(tt.max(initial=0.0)), 1e-12), max(4001, 4 * t.size))
        r = control.step_response(self.tf, T=grid)
        return np.interp(tt, r.time, np.squeeze(r.outputs))


@dataclass(frozen=True)
class FOPDT:
    """``k e^{-theta s}/(T s + 1)``: gain (output per input unit), time constant and dead
    time (time unit). ``T2`` > 0 makes it a SOPDT ``k e^{-theta s}/((T s + 1)(T2 s + 1))``."""

    k: float
    T: float
    theta: float
    T2: float = 0.0
    how: str = ""

    def __post_init__(self):
        if not (math.isfinite(self.k) and self.k != 0):
            raise ValueError(f"k={self.k!r}: must be a finite nonzero gain")
        if not (math.isfinite(self.T) and self.T > 0):
            raise ValueError(f"T={self.T!r}: must be > 0")
        if not (math.isfinite(self.theta) and self.theta >= 0):
            raise ValueError(f"theta={self.theta!r}: must be >= 0")
        if not (math.isfinite(self.T2) and self.T2 >= 0):
            raise ValueError(f"T2={self.T2!r}: must be >= 0")

    def plant(self) -> SisoPlant:
        den = np.polymul([self.T, 1.0], [self.T2, 1.0]) if self.T2 > 0 else [self.T, 1.0]
        return SisoPlant((self.k,), tuple(den), self.theta, name="fopdt" if self.T2 == 0 else "sopdt")


@dataclass(frozen=True)
class PIDGains:
    """``C(s) = kp + ki/s + kd s`` (parallel form); ``Ti = kp/ki``, ``Td = kd/kp``.

    Attributes
    ----------
    kp : float
        Proportional gain (input units per output unit).
    ki : float
        Integral gain (per time unit).
    kd : float
        Derivative gain (times time unit).
    rule, form : str
        Where the gains came from and the structure (P, PI, PID).
    model : dict
        The model the rule used (FOPDT fit, ultimate point).
    """

    kp: float
    ki: float = 0.0
    kd: float = 0.0
    rule: str = ""
    form: str = "PID"
    model: dict = field(default_factory=dict)

    @property
    def Ti(self) -> float:
        return math.inf if self.ki == 0 else self.kp / self.ki

    @property
    def Td(self) -> float:
        return 0.0 if self.kp == 0 else self.kd / self.kp

    def freq(self, w) -> np.ndarray:
        s = 1j * np.asarray(w, dtype=float)
        return self.kp + self.ki / s + self.kd * s

    def tf(self):
        import control

        return control.tf([self.kd, self.kp, self.ki], [1.0, 0.0]) if self.ki else control.tf([self.kd, self.kp], [1.0])


def _from_ti_td(kp, Ti, Td, rule, form, model) -> PIDGains:
    return PIDGains(
        kp=float(kp),
        ki=0.0 if not math.isfinite(Ti) else float(kp / Ti),
        kd=float(kp * Td),
        rule=rule,
        form=form,
        model=model,
    )


# -- parsing ---------------------------------------------------------------------------

_ALLOWED = re.compile(r"^[0-9s+\-*/^().eE ]*$")
_EXP = re.compile(r"exp\(\s*-\s*([0-9.]+(?:[eE][-+]?[0-9]+)?)\s*\*?\s*s\s*\)")


def _bad_plant(text):
    raise ValueError(f"--plant {text!r}: give 'plant: NAME, OUTPUT, INPUT' (e.g. 'plant: wood-berry, xD, R')")


def _check_at(at: dict, plant, label: str) -> None:
    for k in at:
        if k not in plant.outputs and k not in plant.inputs:
            raise ValueError(
                f"--at {k}: not an output or input of {label} (outputs: {', '.join(plant.outputs)}; "
                f"inputs: {', '.join(plant.inputs)})"
            )


def _trim_numerator(num: np.ndarray, den: np.ndarray) -> np.ndarray:
    """Drop the leading numerator terms that finite differences leave at rounding level: a
    term ``b_k s^k`` below 1e-8 of the numerator's largest term at ten times the fastest
    pole's frequency is noise (it would otherwise fake a higher-order numerator, i.e. a
    zero near infinity, and change the relative degree the rules see)."""
    num = np.atleast_1d(np.asarray(num, dtype=float))
    p = np.roots(den) if len(den) > 1 else np.zeros(0)
    w = 10.0 * max(float(np.max(np.abs(p))) if p.size else 1.0, 1e-12)
    while len(num) > 1:
        terms = np.abs(num) * w ** np.arange(len(num) - 1, -1, -1)
        if terms[0] > 1e-8 * terms.max():
            break
        num = num[1:]
    if np.all(num == 0):
        return np.zeros(1)
    return num


def _element(A, B, C, D, src, delays, out_delay, i, j, label, clean: bool) -> SisoPlant:
    """The SISO element output ``i`` <- input ``j`` of ``dx = A x + B uc, y = C x + D uc``
    whose channel ``c`` is input ``src[c]`` delayed by ``delays[c]`` (output ``i`` delayed
    by ``out_delay``). ``clean``: the matrices come from finite differences."""
    import control

    parts = []
    for k, (jj, delay) in enumerate(zip(src, delays)):
        if jj != j:
            continue
        d = np.asarray(D, dtype=float)[i, k]
        if A.shape[0] == 0:
            num, den = np.array([d]), np.array([1.0])
        else:
            # SISO ss -> tf by scipy, then python-control's tf minreal (its ss minreal needs slycot)
            G = control.tf(control.ss(A, B[:, [k]], C[[i], :], np.array([[d]])))
            num, den = np.atleast_1d(np.squeeze(G.num[0][0])), np.atleast_1d(np.squeeze(G.den[0][0]))
            if clean:
                num = _trim_numerator(num, den)
            G = control.minreal(control.tf(num, den), verbose=False)
            num, den = np.atleast_1d(np.squeeze(G.num[0][0])), np.atleast_1d(np.squeeze(G.den[0][0]))
        scale = max(1.0, float(np.max(np.abs(C[i]), initial=0.0)), abs(d))
        if np.max(np.abs(num)) > 1e-12 * scale:
            parts.append((control.tf(num, den), delay + out_delay))
    if not parts:
        raise ValueError(f"--plant {label}: the input does not reach the output")
    if len({d for _, d in parts}) > 1:
        raise ValueError(f"--plant {label}: paths with different dead times (not one SISO delay)")
    G = sum((g for g, _ in parts[1:]), parts[0][0])
    if len(parts) > 1:
        G = control.minreal(G, verbose=False)
    num, den = np.atleast_1d(np.squeeze(G.num[0][0])), np.atleast_1d(np.squeeze(G.den[0][0]))
    return SisoPlant(tuple(num.tolist()), tuple(den.tolist()), parts[0][1], name=label)


def registered_element(name: str, output: str, inp: str, at: dict | None = None) -> SisoPlant:
    """The element ``output <- input`` of a registered plant (default parameters).

    An LTI plant built by :func:`looplab.plants.lti.from_lti` is read exactly from its
    matrices (the same at every operating point; ``at`` is only checked). Any other plant,
    nonlinear ones included, is linearised by :func:`looplab.analysis.linearize.linearize`
    around the equilibrium with the outputs and inputs of ``at`` at their values (default:
    each output the scenario's reference names at its first level), its dead times kept
    exact; see :func:`linearized_element`."""
    from .. import registry
    from ..plants.lti import lti_matrices, lti_mimo_deriv

    pm = registry.plant(name)
    sysp = pm.system(pm.params())
    label = f"'plant: {name}, {output}, {inp}'"
    if output not in sysp.outputs or inp not in sysp.inputs:
        raise ValueError(f"--plant {label}: outputs {', '.join(sysp.outputs)}; inputs {', '.join(sysp.inputs)}")
    if sysp.deriv is not lti_mimo_deriv:
        return linearized_element(
            sysp,
            output,
            inp,
            at=pm.set_points(sysp.outputs) if at is None else at,
            name=name,
        )
    _check_at(dict(at or {}), sysp, name)
    A, B, _, C, D = lti_matrices(sysp)
    i, j = sysp.outputs.index(output), sysp.inputs.index(inp)
    out_delay = sysp.output_delay[i] if sysp.output_delay else 0.0
    src = tuple(jj for jj, _ in sysp.channels)
    delays = tuple(d for _, d in sysp.channels)
    p = _element(A, B, C, D, src, delays, out_delay, i, j, label, clean=False)
    return SisoPlant(
        p.num,
        p.den,
        p.delay,
        name=f"{name} {output}<-{inp}",
        point={
            "how": "LTI (exact matrices; the same at every operating point)",
            "time_unit": sysp.units.get("time", "s"),
        },
    )


def linearized_element(plant, output: str, inp: str, at: dict | None = None, name: str | None = None) -> SisoPlant:
    """The element ``output <- input`` of any plant of the general engine linearised around
    an equilibrium: a :class:`~looplab.engine.system.SystemPlant` (e.g. from
    :func:`looplab.plants.function.from_function`) or a registered name.

    The equilibrium has the outputs and inputs named in ``at`` at their values
    (:func:`looplab.analysis.linearize.operating_point`); ``dx = A dx + B du`` by central
    differences (:func:`looplab.analysis.linearize.linearize`), the channel's dead time
    (plus the output's) kept as the exact factor ``e^{-theta s}``. The result's ``point``
    holds the operating point (states, inputs, outputs). Continuous-time plants only."""
    from ..analysis.linearize import linearize
    from ..engine.system import SystemPlant

    if not isinstance(plant, SystemPlant):
        return registered_element(str(plant), output, inp, at)
    name = name or plant.name
    label = f"'plant: {name}, {output}, {inp}'"
    if output not in plant.outputs or inp not in plant.inputs:
        raise ValueError(f"--plant {label}: outputs {', '.join(plant.outputs)}; inputs {', '.join(plant.inputs)}")
    if plant.kind == "discrete":
        raise ValueError(f"--plant {label}: a discrete-time plant; tune pid takes continuous-time plants")
    at = dict(at or {})
    _check_at(at, plant, name)
    lin = linearize(plant, at=at)
    i, j = plant.outputs.index(output), plant.inputs.index(inp)
    p = _element(lin.A, lin.B, lin.C, lin.D, lin.src, lin.delay, lin.output_delay[i], i, j, label, clean=True)
    point = {
        "how": "linearised (central differences) at an equilibrium",
        "given": at,
        "states": dict(zip(plant.states, lin.x0.tolist())),
        "inputs": dict(zip(plant.inputs, lin.u0.tolist())),
        "outputs": dict(zip(plant.outputs, lin.y0.tolist())),
        "time_unit": plant.units.get("time", "s"),
    }
    return SisoPlant(p.num, p.den, p.delay, name=f"{name} {output}<-{inp}", point=point)


def _step_file(text: str, body: str) -> SisoPlant:
    """``step: FILE.csv[, u=STEP]``: a FOPDT fit of a recorded step response (columns
    ``time`` and ``y``; ``u`` the step size, default 1)."""
    import pandas as pd

    parts = [p.strip() for p in body.split(",")]
    path, u = parts[0], 1.0
    for p in parts[1:]:
        key, _, v = p.partition("=")
        if key.strip() != "u":
            raise ValueError(f"--plant {text!r}: step takes FILE.csv and optionally u=STEP")
        u = float(v)
    df = pd.read_csv(path)
    # headers may carry units, as `--save-trace` writes them ("y [deg]")
    from ..engine.result import split_header

    df.columns = [split_header(str(c))[0] for c in df.columns]
    if not {"time", "y"} <= set(df.columns):
        raise ValueError(f"--plant {text!r}: the file needs columns time and y (has {', '.join(df.columns)})")
    m = fit_fopdt(df["time"].to_numpy(float), df["y"].to_numpy(float), u_step=u)
    fit = m.plant()
    return SisoPlant(
        fit.num, fit.den, fit.delay, name=f"FOPDT fit of {path}: k={m.k:.4g}, T={m.T:.4g}, theta={m.theta:.4g}"
    )


def parse_plant(text: str, at: dict | None = None) -> SisoPlant:
    """A plant from text: ``"tf: 1/(s+1)^3"``, ``"tf: 12.8*exp(-1*s)/(16.7*s+1)"``
    (one ``exp(-theta*s)`` factor is the dead time), ``"fopdt: k=1, T=2, theta=0.5"``,
    ``"plant: birotor, alpha, u"`` (an element of a registered plant, a nonlinear one
    linearised around the operating point ``at``, e.g. ``{"alpha": 10.0}``: see
    :func:`registered_element`) or ``"step: FILE.csv, u=1"`` (a FOPDT fit of a recorded
    step response). ``at`` is for the ``plant:`` form only.

    The expression is evaluated with python-control's ``s`` and nothing else: only
    digits, ``s``, ``+ - * / ^ ( ) .`` and exponents are accepted."""
    import control

    if not isinstance(text, str) or ":" not in text:
        raise ValueError(f"--plant {text!r}: give 'tf: EXPR in s' or 'fopdt: k=..., T=..., theta=...'")
    kind, _, body = text.partition(":")
    kind = kind.strip().lower()
    body = body.strip()
    if at and kind != "plant":
        raise ValueError(f"--at {next(iter(at))}: an operating point is only for --plant 'plant: NAME, OUT, IN'")
    if kind == "fopdt":
        vals: dict[str, Any] = {}
        for part in body.split(","):
            key, eq, v = part.partition("=")
            if not eq:
                raise ValueError(f"--plant {text!r}: fopdt needs k=..., T=..., theta=... (optional T2=...)")
            vals[key.strip()] = float(v)
        unknown = set(vals) - {"k", "T", "theta", "T2"}
        if unknown or not {"k", "T", "theta"} <= set(vals):
            raise ValueError(f"--plant {text!r}: fopdt needs k, T, theta (optional T2); got {sorted(vals)}")
        try:
            return FOPDT(**vals).plant()
        except ValueError as exc:
            raise ValueError(f"--plant {text!r}: {exc}") from None
    if kind == "plant":
        if body.count(",") != 2:
            _bad_plant(text)
        name, out, inp = (v.strip() for v in body.split(","))
        return registered_element(name, out, inp, at=at)
    if kind == "step":
        return _step_file(text, body)
    if kind != "tf":
        raise ValueError(f"--plant {text!r}: kind {kind!r} not allowed (allowed: tf, fopdt, plant, step)")
    delays = _EXP.findall(body)
    if len(delays) > 1:
        raise ValueError(f"--plant {text!r}: at most one exp(-theta*s) factor")
    delay = float(delays[0]) if delays else 0.0
    expr = _EXP.sub("1", body)
    if not expr or not _ALLOWED.match(expr) or "**" in expr:
        raise ValueError(f"--plant {text!r}: only numbers, s, + - * / ^ ( ) and one exp(-theta*s) are allowed")
    s = control.tf("s")
    try:
        G = eval(expr.replace("^", "**"), {"__builtins__": {}}, {"s": s})  # noqa: S307 (checked characters only)
    except Exception as exc:
        raise ValueError(f"--plant {text!r}: cannot read the expression ({exc})") from None
    if not isinstance(G, control.TransferFunction):
        G = control.tf([float(G)], [1.0])
    G = control.minreal(G, verbose=False)
    num = np.squeeze(G.num[0][0]) if hasattr(G, "num") else G.num_array[0][0]
    den = np.squeeze(G.den[0][0]) if hasattr(G, "den") else G.den_array[0][0]
    try:
        return SisoPlant(tuple(np.atleast_1d(num).tolist()), tuple(np.atleast_1d(den).tolist()), delay, name=body)
    except ValueError as exc:
        raise ValueError(f"--plant {text!r}: {exc}") from None


# -- models from a plant ---------------------------------------------------------------


def _snap(r: np.ndarray) -> np.ndarray:
    """Real roots with each cluster (relative spread < 1e-4) replaced by its mean: a
    repeated root's copies scatter by ~eps^(1/n), their mean is accurate."""
    r = np.sort(np.asarray(r, dtype=float))
    out = r.copy()
    i = 0
    while i < r.size:
        j = i + 1
        while j < r.size and abs(r[j] - r[i]) <= 1e-4 * max(1.0, abs(r[i])):
            j += 1
        out[i:j] = r[i:j].mean()
        i = j
    return out


def half_rule(plant: SisoPlant, order: int = 1) -> FOPDT:
    """Skogestad's half rule (2003, Eqs. 8-9): the largest neglected time constant is
    split half to the smallest retained one and half to the dead time; the rest go to
    the dead time. Only for real stable poles and no zeros."""
    if plant.zeros().size:
        raise ValueError(f"{plant.name}: the half rule here takes no zeros")
    p = plant.poles()
    # a repeated real pole comes back from np.roots split by ~1e-5 into a complex pair
    if np.any(np.abs(p.imag) > 1e-4 * np.maximum(1, np.abs(p))) or np.any(p.real >= 0):
        raise ValueError(f"{plant.name}: the half rule needs real stable poles")
    taus = sorted((-1.0 / _snap(p.real)).tolist(), reverse=True)
    k = plant.gain
    if order not in (1, 2):
        raise ValueError(f"order={order!r}: allowed 1 or 2")
    taus = taus + [0.0] * (order + 1 - len(taus)) if len(taus) <= order else taus
    if order == 1:
        T = taus[0] + taus[1] / 2
        theta = plant.delay + taus[1] / 2 + sum(taus[2:])
        return FOPDT(k, T, theta, how="half rule (Skogestad 2003, Eq. 8)")
    T1, T2 = taus[0], taus[1] + (taus[2] / 2 if len(taus) > 2 else 0.0)
    theta = plant.delay + (taus[2] / 2 if len(taus) > 2 else 0.0) + sum(taus[3:])
    return FOPDT(k, T1, theta, T2=T2, how="half rule (Skogestad 2003, Eq. 9)")


def fit_fopdt(t, y, u_step: float = 1.0) -> FOPDT:
    """FOPDT least-squares fit of a measured step response ``y(t)`` to a step of size
    ``u_step`` at t = 0 (``y`` with its initial value removed). The final value is the mean
    of the last 5 % of the samples (at least 3); a response whose final value is 0 (no
    steady-state change) is refused. Start: the two-point method at 28.3 % and 63.2 % of the
    final value (Smith 1972); refined by ``scipy.optimize.least_squares`` on the exact model
    response."""
    from scipy.optimize import least_squares

    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float) - float(np.asarray(y, dtype=float)[0])
    if t.ndim != 1 or t.shape != y.shape or t.size < 10:
        raise ValueError(f"step response: need matching 1-D t and y with >= 10 samples (got {t.shape}, {y.shape})")
    if u_step == 0 or not math.isfinite(u_step):
        raise ValueError(f"u_step={u_step!r}: must be a finite nonzero step size")
    tail = max(3, t.size // 20)
    yf = float(np.mean(y[-tail:]))
    if abs(yf) < 1e-12:
        raise ValueError("step response: no steady-state change (final value 0)")
    z = y / yf

    def cross(level):
        i = int(np.argmax(z >= level))
        if z[i] < level:
            raise ValueError(f"step response: never reaches {level:.1%} of its final value")
        if i == 0:
            return t[0]
        return t[i - 1] + (level - z[i - 1]) * (t[i] - t[i - 1]) / (z[i] - z[i - 1])

    t1, t2 = cross(0.632), cross(0.283)
    T0 = max(1.5 * (t1 - t2), 1e-6 * (t[-1] - t[0]) + 1e-12)
    th0 = max(t1 - T0, 0.0)

    def model(x):
        k, T, th = x
        return np.where(t > th, k * (1 - np.exp(-(t - th) / T)), 0.0)

    span = t[-1] - t[0]
    sol = least_squares(
        lambda x: model(x) - y,
        x0=[yf, T0, th0],
        bounds=([-np.inf, 1e-9 * span, 0.0], [np.inf, 100 * span, span]),
        x_scale=[abs(yf), max(T0, 1e-3 * span), max(th0, 1e-3 * span)],
    )
    k, T, th = sol.x
    return FOPDT(k / u_step, float(T), float(th), how="least-squares step fit (two-point start)")


#: the FOPDT rules' model must follow the plant's step response within this rms error
#: (a fraction of the final value); beyond it the rules' premise does not hold
FIT_RMS_MAX = 0.10
#: a dominant complex pole pair damped less than this oscillates (overshoot > 16 %)
ZETA_MIN = 0.5
_ALTERNATIVES = "use pidtune (e.g. --form PID --phase-margin 45 --ti-ratio 10) or zn-ultimate"


def fopdt_of(plant: SisoPlant) -> FOPDT:
    """A FOPDT model of ``plant``: itself if it is one, the half rule where it applies,
    else a least-squares fit of the exact step response.

    Raises ValueError when the plant's step response is not FOPDT-like, so that no rule
    is applied to a model that misrepresents it: an unstable plant, a dominant (slowest)
    complex pole pair damped less than :data:`ZETA_MIN` (a lightly damped oscillator such
    as the linearised birotor), or a fit missing the step response by more than
    :data:`FIT_RMS_MAX` rms of its final value."""
    if len(plant.den) == 2 and len(plant.num) == 1:
        return FOPDT(plant.gain, plant.den[0] / plant.den[1], plant.delay, how="exact (first order)")
    try:
        return half_rule(plant, 1)
    except ValueError:
        pass
    p = plant.poles()
    if np.any(p.real >= 0):
        raise ValueError(f"{plant.name}: not stable, no step-response model ({_ALTERNATIVES})")
    dom = p[np.argmin(np.abs(p.real))]
    zeta = -dom.real / abs(dom)
    if zeta < ZETA_MIN:
        raise ValueError(
            f"{plant.name}: its slowest poles {dom.real:.4g} +- {abs(dom.imag):.4g}j are damped by zeta = {zeta:.3g} "
            f"< {ZETA_MIN:g}: the step response oscillates, no FOPDT model (the step-response rules zn, "
            "cohen-coon, imc, simc and amigo do not apply; zn-ultimate's P loop only sees the resonance); use "
            "pidtune (e.g. --form PID --phase-margin 45 --ti-ratio 10)"
        )
    slow = 1.0 / np.min(np.abs(p.real))
    t = np.linspace(0, plant.delay + 12 * slow, 3000)
    y = plant.step(t)
    m = fit_fopdt(t, y)
    err = float(np.sqrt(np.mean((m.plant().step(t) - y) ** 2)) / abs(y[-1]))
    if err > FIT_RMS_MAX:
        raise ValueError(
            f"{plant.name}: the least-squares FOPDT fit misses its step response by {err:.1%} rms of the final "
            f"value (> {FIT_RMS_MAX:.0%}): the step-response rules do not apply; {_ALTERNATIVES}"
        )
    return FOPDT(m.k, m.T, m.theta, how=f"least-squares step fit (two-point start), rms error {err:.2%}")


def _band(plant: SisoPlant, lo: float, hi: float, per_decade: float, n_min: int) -> np.ndarray:
    """A log grid from ``lo`` times the slowest corner frequency (poles, zeros, 1/delay) to
    ``hi`` times the fastest and at least ``hi`` times the slowest, ``per_decade`` points a
    decade (at least ``n_min``): a plant with widely spread poles (a motor's electrical
    and mechanical ones) keeps its fast part in view."""
    corners = [abs(r) for r in np.concatenate([plant.poles(), plant.zeros()]) if abs(r) > 0]
    if plant.delay > 0:
        corners.append(1.0 / plant.delay)
    slow, fast = (min(corners), max(corners)) if corners else (1e3, 1e3)
    slow = min(slow, 1e3)
    a, b = math.log10(lo * slow), math.log10(hi * max(fast, slow))
    return np.logspace(a, b, max(n_min, int(per_decade * (b - a))))


def ultimate(plant: SisoPlant, w_max: float | None = None) -> tuple[float, float, float]:
    """``(Ku, Pu, w180)``: the gain and period of sustained oscillation under P control,
    from the first exact phase crossover of ``-180 deg`` (the sign of ``P(0)`` taken as
    the loop's sign)."""
    from scipy.optimize import brentq

    sign = 1.0 if plant.den[-1] == 0 or plant.gain > 0 else -1.0
    w = _band(plant, 1e-4, 1e4, 2500, 20000)
    if w_max is not None:
        w = np.logspace(math.log10(w[0]), math.log10(w_max), 20000)
    ph = np.unwrap(np.angle(sign * plant.freq(w)))
    ph -= 2 * np.pi * np.round(ph[0] / (2 * np.pi))  # start in (-pi, pi]
    i = np.flatnonzero((ph[:-1] > -np.pi) & (ph[1:] <= -np.pi))
    if i.size == 0:
        raise ValueError(f"{plant.name}: the phase never reaches -180 deg (no ultimate gain)")
    k = int(i[0])

    def f(x):
        p = np.unwrap(np.angle(sign * plant.freq(np.array([w[k], x]))))
        p = ph[k] + (p[1] - p[0])
        return p + np.pi

    w180 = brentq(f, w[k], w[k + 1], xtol=1e-14)
    Ku = sign / abs(plant.freq(w180))
    return float(Ku), float(2 * np.pi / w180), float(w180)


# -- rules -----------------------------------------------------------------------------


def _form(form: str, rule: str) -> str:
    f = form.upper()
    if f not in FORMS:
        raise ValueError(f"form={form!r}: allowed {', '.join(FORMS)}")
    if f == "P" and rule not in P_RULES:
        raise ValueError(f"form='P' with rule {rule!r}: only {', '.join(P_RULES)} give a P controller")
    return f


def _need_delay(m: FOPDT, rule: str):
    if m.theta <= 0:
        raise ValueError(f"rule {rule!r}: the FOPDT model has theta = 0 (the rule divides by the dead time)")


def zn_step(m: FOPDT, form: str = "PID") -> PIDGains:
    _need_delay(m, "zn")
    a = m.k * m.theta / m.T
    kp, Ti, Td = {
        "P": (1 / a, math.inf, 0.0),
        "PI": (0.9 / a, 3 * m.theta, 0.0),
        "PID": (1.2 / a, 2 * m.theta, m.theta / 2),
    }[form]
    return _from_ti_td(kp, Ti, Td, "zn", form, _model(m))


def zn_ultimate(Ku: float, Pu: float, form: str = "PID") -> PIDGains:
    kp, Ti, Td = {"P": (0.5 * Ku, math.inf, 0.0), "PI": (0.45 * Ku, Pu / 1.2, 0.0), "PID": (0.6 * Ku, Pu / 2, Pu / 8)}[
        form
    ]
    return _from_ti_td(kp, Ti, Td, "zn-ultimate", form, {"Ku": Ku, "Pu": Pu})


def cohen_coon(m: FOPDT, form: str = "PID") -> PIDGains:
    _need_delay(m, "cohen-coon")
    r = m.theta / m.T
    a = m.T / (m.k * m.theta)
    if form == "P":
        return _from_ti_td(a * (1 + r / 3), math.inf, 0.0, "cohen-coon", form, _model(m))
    if form == "PI":
        return _from_ti_td(
            a * (0.9 + r / 12), m.theta * (30 + 3 * r) / (9 + 20 * r), 0.0, "cohen-coon", form, _model(m)
        )
    return _from_ti_td(
        a * (4 / 3 + r / 4),
        m.theta * (32 + 6 * r) / (13 + 8 * r),
        4 * m.theta / (11 + 2 * r),
        "cohen-coon",
        form,
        _model(m),
    )


def imc(m: FOPDT, form: str = "PI", lam: float | None = None) -> PIDGains:
    """IMC / lambda tuning; ``lam`` (closed-loop time constant) defaults to ``max(theta, 0.1 T)``."""
    lam = max(m.theta, 0.1 * m.T) if lam is None else lam
    if not (math.isfinite(lam) and lam > 0):
        raise ValueError(f"lambda={lam!r}: must be > 0")
    if form == "PI":
        return _from_ti_td(m.T / (m.k * (lam + m.theta)), m.T, 0.0, "imc", form, {**_model(m), "lambda": lam})
    kp = (m.T + m.theta / 2) / (m.k * (lam + m.theta / 2))
    return _from_ti_td(
        kp, m.T + m.theta / 2, m.T * m.theta / (2 * m.T + m.theta), "imc", form, {**_model(m), "lambda": lam}
    )


def simc(m: FOPDT, form: str = "PI", tau_c: float | None = None) -> PIDGains:
    """SIMC; ``tau_c`` defaults to ``theta`` (Skogestad's "tight control" choice), and to
    ``0.1 T`` when the model has no dead time. PID needs a SOPDT model (``T2 > 0``)."""
    tau_c = (m.theta if m.theta > 0 else 0.1 * m.T) if tau_c is None else tau_c
    if not (math.isfinite(tau_c) and tau_c > 0):
        raise ValueError(f"tau_c={tau_c!r}: must be > 0")
    kc = m.T / (m.k * (tau_c + m.theta))
    ti = min(m.T, 4 * (tau_c + m.theta))
    model = {**_model(m), "tau_c": tau_c}
    if form == "PI":
        return _from_ti_td(kc, ti, 0.0, "simc", form, model)
    if m.T2 <= 0:
        raise ValueError("rule 'simc' form PID: needs a second-order model (T2 > 0)")
    # series form kc (1 + 1/(ti s)) (td s + 1) -> parallel (Skogestad 2003, Eq. 32)
    td = m.T2
    return _from_ti_td(
        kc * (1 + td / ti), ti + td, ti * td / (ti + td), "simc", form, {**model, "series": [kc, ti, td]}
    )


def amigo(m: FOPDT, form: str = "PI") -> PIDGains:
    _need_delay(m, "amigo")
    k, T, L = m.k, m.T, m.theta
    if form == "PI":
        kp = 0.15 / k + (0.35 - L * T / (L + T) ** 2) * T / (k * L)
        Ti = 0.35 * L + 13 * L * T**2 / (T**2 + 12 * L * T + 7 * L**2)
        return _from_ti_td(kp, Ti, 0.0, "amigo", form, _model(m))
    kp = (0.2 + 0.45 * T / L) / k
    Ti = (0.4 * L + 0.8 * T) / (L + 0.1 * T) * L
    Td = 0.5 * L * T / (0.3 * L + T)
    return _from_ti_td(kp, Ti, Td, "amigo", form, _model(m))


def _model(m: FOPDT) -> dict:
    out = {"k": m.k, "T": m.T, "theta": m.theta, "how": m.how}
    if m.T2:
        out["T2"] = m.T2
    return out


# -- loop shaping ----------------------------------------------------------------------


def _pade_loop(plant: SisoPlant, g: PIDGains, order: int = 12):
    import control

    P = plant.tf
    if plant.delay > 0:
        P = P * control.tf(*control.pade(plant.delay, order))
    return control.feedback(P * g.tf(), 1)


def closed_loop_stable(plant: SisoPlant, g: PIDGains) -> bool:
    """Closed-loop stability (the delay by a Pade approximation of order 12: the check
    only; the margins use the exact response)."""
    T = _pade_loop(plant, g)
    return bool(np.all(np.real(T.poles()) < 0))


def pidtune(
    plant: SisoPlant, form: str = "PI", phase_margin: float = 60.0, ti_ratio: float = 3.0, n_grid: int = 400
) -> PIDGains:
    """The largest gain crossover ``wc`` at which the controller puts ``|L(j wc)| = 1`` and
    ``arg L(j wc) = -180 + phase_margin`` and the closed loop is stable with an exact phase
    margin within 1 deg of the target (PI; PID with ``Ti = 4 Td``).

    The controller's phase at ``wc`` is what the plant leaves: PI needs it in (-90, 0) deg,
    PID in (-90, 90) deg; that fixes ``Ti`` (and ``Td``), and ``|L| = 1`` fixes ``kp``.
    Without a further rule the largest crossover is a P (or D) controller with a vanishing
    integral; ``ti_ratio`` keeps the integral corner ``1/Ti`` at or above ``wc/ti_ratio``
    (default 3: a PI lags at least 18 deg at crossover). MATLAB's own balance is not
    published; its documented example ``pidtune(tf(1,[1 3 3 1]),'PI')`` gives
    ``Kp = 1.14, Ki = 0.454`` at ``wc = 0.52`` (``wc Ti = 1.3``).

    The candidates run down a log grid from 100 times the plant's fastest corner frequency
    (poles, zeros, 1/dead time) to 1e-3 times its slowest, ``n_grid / 5`` points a decade
    (at least ``n_grid``): a plant whose phase never falls far enough (relative degree one,
    no dead time) gets its crossover at the top of that grid."""
    if form not in ("PI", "PID"):
        raise ValueError(f"form={form!r}: pidtune gives PI or PID")
    if not (0 < phase_margin < 90):
        raise ValueError(f"phase_margin={phase_margin!r}: must be in (0, 90) deg")
    if not (math.isfinite(ti_ratio) and ti_ratio > 0):
        raise ValueError(f"ti_ratio={ti_ratio!r}: must be > 0")
    sign = 1.0 if plant.den[-1] == 0 or plant.gain > 0 else -1.0
    ws = _band(plant, 1e-3, 1e2, n_grid / 5, n_grid)[::-1]
    pm = math.radians(phase_margin)
    for wc in ws:
        Pj = sign * plant.freq(wc)
        ph_p = np.angle(Pj)  # in (-pi, pi]
        phi = -np.pi + pm - ph_p
        phi = (phi + np.pi) % (2 * np.pi) - np.pi
        if form == "PI":
            if not (-np.pi / 2 < phi < -1e-6):
                continue
            Ti = 1.0 / (wc * math.tan(-phi))
            Td = 0.0
        else:
            if not (-np.pi / 2 < phi < np.pi / 2):
                continue
            tp = math.tan(phi)
            Ti = 2 * (tp + math.sqrt(tp * tp + 1)) / wc
            Td = Ti / 4
        if wc * Ti > ti_ratio:
            continue
        Cn = 1 + 1 / (1j * wc * Ti) + 1j * wc * Td
        kp = sign / abs(Pj * Cn)
        g = _from_ti_td(kp, Ti, Td, "pidtune", form, {"wc": float(wc), "target_pm_deg": phase_margin})
        if not closed_loop_stable(plant, g):
            continue
        mg = margins(plant, g)
        if mg["pm_deg"] is not None and abs(mg["pm_deg"] - phase_margin) < 1.0 and abs(mg["wcp"] - wc) < 1e-3 * wc:
            return g
    raise ValueError(
        f"{plant.name}: pidtune found no stabilising {form} with phase margin {phase_margin:g} deg and ti_ratio "
        f"{ti_ratio:g} (try --form PID, a larger --ti-ratio or a smaller --phase-margin)"
    )


# -- margins ---------------------------------------------------------------------------


def loop_frd(plant: SisoPlant, g: PIDGains, w=None):
    """The loop ``L = P C`` as a python-control FRD (exact delay) on ``w``, by default a log
    grid from 1e-4 times the plant's slowest corner frequency to 1e3 times its fastest,
    3000/7 points a decade (at least 3000)."""
    import control

    if w is None:
        w = _band(plant, 1e-4, 1e3, 3000 / 7, 3000)
    return control.frd(plant.freq(w) * g.freq(w), w)


def margins(plant: SisoPlant, g: PIDGains) -> dict:
    """Gain margin (ratio and dB), phase margin (deg), their frequencies and the peak
    sensitivity ``Ms = max |1/(1 + L)|``: python-control's ``stability_margins`` on the
    exact loop (the transfer function itself when there is no dead time)."""
    import control

    L = loop_frd(plant, g)
    resp = plant.freq(L.omega) * g.freq(L.omega)
    if plant.delay == 0:
        gm, pm, _, wcg, wcp, _ = control.stability_margins(plant.tf * g.tf())
    else:
        gm, pm, _, wcg, wcp, _ = control.stability_margins(L)
    ms = float(np.max(np.abs(1 / (1 + resp))))

    def clean(v):
        v = float(v)
        return None if not math.isfinite(v) else v

    gm = clean(gm)
    return {
        "gm": gm,
        "gm_db": None if gm is None or gm <= 0 else 20 * math.log10(gm),
        "pm_deg": clean(pm),
        "wcg": clean(wcg),
        "wcp": clean(wcp),
        "ms": ms,
        "stable": closed_loop_stable(plant, g),
    }


def tune(plant: SisoPlant, rule: str, form: str | None = None, **opts) -> PIDGains:
    """The gains of ``rule`` (one of :data:`RULES`) for ``plant``; ``form`` defaults to
    PI for imc, simc, amigo and pidtune and to PID for the Ziegler-Nichols and
    Cohen-Coon rules. ``opts``: ``lam`` (imc), ``tau_c`` (simc), ``phase_margin`` (pidtune)."""
    if rule not in RULES:
        raise ValueError(f"rule={rule!r}: allowed {', '.join(RULES)}")
    form = _form(form or ("PID" if rule in P_RULES else "PI"), rule)
    allowed = {"imc": {"lam"}, "simc": {"tau_c"}, "pidtune": {"phase_margin", "ti_ratio"}}.get(rule, set())
    extra = {k for k, v in opts.items() if v is not None} - allowed
    if extra:
        raise ValueError(f"option {sorted(extra)[0]!r}: not used by rule {rule!r}")
    opts = {k: v for k, v in opts.items() if v is not None}
    if rule == "zn-ultimate":
        Ku, Pu, _ = ultimate(plant)
        return zn_ultimate(Ku, Pu, form)
    if rule == "pidtune":
        return pidtune(plant, form, **opts)
    if rule == "simc" and form == "PID":
        try:
            m = half_rule(plant, 2)
        except ValueError:
            m = fopdt_of(plant)
        if m.T2 <= 0:
            raise ValueError(f"{plant.name}: SIMC PID needs a second-order half-rule model (real poles, no zeros)")
    else:
        m = fopdt_of(plant)
    fn = {"zn": zn_step, "cohen-coon": cohen_coon, "imc": imc, "simc": simc, "amigo": amigo}[rule]
    return fn(m, form, **opts)
