"""The birotor's controllers beyond the paper's experiments: the sliding mode of Eq. 13
(:mod:`looplab.plants.birotor.smc`) and the CTC with the RFPT block
(:mod:`looplab.plants.birotor.rfpt`), on the general engine.

Each parameter record knows how to build its engine controller (:meth:`record`, a
:class:`~looplab.engine.system.SystemController`), so a scenario runs any of them without a
string dispatch in the set-up: the general records of the CTC's scenario are built, and the
controller record is swapped (the CTC's period, start-up, smoother, saturation and Eq. 24
window stay). ``BEYOND`` names them for the CLI; :data:`OPTIONS` maps the options of
``looplab birotor simulate`` onto the registry's settings.
"""

from __future__ import annotations

from dataclasses import fields

import numpy as np

from ...engine.system import SystemController
from . import presets, rfpt, smc
from .model import BirotorParams
from .setup import BirotorScenario
from .setup import simulate as simulate_scenario
from .system import ctc_rfpt_frame, general_engine_records, smc_frame


class SMC(smc.SMCParams):
    """:class:`~looplab.plants.birotor.smc.SMCParams` that builds its engine controller."""

    name = "smc"

    def record(self, model: BirotorParams, Ts: float, reading: str = "consistent") -> SystemController:
        return SystemController(
            smc_frame,
            smc.smc_params(self, model, Ts, reading),
            np.zeros(smc.N_STATE),
            Ts,
            name=self.name,
            info={"lambda": self.lam, "k": self.k, "w": self.w, "inverse_gain": reading},
        )


class CTCRFPT(rfpt.RFPTParams):
    """:class:`~looplab.plants.birotor.rfpt.RFPTParams` that builds its engine controller."""

    name = "ctc-rfpt"

    def record(self, model: BirotorParams, Ts: float, reading: str = "consistent") -> SystemController:
        info = {f.name: getattr(self, f.name) for f in fields(self)}
        return SystemController(
            ctc_rfpt_frame,
            rfpt.rfpt_params(self, model, Ts, reading),
            np.zeros(rfpt.N_STATE),
            Ts,
            name=self.name,
            info={**info, "inverse_gain": reading},
        )


#: the controllers of this module by their CLI names
BEYOND = {"smc": SMC, "ctc-rfpt": CTCRFPT}


def build_with(s: BirotorScenario, spec):
    """The general engine's records of scenario ``s`` run by the controller ``spec`` (an
    :class:`SMC` or :class:`CTCRFPT` on the CTC's scenario; None: the scenario's own
    controller): :func:`looplab.plants.birotor.system.general_engine_records`."""
    return general_engine_records(s, spec)


def simulate_with(s: BirotorScenario, spec, seed=0, backend="python", record=True, decimate=1):
    """:func:`looplab.plants.birotor.setup.simulate` with the controller ``spec``."""
    return simulate_scenario(s, seed=seed, backend=backend, record=record, decimate=decimate, spec=spec)


def jobs_with(s: BirotorScenario, spec, seeds):
    """General batch jobs (:func:`looplab.engine.mimo.run_system_metrics`) of ``s`` under
    ``spec``, one per seed."""
    rec = build_with(s, spec)
    return [(*rec, seed) for seed in seeds]


#: the options of ``looplab birotor simulate`` (argparse ``dest``, option) for each setting of
#: the controllers here (the registry's names, ``looplab simulate birotor --set NAME=VALUE``)
OPTIONS = {
    "smc": {"lam": ("lam", "--lambda"), "k": ("k", "--k"), "w": ("w", "--w")},
    "ctc-rfpt": {
        "lam": ("lam", "--lambda"),
        "k_c": ("rfpt_kc", "--rfpt-kc"),
        "b_c": ("rfpt_bc", "--rfpt-bc"),
        "a_c": ("rfpt_ac", "--rfpt-ac"),
        "sigmoid": ("rfpt_sigmoid", "--rfpt-sigmoid"),
        "t_acc": ("rfpt_t_acc", "--rfpt-t-acc"),
        "pairing": ("rfpt_pairing", "--rfpt-pairing"),
        "lag": ("rfpt_lag", "--rfpt-lag"),
    },
}


def add_options(p) -> None:
    """The CLI options of the controllers here (``looplab birotor simulate``); ``--lambda``
    is the CTC's and serves both."""
    d, r = smc.SMCParams(), rfpt.RFPTParams()
    g = p.add_argument_group("smc (Eq. 13) and ctc-rfpt (RFPT block, Tar et al. 2009)")
    g.add_argument("--k", type=float, default=d.k, help=f"smc: K of Eq. 13b, deg/s^2 (default {d.k:g})")
    g.add_argument("--w", type=float, default=d.w, help=f"smc: w of Eq. 13b, deg/s (default {d.w:g})")
    g.add_argument("--rfpt-kc", type=float, default=r.k_c, help=f"ctc-rfpt: K_c, deg/s^2 (default {r.k_c:g})")
    g.add_argument("--rfpt-bc", type=float, default=r.b_c, help=f"ctc-rfpt: B_c, +1 or -1 (default {r.b_c:g})")
    g.add_argument("--rfpt-ac", type=float, default=r.a_c, help=f"ctc-rfpt: A_c, s^2/deg (default {r.a_c:g})")
    g.add_argument("--rfpt-sigmoid", default=r.sigmoid, help=f"ctc-rfpt: {' or '.join(rfpt.SIGMOIDS)} (default tanh)")
    g.add_argument(
        "--rfpt-pairing", default=r.pairing, help=f"ctc-rfpt: {' or '.join(rfpt.PAIRINGS)} (default {r.pairing})"
    )
    g.add_argument(
        "--rfpt-t-acc",
        type=float,
        default=r.t_acc,
        help=f"ctc-rfpt: realised-acceleration filter, s (default {r.t_acc:g})",
    )
    g.add_argument("--rfpt-lag", type=int, default=None, help="ctc-rfpt: response lag, periods (default from tau)")


def add_gains_option(p) -> None:
    """``--gains NAME``: the PID-FF's named gain set (``looplab birotor simulate``)."""
    p.add_argument(
        "--gains",
        default=None,
        metavar="NAME",
        help=f"pid-ff: a named gain set, one of {', '.join(presets.PID_FF_GAINS)} (default table3, the paper's "
        "Table 3; looplab.plants.birotor.presets says where each comes from)",
    )


def pid_gains_from_args(args):
    """The PID-FF gains of ``--gains`` (Table 3 when not given) for ``--controller pid-ff``,
    else None; a bad name, or ``--gains`` with another controller, raises ValueError."""
    name = getattr(args, "gains", None)
    if getattr(args, "controller", None) != "pid-ff":
        if name is not None:
            raise ValueError(f"--gains {name!r}: only for --controller pid-ff")
        return None
    return presets.pid_ff_gains(name or "table3")


def settings_from_args(args) -> dict:
    """The registry's settings (``looplab simulate birotor --set NAME=VALUE``) of the
    ``looplab birotor simulate`` options of ``args.controller`` (:data:`OPTIONS`); empty for
    the controllers not of this module."""
    controller = getattr(args, "controller", None)
    table = OPTIONS.get(controller, {}) if controller is not None else {}
    return {name: getattr(args, dest) for name, (dest, _) in table.items()}


def spec_from_args(args):
    """The controller record of ``args.controller`` if it is one of :data:`BEYOND`, else
    None; a bad value raises ValueError naming the option (before any work)."""
    name = getattr(args, "controller", None)
    if name not in BEYOND:
        return None
    record = BEYOND[name]
    settings = settings_from_args(args)
    # each setting alone on the defaults first: the error names its option
    for field, (_, option) in OPTIONS[name].items():
        try:
            record(**{field: settings[field]})
        except ValueError as exc:
            raise ValueError(f"{option}: {exc}") from None
    return record(**settings)
