"""Linearisation of any plant and controller of the general engine around an operating point
(on the engine's records; :mod:`looplab.analysis.linearize` adds registered plants by name).

* :func:`operating_point`: an equilibrium ``(x0, u0)`` with the outputs (or inputs) at
  given values (``scipy.optimize.least_squares`` on the plant's own kernels);
* :func:`linearize_plant`: ``dx = A dx + B duc``, ``dy = C dx + D duc`` on the plant's input
  *channels* (central differences of the kernels), with each channel's dead time kept as
  the exact factor ``exp(-s d)`` of :meth:`LinearPlant.frequency_response` (no Padé);
* :meth:`LinearPlant.discretize`: the exact sampled plant under a zero-order hold at the
  controller's period, fractional dead times included (modified z-transform, as state
  space), a python-control ``StateSpace``;
* :func:`linearize_controller`: the controller's step as a discrete ``StateSpace`` from the
  measurements to the commands (its rate estimate ``(y_k - y_{k-1}) / Ts`` made a state).

Finite differences rather than symbolic derivatives: the kernels are plain numeric code,
and the same functions serve every plant (the tests check them against python-control's
transfer functions of LTI plants and the analytic derivative of the birotor's curve).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, TypeAlias

import numpy as np
from numpy.typing import ArrayLike

from ..core.arrays import F64
from .frame import F_R, F_V, F_Y, N_FRAME
from .system import SystemController, SystemPlant

if TYPE_CHECKING:
    import control  # python-control has no type stubs: its systems are Any to mypy

#: disturbance values as :func:`disturbance_values` takes them: by name, in order, or None (zeros)
W0: TypeAlias = "dict[str, float] | ArrayLike | None"


def disturbance_values(plant: SystemPlant, w0: W0 = None) -> F64:
    """The plant's disturbance inputs at their operating values, as the kernel takes them.

    ``w0``: None (all zero), a dict by disturbance name (names not given are zero) or a
    sequence with one value per disturbance in ``plant.disturbances`` order. A plant without
    disturbances gets the kernel's one-element placeholder. Raises ValueError naming an
    unknown name, a wrong length or a value that is not finite."""
    names = tuple(plant.disturbances)
    w = np.zeros(max(1, len(names)))
    if w0 is None:
        return w
    if isinstance(w0, dict):
        for k, v in w0.items():
            if k not in names:
                raise ValueError(
                    f"w0 {k!r}: not a disturbance input of {plant.name} (disturbances: {', '.join(names) or 'none'})"
                )
            w[names.index(k)] = float(v)
    else:
        arr = np.asarray(w0, dtype=float).ravel()
        if arr.size != len(names):
            raise ValueError(
                f"w0: {arr.size} value(s) for the {len(names)} disturbance input(s) of {plant.name} "
                f"({', '.join(names) or 'none'})"
            )
        w[: arr.size] = arr
    if not np.all(np.isfinite(w)):
        raise ValueError(f"w0={w0!r}: disturbance values must be finite")
    return w


def _f(plant: SystemPlant, x: ArrayLike, uc: ArrayLike, w: ArrayLike | None = None) -> F64:
    """The plant's derivative (continuous) or next state (discrete) at ``x``, channel commands
    ``uc`` and disturbance values ``w`` (the kernel's vector; None: zeros)."""
    dx = np.zeros(plant.nx)
    w = np.zeros(max(1, len(plant.disturbances))) if w is None else np.asarray(w, float)
    plant.deriv(np.asarray(x, float), _with_rates(plant, uc), w, plant.params, dx)
    return dx


def _g(plant: SystemPlant, x: ArrayLike, uc: ArrayLike) -> F64:
    y = np.zeros(len(plant.outputs))
    plant.output(np.asarray(x, float), _with_rates(plant, uc), plant.params, y)
    return y


def _with_rates(plant: SystemPlant, uc: ArrayLike) -> np.ndarray:
    """The kernels' ``uc``: the channels, then (``input_rates``) their rates, 0 at an
    operating point."""
    uc = np.asarray(uc, float)
    return np.concatenate([uc, np.zeros(len(uc))]) if plant.input_rates else uc


def _channels(plant: SystemPlant, u: Sequence[float] | np.ndarray) -> F64:
    return np.array([u[j] for j, _ in plant.channels], dtype=float)


def _jac(fun: Callable[[F64], ArrayLike], z: ArrayLike, h_rel: float = 1e-6) -> F64:
    """Central-difference Jacobian of ``fun`` at ``z``."""
    z = np.asarray(z, dtype=float)
    f0 = np.asarray(fun(z))
    J = np.zeros((f0.size, z.size))
    for i in range(z.size):
        h = h_rel * max(1.0, abs(z[i]))
        zp, zm = z.copy(), z.copy()
        zp[i] += h
        zm[i] -= h
        J[:, i] = (np.asarray(fun(zp)) - np.asarray(fun(zm))) / (2 * h)
    return J


def prune(A: np.ndarray, B: np.ndarray, C: np.ndarray, tol: float = 0.0, discrete: bool = False) -> np.ndarray:
    """Indices of the states to keep: a state whose deviation never moves (its row of A and B
    zero; discrete: A's row the unit row, B's zero) or that nothing reads (its column of A,
    besides itself, and of C zero) is dropped, repeatedly. Exact for the input-output map (a
    structural minimal realisation; python-control's ``minreal`` needs slycot)."""
    keep = list(range(A.shape[0]))
    changed = True
    while changed:
        changed = False
        for i in list(keep):
            others = [k for k in keep if k != i]
            row = A[i, others]
            own = A[i, i] - (1.0 if discrete else 0.0)
            still = np.all(np.abs(row) <= tol) and abs(own) <= tol and np.all(np.abs(B[i]) <= tol)
            unread = np.all(np.abs(A[others, i]) <= tol) and np.all(np.abs(C[:, i]) <= tol)
            if still or unread:
                keep.remove(i)
                changed = True
    return np.array(keep, dtype=int)


def operating_point(
    plant: SystemPlant,
    at: dict[str, float] | None = None,
    x_guess: ArrayLike | None = None,
    u_guess: ArrayLike | None = None,
    w0: W0 = None,
) -> tuple[F64, F64]:
    """An equilibrium ``(x0, u0)`` of ``plant`` with the named outputs and inputs at the
    values of ``at`` (``{"alpha": 10.0}``, ``{"R": 0.1}``); names not given are free.

    ``w0``: the disturbance inputs held at these values (by name or in order, see
    :func:`disturbance_values`; default zeros), for a plant whose equilibrium needs them
    (an influent, a load). A continuous plant's equilibrium has ``dx = 0``, a discrete
    plant's ``x+ = x``. Raises ValueError naming the point when no equilibrium is found there
    (residual > 1e-8)."""
    from scipy.optimize import least_squares

    w = disturbance_values(plant, w0)

    at = dict(at or {})
    for k in at:
        if k not in plant.outputs and k not in plant.inputs:
            raise ValueError(
                f"--at {k}: not an output or input of {plant.name} (outputs: {', '.join(plant.outputs)}; "
                f"inputs: {', '.join(plant.inputs)})"
            )
    nx, nu = plant.nx, len(plant.inputs)
    x0 = np.array(plant.x0 if x_guess is None else x_guess, dtype=float)
    u0 = np.zeros(nu) if u_guess is None else np.array(u_guess, dtype=float)
    for j, n in enumerate(plant.inputs):
        if n in at:
            u0[j] = float(at[n])
    free_u = [j for j, n in enumerate(plant.inputs) if n not in at]
    ys = [(i, float(at[n])) for i, n in enumerate(plant.outputs) if n in at]
    discrete = plant.kind == "discrete"

    def unpack(z: F64) -> tuple[F64, F64]:
        x = z[:nx]
        u = u0.copy()
        u[free_u] = z[nx:]
        return x, u

    def res(z: F64) -> F64:
        x, u = unpack(z)
        uc = _channels(plant, u)
        dx = _f(plant, x, uc, w)
        r = list(dx - x if discrete else dx)
        y = _g(plant, x, uc)
        r += [y[i] - v for i, v in ys]
        return np.array(r)

    z0 = np.concatenate([x0, u0[free_u]])

    def solve(**scaling: Any) -> tuple[Any, bool]:  # (scipy's OptimizeResult, found)
        sol = least_squares(res, z0, xtol=1e-14, ftol=1e-14, gtol=1e-14, max_nfev=2000, **scaling)
        scale = max(1.0, float(np.max(np.abs(sol.x))))
        return sol, np.max(np.abs(res(sol.x)), initial=0.0) <= 1e-8 * scale

    sol, found = solve()
    if not found:
        # states of very different sizes (BSM1: g/m3 from 0.01 to 1e4) stall the unscaled
        # solve; scaling by the Jacobian's columns reaches them (tried second, so that the
        # points found unscaled, and the free inputs they pick, stay as they were)
        sol, found = solve(x_scale="jac")
    x, u = unpack(sol.x)
    if not found:
        where = ", ".join(f"{k}={v:g}" for k, v in at.items()) or "the plant's initial state"
        if w0 is not None:
            where += " with disturbances " + ", ".join(f"{n}={v:g}" for n, v in zip(plant.disturbances, w))
        raise ValueError(f"--at {where}: no equilibrium of {plant.name} found there (is it reachable?)")
    lo, hi = np.array(plant.u_min), np.array(plant.u_max)
    if np.any(u < lo - 1e-12) or np.any(u > hi + 1e-12):
        raise ValueError(
            f"--at: the equilibrium needs inputs {u.tolist()} beyond the limits {lo.tolist()}..{hi.tolist()}"
        )
    return x, u


@dataclass(frozen=True)
class LinearPlant:
    """A plant linearised on its input channels, the dead times kept exact.

    ``dx' = A dx + B duc``, ``dy = C dx + D duc`` (a discrete plant: ``dx+``); channel
    ``c`` is command input ``src[c]`` delayed by ``delay[c]``; output ``i`` is delayed by
    ``output_delay[i]``. Units: the plant's (time in its time unit).
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    src: tuple[int, ...]
    delay: tuple[float, ...]
    output_delay: tuple[float, ...]
    x0: np.ndarray
    u0: np.ndarray
    y0: np.ndarray
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    states: tuple[str, ...]
    dt: float = 0.0  # 0: continuous; else the discrete plant's sample time
    w0: np.ndarray | None = None  # the disturbance inputs' operating values (None: zeros)

    def _selector(self) -> np.ndarray:
        """``S`` (channels x inputs): channel ``c`` carries input ``src[c]``."""
        S = np.zeros((len(self.src), len(self.inputs)))
        for c, j in enumerate(self.src):
            S[c, j] = 1.0
        return S

    def _named(self, sys: control.StateSpace, name: str) -> control.StateSpace:
        import control

        return control.ss(
            sys.A, sys.B, sys.C, sys.D, sys.dt, inputs=list(self.inputs), outputs=list(self.outputs), name=name
        )

    @property
    def ss(self) -> control.StateSpace:
        """The plant with its dead times dropped, as a python-control ``StateSpace`` of the
        plant's shape and signal names (inputs, outputs; the states named as the plant's).
        For the dead times: :meth:`frd` (exact) or :meth:`pade` (rational, named as such)."""
        import control

        return control.ss(
            self.A,
            self.B @ self._selector(),
            self.C,
            self.D @ self._selector(),
            self.dt if self.dt else 0,
            inputs=list(self.inputs),
            outputs=list(self.outputs),
            states=list(self.states) if len(self.states) == self.A.shape[0] else None,
            name="plant, dead times dropped",
        )

    def frd(self, w: ArrayLike | None = None) -> control.FrequencyResponseData:
        """The plant's frequency response with its dead times exact, as a python-control
        ``FrequencyResponseData`` with the plant's signal names (``w`` in rad per time unit;
        default 500 points over four decades around the plant's poles and dead times), which
        python-control's ``bode_plot``, ``stability_margins`` and ``feedback`` accept."""
        import control

        w = self._grid() if w is None else np.asarray(w, dtype=float)
        return control.frd(
            np.moveaxis(self.frequency_response(w), 0, -1),
            w,
            inputs=list(self.inputs),
            outputs=list(self.outputs),
            name="plant, exact dead times",
        )

    def _grid(self) -> np.ndarray:
        scales = [abs(p) for p in np.linalg.eigvals(self.A) if abs(p) > 0] if self.A.size and not self.dt else []
        scales += [1.0 / d for d in (*self.delay, *self.output_delay) if d > 0]
        lo, hi = (min(scales), max(scales)) if scales else (1.0, 1.0)
        top = math.pi / self.dt if self.dt else 100.0 * hi
        return np.logspace(math.log10(lo / 100.0), math.log10(top), 500)

    def pade(self, order: int = 5) -> control.StateSpace:
        """The plant with each dead time replaced by its Padé approximant of ``order``
        (python-control's ``pade``): a continuous ``StateSpace`` with the plant's signal names.
        An approximation, named as such; :meth:`frd` keeps the dead times exact."""
        import control

        if self.dt:
            raise ValueError("pade: the plant is discrete; its dead times are whole samples already (channel_ss)")
        if not (isinstance(order, int) and order >= 1):
            raise ValueError(f"order={order!r}: a whole number >= 1")

        def delays(ds: Sequence[float]) -> control.StateSpace:
            blocks = []
            for d in ds:
                if d > 0:
                    num, den = control.pade(float(d), order)
                    blocks.append(control.ss(control.tf(num, den)))
                else:
                    blocks.append(control.ss([], [], [], [[1.0]]))
            return control.append(*blocks)

        sel = control.ss([], [], [], self._selector())
        sys = control.series(sel, delays(self.delay), self.channel_ss(), delays(self.output_delay))
        return self._named(sys, f"plant, dead times as Pade order {order}")

    def channel_ss(self) -> control.StateSpace:
        """The delay-free part, channels to outputs, as a python-control ``StateSpace``."""
        import control

        return control.ss(self.A, self.B, self.C, self.D, self.dt if self.dt else 0)

    def frequency_response(self, w: ArrayLike) -> np.ndarray:
        """``G(jw)`` (len(w), ny, nu), each channel's dead time and each output's as the exact
        factor ``exp(-j w d)``; ``w`` in rad per time unit."""
        w = np.atleast_1d(np.asarray(w, dtype=float))
        nx, nc = self.B.shape
        ny, nu = len(self.outputs), len(self.inputs)
        out = np.zeros((len(w), ny, nu), dtype=complex)
        eye = np.eye(nx)
        for k, wk in enumerate(w):
            s = complex(math.cos(wk * self.dt), math.sin(wk * self.dt)) if self.dt else 1j * wk
            Gc = self.C @ np.linalg.solve(s * eye - self.A, self.B) + self.D if nx else self.D.astype(complex)
            Gc = Gc * np.exp(-1j * wk * np.asarray(self.delay))[None, :]
            S = np.zeros((nc, nu))
            for c, j in enumerate(self.src):
                S[c, j] = 1.0
            out[k] = np.exp(-1j * wk * np.asarray(self.output_delay))[:, None] * (Gc @ S)
        return out

    def discretize(self, Ts: float) -> control.StateSpace:
        """The exact sampled plant from the held commands ``u_k`` to ``y_k = y(k Ts)``: a
        discrete python-control ``StateSpace`` (states: the plant's, then the commands held
        in the dead times, then the output delays). Dead times need not be whole periods."""
        import control
        from scipy.linalg import expm

        if self.dt:
            q = Ts / self.dt
            if abs(q - round(q)) > 1e-9:
                raise ValueError(f"Ts={Ts!r}: not a whole multiple of the plant's sample time {self.dt!r}")
            raise ValueError("discretize: the plant is discrete already; use channel_ss()")
        nx, nc = self.B.shape
        ny, nu = len(self.outputs), len(self.inputs)

        def blocks(tau: float) -> tuple[F64, F64]:
            # Phi(tau) = e^{A tau}, Gam(tau) = int_0^tau e^{A s} ds B  (one matrix exponential)
            M = np.zeros((nx + nc, nx + nc))
            M[:nx, :nx] = self.A
            M[:nx, nx:] = self.B
            E = expm(M * tau)
            return E[:nx, :nx], E[:nx, nx:]

        Phi, _ = blocks(Ts)
        # channel c with delay d = m Ts + f: u_{k-m-1} over [0, f), u_{k-m} over [f, Ts)
        m = [int(math.floor(d / Ts + 1e-9)) for d in self.delay]
        f = [d - mi * Ts if d - mi * Ts > 1e-12 * Ts else 0.0 for d, mi in zip(self.delay, m)]
        depth = [0] * nu  # past commands kept per input
        for c, j in enumerate(self.src):
            depth[j] = max(depth[j], m[c] + (1 if f[c] > 0 else 0))
        # state: x, then per input j its past commands u_{k-1} .. u_{k-depth[j]}
        off, pos = nx, {}
        for j in range(nu):
            pos[j] = off
            off += depth[j]
        nz = off
        Ad = np.zeros((nz, nz))
        Bd = np.zeros((nz, nu))
        Ad[:nx, :nx] = Phi

        def add_input(row_block: slice, j: int, lag: int, mat: F64) -> None:
            """Add ``mat`` times u_{k-lag} of input j into the rows ``row_block``."""
            if lag == 0:
                Bd[row_block, j] += mat
            else:
                Ad[row_block, pos[j] + lag - 1] += mat

        rows = slice(0, nx)
        for c, j in enumerate(self.src):
            if f[c] > 0:
                Phi_b, Gam_b = blocks(Ts - f[c])
                _, Gam_f = blocks(f[c])
                add_input(rows, j, m[c] + 1, Phi_b @ Gam_f[:, c])
                add_input(rows, j, m[c], Gam_b[:, c])
            else:
                _, Gam = blocks(Ts)
                add_input(rows, j, m[c], Gam[:, c])
        for j in range(nu):
            for i in range(depth[j]):
                r = pos[j] + i
                if i == 0:
                    Bd[r, j] = 1.0
                else:
                    Ad[r, r - 1] = 1.0
        Cd = np.zeros((ny, nz))
        Dd = np.zeros((ny, nu))
        Cd[:, :nx] = self.C
        for c, j in enumerate(self.src):  # the channel's value at t = k Ts
            lag = m[c] + (1 if f[c] > 0 else 0)
            if lag == 0:
                Dd[:, j] += self.D[:, c]
            else:
                Cd[:, pos[j] + lag - 1] += self.D[:, c]
        sys = control.ss(Ad, Bd, Cd, Dd, Ts)
        od = [int(round(d / Ts)) for d in self.output_delay]
        if any(od):
            for i, q in enumerate(od):
                if abs(q * Ts - self.output_delay[i]) > 1e-9 * max(1.0, q):
                    raise ValueError(f"output_delay of {self.outputs[i]}: not whole periods of Ts={Ts!r}")
            z = control.tf([1], [1, 0], Ts)
            rows_ = []
            for q in od:
                rows_.append(control.ss(z**q if q else control.tf([1], [1], Ts)))
            sys = control.append(*rows_) * sys
        return sys


def linearize_plant(
    plant: SystemPlant,
    x0: ArrayLike | None = None,
    u0: ArrayLike | None = None,
    at: dict[str, float] | None = None,
    prune_states: bool = True,
    w0: W0 = None,
) -> LinearPlant:
    """:class:`LinearPlant` of ``plant`` around ``(x0, u0)`` (given, or the equilibrium
    :func:`operating_point` finds for ``at``) with the disturbance inputs at ``w0`` (by name
    or in order; default zeros: :func:`disturbance_values`); ``prune_states`` drops the
    states that do not take part in the input-output map (:func:`prune`; ``x0`` keeps every
    state)."""
    w = disturbance_values(plant, w0)
    if x0 is None or u0 is None:
        xe, ue = operating_point(plant, at, x0, u0, w0=w0)
        x0 = xe if x0 is None else np.asarray(x0, float)
        u0 = ue if u0 is None else np.asarray(u0, float)
    x0 = np.asarray(x0, dtype=float)
    u0 = np.asarray(u0, dtype=float)
    uc0 = _channels(plant, u0)
    nx = plant.nx
    z0 = np.concatenate([x0, uc0])
    Jf = _jac(lambda z: _f(plant, z[:nx], z[nx:], w), z0)
    Jg = _jac(lambda z: _g(plant, z[:nx], z[nx:]), z0)
    A, B, C = Jf[:, :nx], Jf[:, nx:], Jg[:, :nx]
    k = prune(A, B, C, discrete=plant.kind == "discrete") if prune_states else np.arange(nx)
    return LinearPlant(
        A=A[np.ix_(k, k)],
        B=B[k],
        C=C[:, k],
        D=Jg[:, nx:],
        src=tuple(j for j, _ in plant.channels),
        delay=tuple(d for _, d in plant.channels),
        output_delay=tuple(plant.output_delay),
        x0=x0,
        u0=u0,
        y0=_g(plant, x0, uc0),
        inputs=plant.inputs,
        outputs=plant.outputs,
        states=tuple(plant.states[i] for i in k),
        dt=plant.sample_time if plant.kind == "discrete" else 0.0,
        w0=None if w0 is None else w[: len(plant.disturbances)].copy(),
    )


def linearize_controller(
    ctrl: SystemController,
    y0: ArrayLike,
    r0: ArrayLike | None = None,
    warmup: int = 3,
    nu: int | None = None,
    with_reference: bool = False,
) -> control.StateSpace:
    """The controller's step around measurements ``y0`` and references ``r0`` (default
    ``y0``; their rates 0) as a discrete python-control ``StateSpace`` from the measurements
    to the commands: ``du = K(z) dy`` (its states: the controller's, then the previous
    measurements behind the frame's rate estimate). The controller runs ``warmup`` periods
    at the point first (to pass its start-up branch). ``with_reference``: the inputs are the
    measurements and then the references (their rates 0), ``du = K [dy; dr]``."""
    import control

    y0 = np.atleast_1d(np.asarray(y0, dtype=float))
    ny = len(y0)
    r0 = y0.copy() if r0 is None else np.atleast_1d(np.asarray(r0, dtype=float))
    Ts = ctrl.Ts
    s = ctrl.state0.copy()
    nu_probe = np.zeros(64)
    frame = np.zeros((N_FRAME, ny))
    frame[F_Y], frame[F_R] = y0, r0
    for _ in range(warmup):
        ctrl.step(s, ctrl.params, frame, nu_probe)
    nu = _n_commands(ctrl, s, frame) if nu is None else nu
    ns = len(s)

    def step(z: F64, v: F64) -> tuple[F64, F64]:
        """(next state, command) of augmented state z = [s, y_prev] and input v = [y, r]."""
        y, r = v[:ny], v[ny:]
        ss = z[:ns].copy()
        fr = np.zeros((N_FRAME, ny))
        fr[F_Y] = y
        fr[F_V] = (y - z[ns:]) / Ts
        fr[F_R] = r
        u = np.zeros(nu)
        ctrl.step(ss, ctrl.params, fr, u)
        return np.concatenate([ss, y]), u

    z0 = np.concatenate([s, y0])
    v0 = np.concatenate([y0, r0])
    Ja = _jac(lambda z: step(z, v0)[0], z0)
    Jb = _jac(lambda v: step(z0, v)[0], v0)
    Jc = _jac(lambda z: step(z, v0)[1], z0)
    Jd = _jac(lambda v: step(z0, v)[1], v0)
    if not with_reference:
        Jb, Jd = Jb[:, :ny], Jd[:, :ny]
    # states that do not move (flags, constants) are modes at z = 1 that K(z) does not have
    k = prune(Ja, Jb, Jc, tol=1e-9, discrete=True)
    return control.ss(Ja[np.ix_(k, k)], Jb[k], Jc[:, k], Jd, Ts)


def _n_commands(ctrl: SystemController, s: F64, frame: F64) -> int:
    """How many commands the step writes (the controller does not say): the highest index
    it writes in a probe buffer filled with NaN, plus one."""
    probe = np.full(64, np.nan)
    ctrl.step(s.copy(), ctrl.params, frame.copy(), probe)
    written = np.nonzero(~np.isnan(probe))[0]
    return int(written.max()) + 1 if written.size else 1
