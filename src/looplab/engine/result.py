"""Trace files and metrics views of the general engine's results
(:class:`~looplab.engine.mimo.SystemResult`, the one result type): CSV headers with units,
and the metrics of a loop with one output and one input in a flat dict."""

from __future__ import annotations

import os
import re
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import pandas as pd  # no type stubs here: its DataFrame is Any to mypy

    from .mimo import SystemResult

#: ``"alpha [deg]"`` -> name ``alpha``, unit ``deg`` (the axis-label style of the plots)
_UNIT_HEADER = re.compile(r"^\s*(?P<name>.*?\S)\s*\[(?P<unit>[^\[\]]*)\]\s*$")


def column_header(name: str, unit: str | None) -> str:
    """A CSV column header with its unit, as the plots label their axes: ``"alpha [deg]"``;
    the bare name where the unit is unknown (``""``) or none."""
    return f"{name} [{unit}]" if unit else name


def split_header(header: str) -> tuple[str, str | None]:
    """``"alpha [deg]"`` -> ``("alpha", "deg")``; a header without a unit -> ``(header, None)``."""
    m = _UNIT_HEADER.match(header)
    return (m["name"], m["unit"].strip()) if m else (header.strip(), None)


def write_trace_csv(result: SystemResult | pd.DataFrame, path: str | os.PathLike[str]) -> None:
    """Write ``result.to_pandas()`` (a :class:`~looplab.engine.mimo.SystemResult`; or a
    DataFrame indexed by time, units in ``attrs["units"]``) as CSV, each column header carrying
    its unit (``time [s]``, ``alpha [deg]``; :func:`column_header`). :func:`read_trace_csv`
    reads it back with the bare names and ``attrs["units"]``."""
    df: pd.DataFrame = result.to_pandas() if hasattr(result, "to_pandas") else result
    units = df.attrs.get("units", {})
    df = df.copy()
    df.index.name = column_header(df.index.name or "time", units.get(df.index.name or "time", ""))
    df.columns = [column_header(c, units.get(c, "")) for c in df.columns]
    df.to_csv(path)


def read_trace_csv(path: str | os.PathLike[str]) -> pd.DataFrame:
    """A trace CSV (:func:`write_trace_csv`, or one with bare headers) as a DataFrame indexed
    by ``time``, the columns by their bare names; ``df.attrs["units"]`` maps each to the unit
    its header gave (``""`` where none)."""
    import pandas as pd

    df = pd.read_csv(path)
    parts = [split_header(str(c)) for c in df.columns]
    names = [n for n, _ in parts]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ValueError(f"{path}: column {dup[0]!r} appears twice (with different units)")
    df.columns = names
    if "time" not in names:
        raise ValueError(f"{path}: no column 'time'; header has {', '.join(map(str, df.columns))}")
    units = {n: (u or "") for n, u in parts}
    df = df.set_index("time")
    df.attrs["units"] = units
    return df


def siso_metrics(m: Mapping[str, Any]) -> dict[str, float | str | None]:
    """A general-engine metrics dict (:attr:`looplab.engine.mimo.SystemResult.metrics`) of a loop
    with one output and one input as one flat dict: the output's error metrics, the input's
    saturation and total variation (``saturated_fraction``, ``total_variation_u``), ``status``
    (``"ok"`` or ``"diverged"``: a command that is not finite counts as diverged) and ``t_stop``."""
    ok = m["status"] == "ok"
    (o,) = m["outputs"].values()
    (u,) = m["inputs"].values()
    return {
        "iae": o["iae"],
        "ise": o["ise"],
        "itae": o["itae"],
        "max_abs_error": o["max_abs_error"],
        "saturated_fraction": u["saturated_fraction"] if ok else None,
        "total_variation_u": u["total_variation"] if ok else None,
        "iae_control": o["iae_control"],
        "status": "ok" if ok else "diverged",
        "t_stop": m["t_stop"],
    }
