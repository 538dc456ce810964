"""Bring your own nonlinear plant: its derivative as a plain Python function.

::

    def tanks(x, u, a1=0.07, a2=0.05, g=981.0):       # named parameters with defaults
        q1 = a1 * math.sqrt(2.0 * g * max(x[0], 0.0))
        q2 = a2 * math.sqrt(2.0 * g * max(x[1], 0.0))
        return (u[0] - q1, q1 - q2)

    plant = from_function(tanks, states=("h1", "h2"), inputs=("q",), outputs=("h2",))

The function takes the state ``x``, the (delayed) inputs ``u`` and, if it has an
argument named ``w``, the disturbance inputs; its keyword parameters are the plant's
named parameters. It returns the derivative as a tuple (or the next state for
``kind="discrete"``). Outputs are states by name unless an ``output(x, u, **params)``
function is given. Written in the subset numba compiles (plain arithmetic, ``math``), it
runs on both backends; looplab generates the kernels around it and packs the parameters.

The keyword defaults are the parameters' one declaration. :func:`function_params` makes
the registry's parameter record from them (units and bounds added by name), and
``from_function(..., params=record)`` reads a record back by name::

    TankParams = function_params(tanks, a1=param(unit="cm^2", gt=0), g=param(unit="cm/s^2", gt=0))
    plant = from_function(tanks, ..., params=TankParams(a1=0.08))
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Sequence
from dataclasses import fields, is_dataclass
from typing import Any

import numpy as np

from ..core.kernel import declare_user_function, is_kernel, kernel
from ..core.params import function_params, param
from ..engine.system import SystemPlant


def _params_of(fn: Callable, skip: Sequence[str]) -> list[tuple[str, float]]:
    out = []
    for name, prm in inspect.signature(fn).parameters.items():
        if name in skip:
            continue
        if prm.default is inspect.Parameter.empty:
            raise ValueError(f"{fn.__name__}: parameter {name!r} needs a default value (its nominal value)")
        out.append((name, float(prm.default)))
    return out


def _generate(fn: Callable, head: str, call_args: str, n: int, target: str, gname: str):
    """A kernel ``def gname(head): v = F(call_args); target[i] = v[i]`` around ``fn``."""
    if not is_kernel(fn):
        kernel(fn)
    lines = [f"def {gname}({head}):", f"    v = F({call_args})"]
    lines += [f"    {target}[{i}] = v[{i}]" for i in range(n)]
    g: dict[str, Any] = {"F": fn, "__name__": fn.__module__}  # the exec'd module's namespace
    exec(compile("\n".join(lines) + "\n", inspect.getfile(fn), "exec"), g)
    return kernel(g[gname])


def from_function(
    f: Callable,
    states: Sequence[str],
    inputs: Sequence[str],
    outputs: Sequence[str],
    output: Callable | None = None,
    x0=None,
    disturbances: Sequence[str] = (),
    name: str | None = None,
    units: dict | None = None,
    u_min=None,
    u_max=None,
    input_delay=None,
    kind: str = "continuous",
    sample_time: float = 0.0,
    params=None,
    **overrides,
) -> SystemPlant:
    """A :class:`~looplab.engine.system.SystemPlant` from a plain derivative function.

    ``params``: a parameter record (a dataclass instance, such as one of
    ``function_params(f)``) whose fields are ``f``'s parameters by name; ``overrides`` change
    the function's default parameter values (and the record's) by name; ``input_delay``
    is a dead time per input (s, fractional allowed)."""
    given = dict(overrides)  # by name: the record's values, then the keyword overrides
    if params is not None:
        if not is_dataclass(params) or isinstance(params, type):
            raise TypeError(f"params: a parameter record (e.g. function_params({f.__name__})()), got {params!r}")
        given = {**{fl.name: getattr(params, fl.name) for fl in fields(params)}, **given}
    states, inputs, outputs = tuple(states), tuple(inputs), tuple(outputs)
    argnames = list(inspect.signature(f).parameters)
    has_w = "w" in argnames
    if argnames[:2] != ["x", "u"]:
        raise ValueError(f"{f.__name__}: the first two arguments must be x and u, got {argnames[:2]}")
    plist = _params_of(f, ("x", "u", "w"))
    names = [n for n, _ in plist]
    unknown = sorted(set(given) - set(names))
    if unknown:
        raise ValueError(f"{f.__name__}: no parameter {unknown[0]!r} (parameters: {', '.join(names) or 'none'})")
    values = np.array([float(given.get(n, v)) for n, v in plist])
    if not np.isfinite(values).all():
        bad = names[int(np.flatnonzero(~np.isfinite(values))[0])]
        raise ValueError(f"{f.__name__}: parameter {bad}={given.get(bad)!r} must be finite")
    pargs = ", ".join(f"p[{i}]" for i in range(len(names)))
    wargs = "w, " if has_w else ""
    deriv = _generate(
        f, "x, uc, w, p, dx", f"x, uc, {wargs}{pargs}".rstrip(", "), len(states), "dx", f"{f.__name__}__deriv"
    )
    # compiled alone before a loop around it: a function numba cannot compile fails in a second
    declare_user_function(deriv, f, "aa" + ("a" if has_w else "") + "f" * len(names))
    if output is None:
        missing = [o for o in outputs if o not in states]
        if missing:
            raise ValueError(f"output {missing[0]!r} is not a state: give output=FUNCTION(x, u, ...)")
        idx = [states.index(o) for o in outputs]
        src = "def _output(x, uc, p, y):\n" + "".join(f"    y[{i}] = x[{j}]\n" for i, j in enumerate(idx))
        g: dict[str, Any] = {"__name__": f.__module__}  # the exec'd module's namespace
        exec(compile(src, inspect.getfile(f), "exec"), g)
        out_k = kernel(g["_output"])
        state_names, outputs_decl = states, outputs
    else:
        oargs = list(inspect.signature(output).parameters)
        if oargs[:2] != ["x", "u"]:
            raise ValueError(f"{output.__name__}: the first two arguments must be x and u")
        onames = [n for n, _ in _params_of(output, ("x", "u"))]
        if onames != names[: len(onames)]:
            raise ValueError(
                f"{output.__name__}: its parameters must be the first ones of {f.__name__} "
                f"({', '.join(names)}), in order"
            )
        oargs_s = ", ".join(f"p[{i}]" for i in range(len(onames)))
        out_k = _generate(
            output, "x, uc, p, y", f"x, uc, {oargs_s}".rstrip(", "), len(outputs), "y", f"{output.__name__}__output"
        )
        declare_user_function(out_k, output, "aa" + "f" * len(onames))
        state_names, outputs_decl = states, outputs
    nu = len(inputs)
    din = np.zeros(nu) if input_delay is None else np.broadcast_to(np.asarray(input_delay, dtype=float), (nu,))
    return SystemPlant(
        deriv,
        out_k,
        values,
        np.zeros(len(states)) if x0 is None else np.asarray(x0, dtype=float),
        state_names,
        inputs,
        outputs_decl,
        disturbances=tuple(disturbances),
        channels=tuple((j, float(din[j])) for j in range(nu)),
        u_min=() if u_min is None else u_min,
        u_max=() if u_max is None else u_max,
        kind=kind,
        sample_time=sample_time,
        name=name or f.__name__,
        units=units or {},
    )


__all__ = ["from_function", "function_params", "param"]
