"""Section 5's experiment on the project's engine, and the two designs from its data.

The closed loop ``e = K (r - y)``, ``K = 0.1 I`` on the plant of Eq. 53
(:data:`looplab.plants.wood_berry.CH07_EQ53`), measurement noise on both outputs; two
experiments, ``r1 = 1`` then ``r2 = 1``. The records are the commands (the plant input
``e``) and the *measured* outputs (what a controller sees) at every ``dt``.

Choices the text leaves open, with their defaults (:class:`DesignOptions`): the data
length ``T`` (150, in the plant's time unit), the sample period ``dt`` (0.05: the text's
Delta T), the noise (Gaussian, one independent reading per ``dt``, variance 1e-4 as
printed), the seeds (experiment ``j`` uses ``seed + 1000 j``), ``alpha`` (0.5, the value
the text recommends in Section 4.2), the filter discretisation (``"foh"``, lsim-like), the
engine's inner steps per period (10, RK4) and the stabilising ``K_a`` (the data
controller ``0.1 I``; for Eq. 55 it reads, in the coordinates of ``P/(0.1 s + 1)``,
``kp = 0.1, ki = 0, kd = 0.01`` since ``(0.1 + 0.01 s)/(0.1 s + 1) = 0.1``; the reading
``"plain"`` takes ``kp = 0.1, kd = 0`` instead).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from functools import lru_cache
from typing import Any

import numpy as np

from ...tuning.ddls import DDLSOptions, FilterBank, Record, design
from ...tuning.multiloop import MultiLoopGains, evaluate, wood_berry_matrix

#: Eq. 54 and Eq. 55 as printed (Eq. 55's "0.0798s" read as K_I = 0.0798, a typo)
EQ54 = {"k_p": (0.279, 0.0698), "k_i": (0.0368, 0.00834)}
#: gain pairs and the derivative lowpass, a float (hence ``Any``)
EQ55: dict[str, Any] = {"k_p": (0.383, 0.118), "k_i": (0.0798, 0.0246), "k_d": (0.477, 0.247), "lowpass": 0.1}
VARIANTS = ("pi", "pid")
KA_READINGS = ("data", "plain")


@dataclass(frozen=True)
class DesignOptions:
    """The experiment and design choices (see the module docstring for each default)."""

    variant: str = "pi"
    T: float = 150.0
    dt: float = 0.05
    noise_var: float = 1e-4
    seed: int = 0
    alpha: float = 0.5
    method: str = "foh"
    n_filters: int = 40
    w_lo: float = 0.1
    w_hi: float = 10.0
    gamma1: float = 1.5
    gamma2: float | None = None
    data_gain: float = 0.1
    substeps: int = 1
    k_a: str = "data"

    def __post_init__(self):
        if self.variant not in VARIANTS:
            raise ValueError(f"variant={self.variant!r}: allowed {', '.join(VARIANTS)}")
        if self.k_a not in KA_READINGS:
            raise ValueError(f"k_a={self.k_a!r}: allowed {', '.join(KA_READINGS)}")
        for name in ("T", "dt", "data_gain"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name}={v!r}: must be > 0")
        if not (math.isfinite(self.noise_var) and self.noise_var >= 0):
            raise ValueError(f"noise_var={self.noise_var!r}: must be >= 0")
        if 20 * self.dt > self.T:
            raise ValueError(f"T={self.T!r}: need at least 20 samples of dt={self.dt!r}")

    def ddls(self) -> DDLSOptions:
        return DDLSOptions(
            gamma1=self.gamma1,
            gamma2=self.gamma2,
            bank=FilterBank(self.w_lo, self.w_hi, self.n_filters, self.alpha, self.method),
            form="PI" if self.variant == "pi" else "PID",
            lowpass=0.0 if self.variant == "pi" else EQ55["lowpass"],
        )

    def K_a(self) -> MultiLoopGains:
        g = self.data_gain
        if self.variant == "pi":
            return MultiLoopGains((g, g), (0.0, 0.0))
        kd = g * EQ55["lowpass"] if self.k_a == "data" else 0.0
        return MultiLoopGains((g, g), (0.0, 0.0), (kd, kd), tf=EQ55["lowpass"])


def simulate_pid(
    params,
    gains: MultiLoopGains,
    reference: dict,
    T: float,
    dt: float,
    sigma: float,
    seed: int,
    substeps: int = 1,
    backend: str = "python",
):
    """One engine run of the column under a multi-loop PI/PID (the lowpass of Eq. 55, when
    ``gains.tf > 0``, as the PID's derivative filter cannot express it: see
    :func:`simulate_lowpass_pid`)."""
    from ... import registry as R

    pm = R.plant("wood-berry")
    c = R.controller("pid", pm)
    cp = c.Params(kp=tuple(gains.kp), ki=tuple(gains.ki), kd=tuple(gains.kd), Tf=(0.0,) * len(gains.kp))
    sc = R.Scenario(Ts=dt, duration=T, reference=reference, substeps=substeps, sigma=sigma)
    return pm.simulate(params, c, cp, sc, seed=seed, backend=backend)


@lru_cache(maxsize=64)
def _records(T, dt, noise_var, seed, data_gain, substeps, backend):
    from ...plants.wood_berry import CH07_EQ53

    K = MultiLoopGains((data_gain, data_gain), (0.0, 0.0))
    recs = []
    for j, out in enumerate(("xD", "xB")):
        res = simulate_pid(CH07_EQ53, K, {out: 1.0}, T, dt, math.sqrt(noise_var), seed + 1000 * j, substeps, backend)
        if res.status != "ok":
            raise ValueError(f"data experiment {j + 1}: the closed loop under K = {data_gain} I is {res.status}")
        e = np.column_stack([res["R"], res["S"]])
        y = np.column_stack([res["xD_meas"], res["xB_meas"]])
        recs.append(Record(e, y, dt))
    return tuple(recs)


def experiments(opts: DesignOptions, backend: str = "python") -> list[Record]:
    """The two records (``r1 = 1``; ``r2 = 1``) from the engine."""
    return list(_records(opts.T, opts.dt, opts.noise_var, opts.seed, opts.data_gain, opts.substeps, backend))


def design_from_engine(opts: DesignOptions = DesignOptions(), backend: str = "python", records=None) -> dict:
    """Data from the engine, the design, and its exact-delay evaluation on Eq. 53's plant."""
    from ...plants.wood_berry import CH07_EQ53

    recs = experiments(opts, backend) if records is None else records
    res = design(recs, opts.ddls(), opts.K_a())
    G = wood_berry_matrix(CH07_EQ53)
    return {
        "gains": res.gains,
        "options": asdict(opts),
        "lp": {
            "J": res.J,
            "solver": res.solver,
            "n_constraints": res.n_constraints,
            "q0_max": res.q0_max,
            "K_a_inside": res.info["K_a_inside"],
            "active": res.info["active"],
        },
        "evaluation": evaluate(G, res.gains),
        "result": res,
    }
