"""Units in ``--save-trace`` CSV files (issue 16): each column header carries its unit in the
plots' style (``alpha [deg]``), the trace reads back to the same bits with its units, and the
package's readers of such files (identification's rig log, the ``step:`` plant of the tuning
rules) take the unit headers."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from looplab.cli.main import main
from looplab.engine.result import column_header, read_trace_csv, split_header, write_trace_csv
from looplab.identification.csvdata import read_rig_csv
from looplab.plants.birotor.setup import BirotorScenario, simulate, trace_frame

SHORT = ("--duration", "8", "--backend", "python")


@pytest.mark.parametrize(
    "header, parts",
    [
        ("alpha [deg]", ("alpha", "deg")),
        ("time [s]", ("time", "s")),
        ("xD [mol %]", ("xD", "mol %")),
        ("R->xD [lb/min]", ("R->xD", "lb/min")),
        ("ref_dd [deg/s^2]", ("ref_dd", "deg/s^2")),
        ("x00_0", ("x00_0", None)),
        (" alpha ", ("alpha", None)),
        ("[deg]", ("[deg]", None)),  # a unit alone is not a name
    ],
)
def test_split_header(header, parts):
    assert split_header(header) == parts
    if parts[1] is not None:
        assert column_header(*parts) == header.strip()


def test_bare_name_where_the_unit_is_unknown():
    assert column_header("x00_0", "") == "x00_0" and column_header("x", None) == "x"


def test_birotor_trace_has_units_and_reads_back_the_same_bits(tmp_path, capsys):
    trace = tmp_path / "t.csv"
    assert main(["birotor", "simulate", "--seed", "1", *SHORT, "--save-trace", str(trace)]) == 0
    capsys.readouterr()
    header = trace.read_text().splitlines()[0].split(",")
    assert header[:2] == ["time [s]", "ref [deg]"]
    assert {"y [deg]", "u [s]", "alpha [deg]", "alpha_dot [deg/s]", "disturbance [N m]"} <= set(header)
    r = simulate(BirotorScenario(duration=8.0), seed=1, backend="python")
    df = read_trace_csv(trace)
    ref = trace_frame(r)  # the flagship's single-output layout
    assert list(df.columns) == list(ref.columns)
    np.testing.assert_array_equal(df.index.to_numpy(), ref.index.to_numpy())
    np.testing.assert_array_equal(df.to_numpy(), ref.to_numpy())  # bit for bit
    assert df.attrs["units"] == ref.attrs["units"]


def test_general_engine_trace_has_units(tmp_path, capsys):
    trace = tmp_path / "wb.csv"
    assert (
        main(
            [
                "simulate",
                "wood-berry",
                "--controller",
                "pi",
                "--set",
                "duration=30",
                "--backend",
                "python",
                "--save-trace",
                str(trace),
            ]
        )
        == 0
    )
    capsys.readouterr()
    header = trace.read_text().splitlines()[0].split(",")
    assert header[0] == "time [min]" and {"xD [mol %]", "xB [mol %]", "R [lb/min]", "S [lb/min]"} <= set(header)
    df = read_trace_csv(trace)
    assert df.attrs["units"]["xD"] == "mol %" and {"xD", "xB", "R", "S", "xD_ref"} <= set(df.columns)


def test_a_saved_birotor_trace_is_a_rig_log(tmp_path):
    r = simulate(BirotorScenario(duration=6.0), seed=2, backend="python")
    path = tmp_path / "t.csv"
    write_trace_csv(r, path)
    data = read_rig_csv(path)
    np.testing.assert_array_equal(data.alpha, r.signals["alpha"])
    np.testing.assert_array_equal(data.u, r.signals["u"])
    np.testing.assert_array_equal(data.time, r.time)


def test_a_rig_log_in_the_wrong_unit_is_refused(tmp_path):
    path = tmp_path / "rad.csv"
    t = np.arange(20) * 0.016
    pd.DataFrame({"time [s]": t, "u [s]": 0 * t, "alpha [rad]": 0.01 * t}).to_csv(path, index=False)
    with pytest.raises(ValueError, match=r"'alpha \[rad\]' \(alpha\) is in 'rad'; a rig log needs alpha in 'deg'"):
        read_rig_csv(path)
    # the bare header is still read, and a header named in full by --columns too
    pd.DataFrame({"time": t, "u": 0 * t, "alpha": t}).to_csv(path, index=False)
    assert len(read_rig_csv(path)) == 20
    pd.DataFrame({"time [s]": t, "u [s]": 0 * t, "angle [rad]": t}).to_csv(path, index=False)
    assert len(read_rig_csv(path, columns={"alpha": "angle [rad]"})) == 20


def test_step_plant_from_a_trace_with_units(tmp_path):
    from looplab.tuning.pid_rules import parse_plant

    t = np.linspace(0.0, 20.0, 401)
    y = 2.0 * (1.0 - np.exp(-np.clip(t - 1.0, 0.0, None) / 3.0))
    bare, united = tmp_path / "bare.csv", tmp_path / "units.csv"
    pd.DataFrame({"time": t, "y": y}).to_csv(bare, index=False)
    pd.DataFrame({"time [s]": t, "y [deg]": y}).to_csv(united, index=False)
    a, b = parse_plant(f"step: {bare}"), parse_plant(f"step: {united}")
    assert (a.num, a.den, a.delay) == (b.num, b.den, b.delay)
    assert a.delay == pytest.approx(1.0, abs=0.1)


def test_duplicate_names_and_no_time_are_refused(tmp_path):
    p = tmp_path / "d.csv"
    p.write_text("time [s],y [deg],y [rad]\n0,1,2\n")
    with pytest.raises(ValueError, match="column 'y' appears twice"):
        read_trace_csv(p)
    p.write_text("t [s],y [deg]\n0,1\n")
    with pytest.raises(ValueError, match="no column 'time'"):
        read_trace_csv(p)
