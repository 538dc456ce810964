"""One lane of the general engine's plant side, a period at a time: a plant driven from outside.

:class:`PlantStepper` packs a plant as :func:`looplab.engine.mimo.pack` and
:func:`looplab.engine.mimo_loop.run_lanes` pack one lane, and runs the plant half of
:func:`looplab.engine.mimo_loop.mimo_loop` in the loop's order, one call per step:

1. :meth:`measure` (period ``k``): the outputs ``y = output(x, uc)``, an output dead time,
   each sensor's noise from the run's stream (:func:`~looplab.engine.mimo_loop.sense`);
2. :meth:`command` (period ``k``): the command enters each input's dead-time history;
3. :meth:`advance` (period ``k``): the plant integrated over ``[k Ts, (k + 1) Ts)`` by
   :func:`~looplab.engine.mimo_loop.plant_period_mimo`, exactly as the loop calls it.

The controller side of the period is someone else's: the HIL virtual rig
(:class:`looplab.deploy.hil.virtual_rig.RigCore`) serves this plant over a serial link to a
host that runs :func:`looplab.engine.frame.controller_frame`. Driven with the commands the
engine's loop would issue, the stepper computes that loop's plant bit for bit (interpreted:
the kernels as written; ``tests/test_frame.py`` checks a lock-step run of rig and host
against :func:`looplab.engine.mimo.simulate_system`).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from ..core.arrays import F64
from ..core.kernel import kernel
from ..core.pcg64 import Seed, quiet
from . import mimo_loop as K
from .mimo import INTEGRATORS, pack, sizes
from .mimo_loop import lane_work, plant_period_mimo, ring_index, sense
from .system import Disturbances, Run, Sensors, SystemController, SystemPlant, SystemReference


@kernel
def _no_controller(s: F64, p: F64, frame: F64, u: F64) -> None:
    """The controller slot of the packing: the stepper's commands come from outside."""
    for j in range(len(u)):
        u[j] = 0.0


@kernel
def _no_reference(s: F64, p: F64, t: float, active: bool, frame: F64) -> None:
    """The reference slot of the packing (unused)."""


class PlantStepper:
    """The plant, its sensors and its dead times of one engine lane, stepped from outside.

    Parameters
    ----------
    plant : SystemPlant
    run : Run
        Integration (``substeps``, ``integrator``, ``jacobian_every``) and ``x_limit``; its
        ``duration`` and ``t_control`` play no part here (the caller counts the periods).
    Ts : float
        The controller period, s.
    sensors : Sensors
    seed : int
        The run's noise streams, as :func:`looplab.engine.mimo.simulate_system` seeds them.
    dist : Disturbances
        What drives the plant's disturbance inputs.
    """

    def __init__(
        self,
        plant: SystemPlant,
        run: Run,
        Ts: float,
        sensors: Sensors = Sensors(),
        seed: Seed = 0,
        dist: Disturbances = Disturbances(),
    ) -> None:
        ctrl = SystemController(_no_controller, np.zeros(1), np.zeros(1), Ts, name="outside")
        pk = pack(plant, ctrl, SystemReference(_no_reference, np.zeros(1)), run, sensors, dist, seed)
        self.plant = plant
        self.ts = float(pk.cfg[K.C_TS])
        self.cfg = pk.cfg
        self.consts = sizes(pk)
        self.shared = pk.shared
        sh = pk.shared
        self.odl, self.sig, self.quant, self.vsrc = sh[K.S_ODL], sh[K.S_SIG], sh[K.S_QUANT], sh[K.S_VSRC]
        # the per-run record of one lane (no trace, no metrics: the loop's side, not the plant's)
        runs = [np.ascontiguousarray(a)[None] for a in pk.per_run]
        runs[K.R_X] = runs[K.R_X].copy()
        self.runs: K.Runs = (*runs, np.zeros((1, 0, 0)), np.zeros((1, 0)))  # type: ignore[assignment]
        self.pp, self.x, self.rng = runs[K.R_PP], runs[K.R_X], runs[K.R_RNG]
        self.integ = INTEGRATORS[self.cfg[K.C_METHOD]]
        c = self.consts
        self.rates = bool(self.cfg[K.C_RATES] > 0.0)  # uc carries the channels' rates after them
        # the scratch of run_lanes, for one lane
        self.work = lane_work(1, c["nx"], c["ny"], c["nu"], c["nc"], c["nw"], self.rates, self.cfg, self.shared)
        self.uc, self.hist = self.work[K.W_UC], self.work[K.W_HIST]
        self.yhist, self.ybuf = self.work[K.W_YHIST], self.work[K.W_YBUF]
        self.nover = int(self.cfg[K.C_NOVER])
        self.xlim = float(self.cfg[K.C_XLIM])
        #: the true outputs of the last :meth:`measure`
        self.y = np.zeros(c["ny"])

    @property
    def state(self) -> np.ndarray:
        """The plant state now (a view: the stepper advances it in place)."""
        row: np.ndarray = self.x[0]  # (numpy's stubs type a row as Any)
        return row

    @property
    def applied(self) -> np.ndarray:
        """The plant's input channels as the last inner step saw them (then, for a plant
        with ``input_rates``, their rates)."""
        row: np.ndarray = self.uc[0]
        return row

    def output(self) -> np.ndarray:
        """The plant outputs ``y = output(x, uc)`` now (a copy; no noise, no dead time)."""
        self.plant.output(self.x[0], self.uc[0], self.pp[0], self.ybuf[0])
        y: np.ndarray = self.ybuf[0].copy()
        return y

    def measure(self, k: int) -> np.ndarray:
        """The measurements of period ``k`` (the loop's step 1): the outputs, each through its
        dead time and its sensor (the next draws of the run's sensor-noise stream). Call it
        once per period, in order; the true outputs are left in :attr:`y`."""
        yb = self.ybuf[0]
        self.plant.output(self.x[0], self.uc[0], self.pp[0], yb)
        odelay = self.consts["odelay"]
        nyr = self.yhist.shape[2]
        if odelay:
            for i in range(len(yb)):
                self.yhist[0, i, ring_index(k, nyr)] = yb[i]
        ym = np.zeros(len(yb))
        with quiet():  # the noise stream's modular arithmetic (looplab.core.pcg64)
            for i in range(len(yb)):
                yd = yb[i]
                if odelay:
                    q = int(self.odl[i])
                    yd = self.yhist[0, i, ring_index(k - q, nyr)] if k >= q else self.yhist[0, i, 0]
                ym[i] = sense(yd, self.rng[0], self.sig[i], self.nover, self.quant[i])
        self.y = yb.copy()
        return ym

    def velocities(self) -> np.ndarray:
        """Per output, the state its rate sensor reads (``Sensors(velocity=...)``; 0 where
        the rate is the difference of the measurements)."""
        return np.array([self.x[0, int(v)] if v >= 0 else 0.0 for v in self.vsrc])

    def command(self, k: int, u: ArrayLike) -> None:
        """Enter the command of period ``k`` (one value per plant input) into the dead-time
        history (the loop's step 3)."""
        u = np.atleast_1d(np.asarray(u, dtype=float))
        slot = ring_index(k, self.hist.shape[2])
        for j in range(self.hist.shape[1]):
            self.hist[0, j, slot] = u[j]

    def advance(self, k: int) -> bool:
        """Integrate the plant over period ``k`` (the loop's step 4). Returns False when a
        state is then not finite or beyond the run's ``x_limit`` (the loop's guard: the run
        would stop there, diverged)."""
        c = self.consts
        with quiet():  # process noise, if any, draws from its stream
            plant_period_mimo(
                self.integ,
                self.plant.deriv,
                self.runs,
                self.cfg,
                self.shared,
                self.work,
                k,
                c["nc"],
                c["nw"],
                c["nb"],
                c["driven"],
                self.rates,
            )
        return all(math.isfinite(v) and abs(v) <= self.xlim for v in self.x[0])
