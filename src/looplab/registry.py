"""One registry of plants, controllers and studies; the CLI derives its commands from it.

Roles (each a small class with a name, a one-line summary and frozen, validated
parameters whose docstring gives the units):

* :class:`PlantModel`: ``system(params) -> SystemPlant`` and a default :class:`Scenario`;
  plant-bound controllers (such as the birotor's CTC) are listed in ``controllers``.
* :class:`ControllerModel`: ``build(params, plant, Ts) -> SystemController``; a generic
  controller works on any plant, a plant-bound one only on its own.
* :class:`Study`: ``run(out, backend, quick) -> (payload, text)``: a source's figures,
  claims and report (``looplab reproduce NAME``).

Built-in plants live in ``looplab/plants/<name>/`` and register themselves on import;
:func:`plant` imports the folder of the name it is asked for, :func:`load_all` every
folder. A plant or controller defined elsewhere registers the same way
(``@register_plant`` in any module), and the CLI loads such modules with
``--plugin FILE.py`` or the ``LOOPLAB_PLUGINS`` variable (paths or module names, separated
by the path separator).

Names over positions: settings are ``name=value`` pairs, resolved against the plant's
parameters, the controller's parameters and the scenario's fields, qualified by role
(``plant.b``, ``controller.kp``, ``scenario.Ts``, ``plant.asm1.mu_H``) or unqualified where
one role has the name (an ambiguous one is refused with the qualified choices); each value
is checked against the bounds its field declares (:mod:`looplab.core.params`) before any
work; packing into arrays is the framework's business.
"""

from __future__ import annotations

import dataclasses
import importlib
import importlib.util
import math
import os
import pkgutil
import re
from collections.abc import Mapping
from dataclasses import dataclass, field, fields, replace
from typing import Any, ClassVar

import numpy as np

from .engine.system import Disturbances, Run, Sensors, SystemController, SystemPlant, SystemReference

_PLANTS: dict[str, PlantModel] = {}
_CONTROLLERS: dict[str, ControllerModel] = {}
_STUDIES: dict[str, Study] = {}
_LOADED: set[str] = set()


def _x0_value(name: str, value) -> float:
    """An initial state's value: a finite number (text from the CLI too)."""
    try:
        v = float(value.strip() if isinstance(value, str) else value)
    except (TypeError, ValueError):
        raise ValueError(f"{name}={value!r}: must be a number") from None
    if not math.isfinite(v):
        raise ValueError(f"{name}={value!r}: must be a finite number")
    return v


@dataclass(frozen=True)
class Scenario:
    """A run of a registered plant: every choice besides the plant's and the controller's
    parameters. Time is in the plant's time unit.

    Attributes
    ----------
    Ts : float
        Controller period.
    duration : float
        Run length.
    reference : dict
        Set points: output name -> level (a step at t = 0) or ``[(t, level), ...]``.
    substeps : int
        Inner integration steps per period (continuous plants).
    integrator : str
        ``"rk4"``, ``"euler"`` or ``"rosenbrock"`` (stiff plants).
    t_control : float
        Before it every command is 0.
    sigma, oversample, quantization
        Sensor noise per reading (output units), readings per period, quantisation.
    metric_window : tuple or None
        (t0, t1) of the error metrics (default: control start to the end).
    disturbances : tuple
        ``(t_on, t_off, value, input name)`` windows on the disturbance inputs.
    noise : dict
        White-noise intensity per disturbance input.
    signal : ndarray or None
        A recorded disturbance: (rows, number of disturbance inputs) samples, columns in
        the plant's order, each held for ``signal_dt`` (an influent file, a load profile).
    signal_dt : float
        The signal's sample interval.
    jacobian_every : int
        Rosenbrock: inner steps on one Jacobian (see :class:`looplab.engine.system.Run`).
    x0 : dict
        Initial state: state name (as the plant declares it) -> value, over the plant's own
        ``x0`` (:meth:`initial_state`); the CLI's ``--set scenario.x0.NAME=VALUE``.
    """

    Ts: float = 1.0
    duration: float = 100.0
    reference: Mapping = field(default_factory=dict)
    substeps: int = 10
    integrator: str = "rk4"
    t_control: float = 0.0
    sigma: float = 0.0
    oversample: int = 1
    quantization: float | tuple = 0.0  # one step for every output, or one per output
    metric_window: tuple | None = None
    disturbances: tuple = ()
    noise: Mapping = field(default_factory=dict)
    signal: Any = None
    signal_dt: float = 1.0
    jacobian_every: int = 1
    x0: Mapping = field(default_factory=dict)

    def __post_init__(self):
        # the values' own check here, the names' where the plant is known (initial_state)
        if not isinstance(self.x0, Mapping):
            raise ValueError(f"x0={self.x0!r}: must be a mapping state name -> value")
        object.__setattr__(self, "x0", {str(k): _x0_value(f"x0.{k}", v) for k, v in self.x0.items()})

    def initial_state(self, plant: SystemPlant) -> SystemPlant:
        """``plant`` starting from :attr:`x0` (its own ``x0`` where a state is not named)."""
        if not self.x0:
            return plant
        unknown = [k for k in self.x0 if k not in plant.states]
        if unknown:
            raise ValueError(
                f"x0.{unknown[0]}={self.x0[unknown[0]]!r}: no such state of plant {plant.name!r} "
                f"(allowed: {', '.join(plant.states)})"
            )
        x = plant.x0.copy()
        for k, v in self.x0.items():
            x[plant.states.index(k)] = v
        return replace(plant, x0=x)

    def run(self) -> Run:
        return Run(
            duration=self.duration,
            substeps=self.substeps,
            integrator=self.integrator,
            t_control=self.t_control,
            metric_window=self.metric_window,
            jacobian_every=self.jacobian_every,
        )

    def sensors(self) -> Sensors:
        return Sensors(self.sigma, self.oversample, self.quantization)

    def disturbance(self) -> Disturbances:
        sig = None if self.signal is None else np.asarray(self.signal, dtype=float)
        if sig is not None and (sig.ndim != 2 or not np.isfinite(sig).all()):
            raise ValueError(f"signal: shape {sig.shape}, need finite (rows, disturbance inputs) samples")
        if sig is not None and not (math.isfinite(self.signal_dt) and self.signal_dt > 0):
            raise ValueError(f"signal_dt={self.signal_dt!r}: must be > 0")
        return Disturbances(
            windows=tuple(self.disturbances), noise=dict(self.noise), signal=sig, signal_dt=self.signal_dt
        )


class PlantModel:
    """A plant in the registry. Subclasses set ``name``, ``summary``, ``Params`` (a frozen
    dataclass whose defaults are the source's values) and implement :meth:`system`."""

    name: ClassVar[str] = ""
    summary: ClassVar[str] = ""
    source: ClassVar[str] = ""
    Params: ClassVar[type] = type(None)
    #: plant-bound controllers (name -> ControllerModel) besides the generic ones
    controllers: ClassVar[dict] = {}
    default_controller: ClassVar[str] = "pi"

    def system(self, params) -> SystemPlant:
        raise NotImplementedError

    def scenario(self) -> Scenario:
        """The default run (a set-point step on the first output)."""
        return Scenario()

    def scenarios(self) -> dict:
        """Named runs besides the default: name -> a function giving its :class:`Scenario`
        (called only when chosen, so a recorded signal is read only then);
        ``looplab simulate PLANT --scenario NAME``."""
        return {}

    def scenario_named(self, name: str | None) -> Scenario:
        """The scenario called ``name`` (None or ``"default"``: :meth:`scenario`)."""
        if name in (None, "default"):
            return self.scenario()
        named = self.scenarios()
        if name not in named:
            allowed = ", ".join(["default", *named])
            raise ValueError(f"--scenario {name!r}: not a scenario of {self.name}; allowed: {allowed}")
        return named[name]()

    def controller_defaults(self, controller: str) -> dict:
        """Default settings of a generic controller on this plant (e.g. tuned gains)."""
        return {}

    def params(self, **changes):
        return self.Params(**changes)

    def set_points(self, outputs=None) -> dict:
        """Each output the default scenario's reference names (of ``outputs``, if given), at
        its first level: the operating point that ``looplab analyze`` and ``tune pid``
        linearise at unless told (outputs it does not name are left free, not pinned at 0)."""
        out = {}
        for n, v in dict(self.scenario().reference).items():
            if outputs is not None and n not in outputs:
                continue
            if isinstance(v, (list, tuple)):
                v = v[0][1] if v else 0.0
            out[n] = float(v)
        return out

    def linearize(self, x0=None, u0=None, at: dict | None = None, w0=None, **changes):
        """The plant linearised around ``(x0, u0)``, or around the equilibrium with the
        outputs or inputs named in ``at`` at their values (``at={"alpha": 10.0}``), its
        parameters changed by name: a :class:`looplab.engine.linearize.LinearPlant`
        (``.ss``: python-control ``StateSpace`` of the delay-free part; ``.frd(w)``: the
        response with the dead times exact; ``.discretize(Ts)``: the exact sampled plant).
        ``w0``: the disturbance inputs' operating values, by name or in order (default zeros)."""
        from .engine.linearize import linearize_plant

        return linearize_plant(self.system(self.Params(**changes)), x0, u0, at, w0=w0)

    def records(
        self, params, controller: ControllerModel, cparams, scenario: Scenario
    ) -> tuple[SystemPlant, SystemController, SystemReference, Run, Sensors, Disturbances]:
        """The general engine's records of one run: ``(plant, ctrl, ref, run, sensors, dist)``
        (the set points of ``scenario.reference`` as steps)."""
        from .engine.references import steps

        plant = scenario.initial_state(self.system(params))
        ctrl = controller.build(cparams, plant, scenario.Ts)
        ref = steps(plant.outputs, scenario.reference)
        return plant, ctrl, ref, scenario.run(), scenario.sensors(), scenario.disturbance()

    def simulate(
        self, params, controller: ControllerModel, cparams, scenario: Scenario, seed=0, backend: str = "numba"
    ):
        """One run: a result with ``metrics``, ``to_pandas()`` and ``plot()``."""
        from .engine.mimo import simulate_system

        return simulate_system(
            *self.records(params, controller, cparams, scenario),
            seed=seed,
            backend=backend,
            meta={"scenario": describe(scenario), "seed": seed},
        )

    def step_check(
        self, params, controller: ControllerModel, cparams, scenario: Scenario, seed=0, backend: str = "numba"
    ) -> dict:
        """:func:`looplab.engine.mimo.step_convergence` of this run's inner step."""
        from .engine.mimo import step_convergence

        return step_convergence(*self.records(params, controller, cparams, scenario), seed=seed, backend=backend)

    def batch(self, points, seeds, backend: str = "numba", chunk: int | None = None, scheduler=None) -> list:
        """Metrics of every point ``(params, controller, cparams, scenario)`` under every
        seed (a list per point), on the compiled batch: lanes on every core, in chunks of
        ``chunk`` runs (None: about ``engine.mimo.CHUNK_S`` of work each, so that Ctrl-C and a
        progress bar are seen between two; the numbers do not depend on it).

        ``scheduler``: a Dask scheduler address (``tcp://host:8786``), ``"local"`` (a
        ``LocalCluster`` on loopback) or a ``distributed.Client`` (None: the one of an enclosing
        ``engine.distributed.use_scheduler`` block, else here): Dask tasks of ``chunk`` runs
        (None: ``engine.distributed.DEFAULT_CHUNK``), each worker building its points' records
        from this model (the plugin files loaded here loaded there first); the numbers of the
        local run bit for bit."""
        from .engine.distributed import current_scheduler

        seeds = list(seeds)
        n = len(seeds)
        recs = [self.records(*point) for point in points]  # bad settings fail here, before any work
        if scheduler is None:
            scheduler = current_scheduler()  # 'looplab reproduce --scheduler' (engine.distributed.use_scheduler)
        if scheduler is None:
            from .engine.mimo import run_system_metrics

            flat = run_system_metrics([(*rec, s) for rec in recs for s in seeds], backend=backend, chunk=chunk)
        else:
            from functools import partial

            from .engine.distributed import DEFAULT_CHUNK, run_system_metrics_distributed

            # a worker rebuilds the records (a plugin's kernels are made at its import there)
            makers = [partial(self.records, *point) for point in points]
            setup = partial(load_plugins, sorted(_LOADED)) if _LOADED else None
            flat = run_system_metrics_distributed(
                [(m, s) for m in makers for s in seeds],
                scheduler,
                backend=backend,
                chunk=chunk or DEFAULT_CHUNK,
                setup=setup,
            )
        return [flat[i * n : (i + 1) * n] for i in range(len(points))]


@dataclass(frozen=True)
class ObjectParams:
    """A plant object (``from_lti``, ``from_function``) carries its numbers: no named
    parameters to set."""


class SystemModel(PlantModel):
    """A :class:`PlantModel` around a plant object (a
    :class:`~looplab.engine.system.SystemPlant` from :func:`looplab.plants.lti.from_lti` or
    :func:`looplab.plants.function.from_function`), so that :func:`simulate`, ``sweep`` and the
    command line run it as they run a registered plant, without registering it.

    Its default run is a unit set-point step on the first output at t = 0 (``Ts`` 1, 100 time
    units, as :class:`Scenario`); ``scenario`` replaces it."""

    Params = ObjectParams

    def __init__(self, system: SystemPlant, scenario: Scenario | None = None, summary: str = ""):
        if not isinstance(system, SystemPlant):
            raise TypeError(
                f"plant: a SystemPlant (from_lti, from_function) or a PlantModel, got {type(system).__name__}"
            )
        self._system = system
        self.name = system.name  # type: ignore[misc]
        self.summary = summary or f"a plant object ({len(system.outputs)} output(s), {len(system.inputs)} input(s))"  # type: ignore[misc]
        self._scenario = scenario if scenario is not None else Scenario(reference={system.outputs[0]: 1.0})

    def system(self, params) -> SystemPlant:
        return self._system

    def scenario(self) -> Scenario:
        return self._scenario


def as_model(plant_like) -> PlantModel:
    """A registered plant's name, a :class:`PlantModel` or a plant object -> the model."""
    if isinstance(plant_like, PlantModel):
        return plant_like
    if isinstance(plant_like, SystemPlant):
        return SystemModel(plant_like)
    if isinstance(plant_like, str):
        return plant(plant_like)
    raise TypeError(
        f"plant: a registered name, a PlantModel or a plant object (from_lti, from_function), got {type(plant_like).__name__}"
    )


class ControllerModel:
    """A controller in the registry: ``name``, ``summary``, ``Params`` and :meth:`build`.
    ``plants`` lists the plants it is bound to (empty: any plant). ``exportable`` False keeps
    it off the board (``looplab export``, ``hil``) even where its kernel's source would pass the
    MicroPython check (a controller that needs numpy at run time, say)."""

    name: ClassVar[str] = ""
    summary: ClassVar[str] = ""
    Params: ClassVar[type] = type(None)
    plants: ClassVar[tuple] = ()
    exportable: ClassVar[bool] = True

    def build(self, params, plant: SystemPlant, Ts: float) -> SystemController:
        raise NotImplementedError


class Study:
    """A source's reproduction: ``looplab reproduce NAME``."""

    name: ClassVar[str] = ""
    summary: ClassVar[str] = ""
    default_out: ClassVar[str] = ""
    #: the backend when ``--backend`` is not given: ``"numba"`` for a study of batches; a study of
    #: a few dozen short single runs says ``"auto"`` (the same bits on one machine): interpreted
    #: until a run has left its bindings compiled in the disk cache, compiled from then on
    #: (:func:`looplab.engine.auto.begin_study`), so that its first run does not wait minutes of
    #: compiles nor its later runs the interpreter
    default_backend: ClassVar[str] = "numba"

    def run(self, args) -> tuple[dict, str]:
        raise NotImplementedError

    def options(self, args):
        """``(out, quick, backend)`` of the command line: the output folder (``--out``, else
        :attr:`default_out`) as a ``Path``, ``--quick``, and ``--backend`` (default :attr:`default_backend`;
        ``"auto"``, which ``looplab reproduce`` resolves before the run, as
        :func:`looplab.engine.auto.study_choice` says: a library's call records nothing)."""
        from pathlib import Path

        out = Path(getattr(args, "out", None) or self.default_out)
        quick = bool(getattr(args, "quick", False))
        backend = getattr(args, "backend", None) or self.default_backend
        if backend == "auto":
            import inspect

            from .engine.auto import study_choice

            backend = study_choice(self.name, quick, inspect.getfile(type(self)))
        return out, quick, backend

    @staticmethod
    def headless() -> None:
        """Figures to files only (matplotlib's Agg backend): a study writes its report."""
        import matplotlib

        matplotlib.use("Agg")


def register_plant(cls):
    """Class decorator: register a :class:`PlantModel` subclass under its ``name``."""
    _check_name(cls, "plant")
    _PLANTS[cls.name] = cls()
    return cls


def register_controller(cls):
    """Class decorator: register a :class:`ControllerModel` subclass under its ``name``."""
    _check_name(cls, "controller")
    _CONTROLLERS[cls.name] = cls()
    return cls


def register_study(cls):
    _check_name(cls, "study")
    _STUDIES[cls.name] = cls()
    return cls


def _check_name(cls, role):
    if not (isinstance(cls.name, str) and cls.name and cls.name == cls.name.strip().lower()):
        raise ValueError(f"{role} {cls.__name__}: name must be a non-empty lower-case string, got {cls.name!r}")


def _import_folder(name: str) -> None:
    if not re.fullmatch(r"[a-z][a-z0-9_-]*", name):  # not a folder's name: nothing to import
        return
    mod = f"looplab.plants.{name.replace('-', '_')}"
    if importlib.util.find_spec(mod) is not None:
        importlib.import_module(mod)


def load_all() -> None:
    """Import every plant folder, the generic controllers and the studies."""
    for m in pkgutil.iter_modules(_folders("looplab.plants")):
        if m.ispkg:
            importlib.import_module(f"looplab.plants.{m.name}")
    _generic()


def _folders(package: str) -> list[str]:
    """The folders of a package of plug-ins (``looplab.plants``, ``looplab.controllers``,
    ``looplab.studies``), found without importing it: the registry sits below them and
    loads their modules by name, it depends on none of them (tools/layers.py)."""
    spec = importlib.util.find_spec(package)
    return list(spec.submodule_search_locations or []) if spec is not None else []


def _generic() -> None:
    """Import every module of ``looplab.controllers``: each generic controller registers itself
    with ``@register_controller`` in its own module, so a new one touches that module only
    (a module that registers none, a helper, is imported all the same)."""
    for m in sorted(pkgutil.iter_modules(_folders("looplab.controllers")), key=lambda m: m.name):
        importlib.import_module(f"looplab.controllers.{m.name}")


def load_plugins(paths: str | list | None = None) -> None:
    """Import plugin modules: file paths or dotted module names (default:
    ``LOOPLAB_PLUGINS``, separated by the path separator)."""
    if paths is None:
        paths = [p for p in os.environ.get("LOOPLAB_PLUGINS", "").split(os.pathsep) if p]
    elif isinstance(paths, str):
        paths = [paths]
    for p in paths:
        if p.endswith(".py") or os.sep in p:
            if not os.path.isfile(p):
                raise ValueError(f"--plugin {p!r}: no such file")
            real = os.path.realpath(p)
            if real in _LOADED:  # once per process: a second import would register new kernels
                continue
            _LOADED.add(real)
            modname = "looplab_plugin_" + os.path.splitext(os.path.basename(p))[0].replace("-", "_")
            spec = importlib.util.spec_from_file_location(modname, p)
            assert spec is not None and spec.loader is not None
            mod = importlib.util.module_from_spec(spec)
            import sys

            sys.modules[modname] = mod
            spec.loader.exec_module(mod)
        else:
            importlib.import_module(p)


def plant(name: str) -> PlantModel:
    """The registered plant ``name`` (its folder imported on demand)."""
    if name not in _PLANTS:
        _import_folder(name)
    if name not in _PLANTS:
        load_all()
    if name not in _PLANTS:
        raise ValueError(f"plant {name!r}: not registered (registered: {', '.join(sorted(_PLANTS))})")
    return _PLANTS[name]


def controller(name: str, plant_model: PlantModel | None = None) -> ControllerModel:
    """The controller ``name``: one bound to ``plant_model`` first, else a generic one."""
    if plant_model is not None and name in plant_model.controllers:
        return plant_model.controllers[name]
    _generic()
    if name not in _CONTROLLERS:
        avail = sorted(set(_CONTROLLERS) | set(plant_model.controllers if plant_model else ()))
        where = f" for plant {plant_model.name!r}" if plant_model else ""
        raise ValueError(f"controller {name!r}: not registered{where} (allowed: {', '.join(avail)})")
    c = _CONTROLLERS[name]
    if c.plants and plant_model is not None and plant_model.name not in c.plants:
        raise ValueError(f"controller {name!r} is bound to {', '.join(c.plants)}, not to {plant_model.name!r}")
    return c


get_controller = controller


def study(name: str) -> Study:
    load_studies()
    if name not in _STUDIES:
        raise ValueError(f"study {name!r}: not registered (registered: {', '.join(sorted(_STUDIES))})")
    return _STUDIES[name]


def load_studies() -> None:
    """Import every study folder's ``entry`` module (``studies/<source>/entry.py``): each
    source registers its study in its own folder."""
    for root in _folders("looplab.studies"):
        for name in sorted(os.listdir(root)):
            # the file, not find_spec: that would import the folder's __init__ (ch06's pulls in
            # scipy.signal, pandas and matplotlib, and `looplab --help` waited 1.2 s for it)
            if os.path.isfile(os.path.join(root, name, "entry.py")):
                importlib.import_module(f"looplab.studies.{name}.entry")


def plants() -> dict:
    load_all()
    return dict(sorted(_PLANTS.items()))


def controllers() -> dict:
    _generic()
    return dict(sorted(_CONTROLLERS.items()))


def studies() -> dict:
    load_studies()
    return dict(sorted(_STUDIES.items()))


# -- settings by name -------------------------------------------------------------------
#: the roles a setting may be qualified with: ``plant.b``, ``controller.kp``, ``scenario.Ts``
OWNERS = ("plant", "controller", "scenario")
#: Scenario fields that are data, not settings (set them on the Scenario; x0 by state name)
_NOT_SETTINGS = ("reference", "noise", "disturbances", "signal", "x0")
#: ``--set scenario.x0.NAME=VALUE``: the initial state by the plant's state name
_X0_SET = "scenario.x0."


def scenario_specs() -> dict:
    """The bounds of the Scenario fields that ``--set`` takes (the engine checks them again
    when it builds the run; here they fail before any work, with the qualified name)."""
    from .core.params import Spec
    from .engine.integrators import METHODS

    return {
        "Ts": Spec(gt=0),
        "duration": Spec(gt=0),
        "substeps": Spec(ge=1),
        "integrator": Spec(choices=tuple(m for m in METHODS if m != "discrete")),
        "t_control": Spec(ge=0),
        "sigma": Spec(ge=0),
        "oversample": Spec(ge=1),
        "quantization": Spec(ge=0),
        "signal_dt": Spec(gt=0),
        "jacobian_every": Spec(ge=1),
    }


def _coerce(cls_field, value, owner: str, default=dataclasses.MISSING, name: str | None = None):
    """``value`` (text from the CLI or a Python value) as the field's type (that of
    ``default``, else of the field's own default)."""
    name = name or cls_field.name
    if default is dataclasses.MISSING:
        default = cls_field.default if cls_field.default is not dataclasses.MISSING else None
    if not isinstance(value, str):
        return value
    text = value.strip()
    if dataclasses.is_dataclass(default):
        raise ValueError(f"{name}={value!r}: a record of parameters; set its fields ({name}.FIELD=VALUE)")
    if isinstance(default, bool):
        if text.lower() in ("1", "true", "yes", "on"):
            return True
        if text.lower() in ("0", "false", "no", "off"):
            return False
        raise ValueError(f"{name}={value!r}: allowed true or false ({owner})")
    if isinstance(default, str):
        return text
    if isinstance(default, int) and not isinstance(default, bool):
        try:
            return int(text)
        except ValueError:
            raise ValueError(f"{name}={value!r}: must be a whole number ({owner})") from None
    if isinstance(default, (tuple, list)) or (default is None and "," in text):
        try:
            return tuple(float(v) for v in text.split(","))
        except ValueError:
            raise ValueError(f"{name}={value!r}: must be comma-separated numbers ({owner})") from None
    try:
        v = float(text)
    except ValueError:
        raise ValueError(f"{name}={value!r}: must be a number ({owner})") from None
    if not math.isfinite(v):
        raise ValueError(f"{name}={value!r}: must be a finite number ({owner})")
    return v


def settable(plant_model: PlantModel, ctrl_model: ControllerModel, base: Scenario | None = None) -> dict:
    """``{"plant": {path: (field, default, spec)}, "controller": ..., "scenario": ...}``: every
    name ``--set`` takes, by role; a nested plant record (BSM1's ``asm1``) by dotted path
    (``asm1.mu_H``) and as a whole (``asm1``, from Python only)."""
    from .core.params import nodes, spec_of

    scen_specs = scenario_specs()
    cdefaults = plant_model.controller_defaults(ctrl_model.name)
    table: dict[str, dict] = {}
    table["plant"] = {p: (f, d, spec_of(f)) for p, (f, d) in nodes(plant_model.Params).items()}
    table["controller"] = {p: (f, cdefaults.get(p, d), spec_of(f)) for p, (f, d) in nodes(ctrl_model.Params).items()}
    scen = base if base is not None else Scenario()
    table["scenario"] = {
        f.name: (f, getattr(scen, f.name), scen_specs.get(f.name))
        for f in fields(Scenario)
        if f.name not in _NOT_SETTINGS
    }
    return table


def _resolve(name: str, table: dict, plant_model, ctrl_model) -> tuple[str, str]:
    """``(owner, path)`` of a setting's name: qualified (``plant.asm1.mu_H``), or unqualified
    and found in one place only (an exact path first, else a nested field's own name)."""
    head, dot, rest = name.partition(".")
    if dot and head in OWNERS:
        if rest not in table[head]:
            allowed = ", ".join(f"{head}.{p}" for p in sorted(table[head])) or "none"
            raise ValueError(
                f"--set {name}: no {head} setting {rest!r} for {plant_model.name} under {ctrl_model.name} (allowed: {allowed})"
            )
        return head, rest
    hits = [(o, name) for o in OWNERS if name in table[o]]
    if not hits:  # a nested field by its own name: mu_H -> plant.asm1.mu_H
        hits = [(o, p) for o in OWNERS for p in table[o] if p.endswith("." + name)]
    if not hits:
        names = sorted({p for o in OWNERS for p in table[o] if not dataclasses.is_dataclass(table[o][p][1])})
        raise ValueError(
            f"--set {name}: unknown setting for {plant_model.name} under {ctrl_model.name} "
            f"(allowed: {', '.join(names)})"
        )
    if len(hits) > 1:
        choices = [f"{o}.{p}" for o, p in hits]
        listed = ", ".join(choices[:-1]) + " or " + choices[-1]
        raise ValueError(f"--set {name}: ambiguous: {listed}")
    return hits[0]


def _qualified(exc: ValueError, owner: str, cls, changed: bool) -> ValueError:
    """A record's own refusal (``t_rise=0: the lag actuator needs ...``) named by its role."""
    msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
    if not changed:  # nothing set: the defaults' own problem, as it says it
        return ValueError(msg)
    first = re.split(r"[=:.\s]", msg, maxsplit=1)[0]
    return ValueError(f"--set {owner}.{msg}" if first in {f.name for f in fields(cls)} else f"--set {owner}: {msg}")


def split_settings(
    settings: Mapping[str, Any], plant_model: PlantModel, ctrl_model: ControllerModel, base: Scenario
) -> tuple:
    """Resolve ``name=value`` settings into (plant params, controller params, scenario).

    A name is qualified by its role (``plant.b``, ``controller.kp``, ``scenario.Ts``; a nested
    plant parameter by its path, ``plant.asm1.mu_H``) or unqualified where only one role has
    it. Every value is checked against its declared bounds here, before any work: a refusal
    is one ``ValueError`` line naming the qualified setting, the value and what is allowed."""
    from .core.params import check, with_changes

    table = settable(plant_model, ctrl_model, base)
    out: dict[str, dict] = {o: {} for o in OWNERS}
    given: dict[tuple, str] = {}
    x0 = {}
    for name, value in settings.items():
        if str(name).strip().startswith(_X0_SET):
            state = str(name).strip()[len(_X0_SET) :]
            x0[state] = _x0_value(f"--set {_X0_SET}{state}", value)
            continue
        o, path = _resolve(str(name).strip(), table, plant_model, ctrl_model)
        if (o, path) in given:
            raise ValueError(f"--set {o}.{path}: given twice (as {given[(o, path)]} and {name}); give it once")
        given[(o, path)] = name
        f, default, spec = table[o][path]
        qual = f"--set {o}.{path}"
        v = _coerce(f, value, o, default=default, name=qual)
        check(qual, v, spec, default)
        out[o][path] = v
    defaults = plant_model.controller_defaults(ctrl_model.name)
    try:
        p = with_changes(plant_model.Params, out["plant"])
    except ValueError as exc:
        raise _qualified(exc, "plant", plant_model.Params, bool(out["plant"])) from None
    try:
        c = with_changes(ctrl_model.Params, {**defaults, **out["controller"]})
    except ValueError as exc:
        raise _qualified(exc, "controller", ctrl_model.Params, bool(out["controller"])) from None
    s = replace(base, **out["scenario"])
    if x0:  # the state names are the plant's: checked on it, before any work
        s = replace(s, x0={**s.x0, **x0})
        try:
            s.initial_state(plant_model.system(p))
        except ValueError as exc:
            raise ValueError(f"--set scenario.{exc}") from None
    if out["scenario"]:  # the run's own checks (t_control < duration, ...) before any work too
        try:
            s.run()
            s.sensors()
        except ValueError as exc:
            raise ValueError(f"--set scenario.{exc}") from None
    return p, c, s


def describe(obj) -> dict:
    """A JSON-able dict of a dataclass's fields."""
    d = {}
    for f in fields(obj):
        v = getattr(obj, f.name)
        if isinstance(v, np.ndarray):
            # a recorded signal is data, not a setting: its shape, not its thousands of values
            v = v.tolist() if v.size <= 64 else f"array {' x '.join(map(str, v.shape))}"
        d[f.name] = v
    return d


def simulate(
    plant_name,
    controller: str | None = None,
    seed=0,
    backend: str = "numba",
    scenario: str | Scenario | None = None,
    **settings,
):
    """Simulate a plant (a registered name, a :class:`PlantModel` such as
    :func:`looplab.plants.from_file.load_plant` gives, or a plant object of
    :func:`looplab.plants.lti.from_lti` / :func:`looplab.plants.function.from_function`) under a
    registered controller.

    ``scenario``: one of the plant's named scenarios, or a :class:`Scenario` (default: the
    plant's default). ``settings`` are named plant parameters, controller parameters or
    :class:`Scenario` fields, as ``--set`` takes them: unqualified where one role has the name
    (``looplab.registry.simulate("wood-berry", "pi", kp=(0.4, -0.08))``) or qualified by role
    and path (``**{"plant.k21": 7.0, "controller.kp": (0.4, -0.08), "scenario.duration": 50}``);
    a value outside its declared bounds raises ``ValueError`` before any work.
    Returns the run's result (``metrics``, ``to_pandas()``, ``plot()``)."""
    pm = as_model(plant_name)
    cm = get_controller(controller or pm.default_controller, pm)
    base = scenario if isinstance(scenario, Scenario) else pm.scenario_named(scenario)
    p, c, s = split_settings(settings, pm, cm, base)
    return pm.simulate(p, cm, c, s, seed=seed, backend=backend)
