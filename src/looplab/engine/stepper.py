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
from .mimo import INTEGRATORS, one_run_record, pack, sizes
from .mimo_loop import lane_work, plant_period_mimo, ring_index, sense
from .system import Disturbances, Run, Sensors, SystemController, SystemPlant, SystemReference

#: the placeholder controller's parameters and state, and the placeholder reference's
#: parameters: none (neither is ever called)
_NOTHING = np.zeros(0)


@kernel
def _no_controller(s: F64, p: F64, frame: F64, u: F64) -> None:
    """The controller slot of the packing (never called: the commands come from :meth:`PlantStepper.command`)."""


@kernel
def _no_reference(s: F64, p: F64, t: float, active: bool, frame: F64) -> None:
    """The reference slot of the packing (never called)."""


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
        ctrl = SystemController(_no_controller, _NOTHING, _NOTHING, Ts, name="outside")
        pk = pack(plant, ctrl, SystemReference(_no_reference, _NOTHING), run, sensors, dist, seed)
        self.plant = plant
        self.ts = float(pk.cfg[K.C_TS])
        self.cfg = pk.cfg
        self.consts = c = sizes(pk)
        sh = pk.shared
        self.odl, self.sig, self.quant, self.vsrc = sh[K.S_ODL], sh[K.S_SIG], sh[K.S_QUANT], sh[K.S_VSRC]
        pp, x0, rng = pk.per_run[K.R_PP], pk.per_run[K.R_X], pk.per_run[K.R_RNG]
        nx, ny, nu, nc, nw = c["nx"], c["ny"], c["nu"], c["nc"], c["nw"]
        ncr = nc * (2 if c["rates"] else 1)  # uc carries the channels' rates after them
        self.nover = int(self.cfg[K.C_NOVER])
        self.xlim = float(self.cfg[K.C_XLIM])
        # The lane's arrays as rows, which the stepper's own calls (the plant's output, the
        # sensors) take; the loop's kernels take lanes, so plant_period_mimo gets views of
        # them with a leading lane axis of one ([None]), and what it advances in place (the
        # state, the applied channels) is these rows.
        self.x = np.array(x0, dtype=float)  # a copy: advanced in place
        self.pp = np.ascontiguousarray(pp)
        self.rng = np.ascontiguousarray(rng)  # the sensor-noise stream
        self.uc = np.zeros(ncr)
        self.hist = np.zeros((nu, int(self.cfg[K.C_NRING])))  # the commands' dead-time ring
        # the outputs of the last qmax + 1 periods (slot k mod size; qmax the longest output
        # dead time, of a plant's one or more outputs): enough for a dead time of up to qmax
        # periods, as the period's output is written before the delayed one is read
        self.yhist = np.zeros((ny, int(self.odl.max()) + 1))
        self.ybuf = np.zeros(ny)  # what plant.output writes into, as the loop's buffer
        #: the true outputs of the last :meth:`measure`
        self.y = np.zeros(ny)
        # what plant_period_mimo takes besides: the loop's records for one lane (mimo_loop's
        # Runs, Shared and Work), built as the loop builds them, whose members that the stepper
        # advances are views of the rows above with a leading lane axis of one ([None]); a
        # trace of no rows (the trace and the metrics are the loop's side)
        self._integ = INTEGRATORS[self.cfg[K.C_METHOD]]
        runs = list(one_run_record(pk, periods=0, copied=()))
        runs[K.R_PP], runs[K.R_X], runs[K.R_RNG] = self.pp[None], self.x[None], self.rng[None]
        self._runs: K.Runs = tuple(runs)  # type: ignore[assignment]
        self._shared = sh
        work = list(lane_work(1, nx, ny, nu, nc, nw, c["rates"], self.cfg, sh))
        work[K.W_UC], work[K.W_HIST] = self.uc[None], self.hist[None]
        self._work: K.Work = tuple(work)  # type: ignore[assignment]

    @property
    def state(self) -> np.ndarray:
        """The plant state now (the stepper's own array: it advances it in place)."""
        return self.x

    @property
    def applied(self) -> np.ndarray:
        """The plant's input channels as the last inner step saw them (then, for a plant
        with ``input_rates``, their rates)."""
        return self.uc

    def output(self) -> np.ndarray:
        """The plant outputs ``y = output(x, uc)`` now (a copy; no noise, no dead time)."""
        self.plant.output(self.x, self.uc, self.pp, self.ybuf)
        return self.ybuf.copy()

    def measure(self, k: int) -> np.ndarray:
        """The measurements of period ``k`` (the loop's step 1): the outputs, each through its
        dead time and its sensor (the next draws of the run's sensor-noise stream). Call it
        once per period, in order; the true outputs are left in :attr:`y`."""
        y = self.output()
        nyr = self.yhist.shape[1]
        self.yhist[:, k % nyr] = y
        ym = np.zeros(len(y))
        with quiet():  # the noise stream's modular arithmetic (looplab.core.pcg64)
            for i in range(len(y)):
                # an output dead time of q periods shows the output of period k - q, and the
                # first period's before that (the loop's rule)
                yd = self.yhist[i, max(k - int(self.odl[i]), 0) % nyr]
                ym[i] = sense(yd, self.rng, self.sig[i], self.nover, self.quant[i])
        self.y = y
        return ym

    def velocities(self) -> np.ndarray:
        """Per output, the state its rate sensor reads (``Sensors(velocity=...)``; 0 where
        the rate is the difference of the measurements)."""
        return np.array([self.x[int(v)] if v >= 0 else 0.0 for v in self.vsrc])

    def command(self, k: int, u: ArrayLike) -> None:
        """Enter the command of period ``k`` (one value per plant input) into the dead-time
        history (the loop's step 3)."""
        u = np.atleast_1d(np.asarray(u, dtype=float))
        slot = ring_index(k, self.hist.shape[1])
        for j in range(self.hist.shape[0]):
            self.hist[j, slot] = u[j]

    def advance(self, k: int) -> bool:
        """Integrate the plant over period ``k`` (the loop's step 4). Returns False when a
        state is then not finite or beyond the run's ``x_limit`` (the loop's guard: the run
        would stop there, diverged)."""
        c = self.consts
        with quiet():  # process noise, if any, draws from its stream
            plant_period_mimo(
                self._integ,
                self.plant.deriv,
                self._runs,
                self.cfg,
                self._shared,
                self._work,
                k,
                c["nc"],
                c["nw"],
                c["nb"],
                c["driven"],
                c["rates"],
            )
        return all(math.isfinite(v) and abs(v) <= self.xlim for v in self.x)
