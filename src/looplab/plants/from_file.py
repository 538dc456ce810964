"""A linear plant from a TOML file, for ``looplab simulate plant.toml`` and from Python.

::

    [plant]
    name = "my-column"
    inputs = ["R", "S"]
    outputs = ["xD", "xB"]
    # a transfer matrix: num[i][j], den[i][j], coefficients from the highest power down
    num = [[[12.8], [-18.9]], [[6.6], [-19.4]]]
    den = [[[16.7, 1.0], [21.0, 1.0]], [[10.9, 1.0], [14.4, 1.0]]]
    # or a state space instead: A, B, C, D (lists of rows)
    io_delay = [[1.0, 3.0], [7.0, 3.0]]   # and/or input_delay, output_delay
    dt = 0.0                               # > 0: a discrete system of that sample time
    u_min = [-10.0, -10.0]                 # optional command limits
    u_max = [10.0, 10.0]
    units = { time = "min", xD = "mol %" } # optional

    [scenario]                             # optional: the defaults of a run
    Ts = 1.0
    duration = 100.0
    reference = { xD = 1.0 }

    [controller.pi]                        # optional: default settings per controller
    kp = [0.375, -0.075]
    ki = [0.0452, -0.00318]

Every error names the file and the key.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

from ..registry import PlantModel, Scenario

_PLANT_KEYS = {
    "name",
    "inputs",
    "outputs",
    "num",
    "den",
    "A",
    "B",
    "C",
    "D",
    "io_delay",
    "input_delay",
    "output_delay",
    "dt",
    "u_min",
    "u_max",
    "units",
}


@dataclass(frozen=True)
class NoParams:
    """A plant from a file has its numbers in the file; no named parameters."""


class FilePlant(PlantModel):
    """A :class:`~looplab.registry.PlantModel` read from a TOML file."""

    Params = NoParams

    def __init__(self, path: str | Path):
        self.path = Path(path)
        where = str(self.path)
        try:
            text = self.path.read_bytes().decode("utf-8")
        except FileNotFoundError:
            raise ValueError(f"{where}: no such file") from None
        except IsADirectoryError:
            raise ValueError(f"{where}: is a folder, not a plant file") from None
        except UnicodeDecodeError as exc:
            raise ValueError(f"{where}: not UTF-8 text ({exc.reason} at byte {exc.start})") from None
        try:
            doc = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise ValueError(f"{where}: {exc}") from None
        unknown = sorted(set(doc) - {"plant", "scenario", "controller"})
        if unknown:
            raise ValueError(f"{where}: unknown table [{unknown[0]}] (allowed: plant, scenario, controller)")
        plant = doc.get("plant")
        if not isinstance(plant, dict):
            raise ValueError(f"{where}: needs a [plant] table")
        bad = sorted(set(plant) - _PLANT_KEYS)
        if bad:
            raise ValueError(f"{where}: [plant] {bad[0]}: unknown key (allowed: {', '.join(sorted(_PLANT_KEYS))})")
        self.doc = doc
        self._plant = plant
        self.name = str(plant.get("name", self.path.stem))  # type: ignore[misc]
        self.summary = f"a linear plant from {where}"  # type: ignore[misc]
        self.source = where  # type: ignore[misc]
        self._system = self._build()
        self._scenario = self._read_scenario()

    def _err(self, key: str, msg: str) -> ValueError:
        return ValueError(f"{self.path}: [plant] {key}: {msg}")

    def _build(self):
        import control
        import numpy as np

        from .lti import from_lti

        p = self._plant
        dt = p.get("dt", 0.0)
        if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt >= 0):
            raise self._err("dt", f"{dt!r}: must be a number >= 0")
        try:
            if "num" in p or "den" in p:
                if not ("num" in p and "den" in p):
                    raise self._err("num" if "num" not in p else "den", "a transfer matrix needs both num and den")
                sys = control.tf(p["num"], p["den"], dt if dt else 0)
            elif "A" in p:
                mats = {}
                for k in ("A", "B", "C", "D"):
                    if k not in p:
                        raise self._err(k, "a state space needs A, B, C and D")
                    mats[k] = np.atleast_2d(np.asarray(p[k], dtype=float))
                sys = control.ss(mats["A"], mats["B"], mats["C"], mats["D"], dt if dt else 0)
            else:
                raise self._err("num", "give a transfer matrix (num, den) or a state space (A, B, C, D)")
        except (ValueError, TypeError) as exc:
            # python-control says TypeError of a number that is not one (num = [[["a"]]]), and
            # some of its messages span lines: the whole message, on one line
            if str(exc).startswith(str(self.path)):
                raise
            raise ValueError(f"{self.path}: [plant]: {' '.join(str(exc).split())}") from None
        try:
            return from_lti(
                sys,
                input_delay=p.get("input_delay"),
                output_delay=p.get("output_delay"),
                io_delay=p.get("io_delay"),
                name=self.name,
                inputs=p.get("inputs"),
                outputs=p.get("outputs"),
                u_min=p.get("u_min"),
                u_max=p.get("u_max"),
                units=p.get("units"),
            )
        except ValueError as exc:
            raise ValueError(f"{self.path}: [plant] {' '.join(str(exc).split())}") from None
        except control.ControlMIMONotImplemented:
            # a transfer matrix with one dead time per input is realised as one state space,
            # which python-control does only with slycot: without it, say so in one line
            raise self._err(
                "num", "this transfer matrix needs slycot to be realised (not installed): give A, B, C, D instead"
            ) from None

    def _read_scenario(self) -> Scenario:
        sc = self.doc.get("scenario", {})
        allowed = {f.name for f in fields(Scenario)}
        bad = sorted(set(sc) - allowed)
        if bad:
            raise ValueError(f"{self.path}: [scenario] {bad[0]}: unknown key (allowed: {', '.join(sorted(allowed))})")
        try:
            values: dict[str, Any] = {
                k: (tuple(v) if isinstance(v, list) and k != "reference" else v) for k, v in sc.items()
            }
            return Scenario(**values)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"{self.path}: [scenario] {exc}") from None

    def system(self, params):
        return self._system

    def scenario(self) -> Scenario:
        return self._scenario

    def controller_defaults(self, controller: str) -> dict[str, Any]:
        d = self.doc.get("controller", {}).get(controller, {})
        return {k: (tuple(v) if isinstance(v, list) else v) for k, v in d.items()}


def load_plant(path: str | Path) -> FilePlant:
    """The plant of a TOML file (see the module docstring for the format)."""
    return FilePlant(path)
