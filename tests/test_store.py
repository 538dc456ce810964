"""The runs store: round trips, the CLI, Eq. 24 from the trace, and atomic saves
(exceptions and SIGKILL between every step leave no listed half-record)."""

import json
import subprocess
import sys
import textwrap

import numpy as np
import pandas as pd
import pytest

from looplab.cli.main import main
from looplab.plants.birotor.setup import BirotorScenario, simulate
from looplab.store import RunStore, save_result
from looplab.store import runs as runs_mod

SC = BirotorScenario(duration=10.0, metric_window=(5.0, 10.0))


@pytest.fixture(scope="module")
def sims():
    return simulate(SC, seed=1), simulate(SC.replace(lam=1.75), seed=1)


def cli(capsys, *argv):
    rc = main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def test_save_and_load_round_trip(tmp_path, sims):
    st = RunStore(tmp_path)
    rid = save_result(sims[0], store=st, params=SC.plant)
    df, rec = st.load(rid)
    pd.testing.assert_frame_equal(df, sims[0].to_pandas().reset_index())
    assert rec["kind"] == "simulation" and rec["controller"] == "ctc" and rec["seed"] == 1
    assert rec["iae"] == sims[0].metrics["iae"]
    assert rec["meta"]["parameters"]["theta"] == SC.plant.theta
    assert rec["meta"]["looplab_version"] == rec["looplab_version"]
    assert "git_rev" in rec["meta"]
    assert [r["id"] for r in st.list()] == [rid] and st.orphans() == []
    assert st.get(rid[:17])["id"] == rid  # a unique prefix


def test_cli_list_show_export_and_env_store(tmp_path, sims, capsys, monkeypatch):
    monkeypatch.setenv("LOOPLAB_STORE", str(tmp_path))
    rid = save_result(sims[0])
    assert (tmp_path / "runs.sqlite").is_file() and (tmp_path / "runs" / f"{rid}.parquet").is_file()
    rc, out, _ = cli(capsys, "runs", "list", "--json")
    assert rc == 0 and [r["id"] for r in json.loads(out)["runs"]] == [rid]
    rc, out, _ = cli(capsys, "runs", "show", rid)
    assert rc == 0 and f"{sims[0].metrics['iae']:.3f}" in out
    csv = tmp_path / "trace.csv"
    rc, _, _ = cli(capsys, "runs", "export", rid, "-o", str(csv))
    back = pd.read_csv(csv)
    np.testing.assert_allclose(back["alpha"], sims[0]["alpha"], rtol=1e-15)
    rc, _, err = cli(capsys, "runs", "show", "nope")
    assert rc == 2 and err.count("\n") == 1 and "run 'nope': not in the store" in err


def test_compare_recomputes_eq24_from_the_traces(tmp_path, sims, capsys):
    st = RunStore(tmp_path)
    a, b = (save_result(r, store=st) for r in sims)
    png = tmp_path / "fig8.png"
    rc, out, _ = cli(
        capsys, "compare", a, b, "--store", str(tmp_path), "--window", "5,10", "--plot", str(png), "--json"
    )
    d = json.loads(out)
    assert rc == 0 and png.stat().st_size > 10_000
    # the engine streams Eq. 24 during the run; the store recomputes it from the trace
    assert d["a"]["iae_trace"] == pytest.approx(sims[0].metrics["iae"], rel=1e-12)
    assert d["b"]["iae_trace"] == pytest.approx(sims[1].metrics["iae"], rel=1e-12)
    assert d["iae_difference"] == pytest.approx(sims[0].metrics["iae"] - sims[1].metrics["iae"], rel=1e-9)
    assert d["rms_angle_difference"] > 0
    rc, out, _ = cli(capsys, "compare", a, a, "--store", str(tmp_path), "--window", "5,10", "--json")
    assert json.loads(out)["rms_angle_difference"] == 0.0


def test_hil_run_is_stored_with_its_event_log(tmp_path):
    from looplab.cli.rig_birotor import host_case, virtual_rig
    from looplab.deploy.hil.bench import run_in_process
    from looplab.deploy.hil.host import HostCore
    from looplab.deploy.hil.transport import FaultPlan

    res, _, _ = run_in_process(
        HostCore(host_case(SC)), virtual_rig(seed=1), to_host=FaultPlan(drop=0.05, seed=3, start_at=0.1)
    )
    st = RunStore(tmp_path)
    rec = st.get(save_result(res, kind="hil", store=st))
    assert rec["kind"] == "hil" and rec["status"] == "degraded"
    assert sum(e["event"] == "measurement_missing" for e in rec["events"]) == res.metrics["ticks_missing"] > 0


def test_an_exception_in_either_step_leaves_nothing(tmp_path, sims, monkeypatch):
    st = RunStore(tmp_path)
    keep = save_result(sims[0], store=st)

    def boom(*a, **k):
        raise RuntimeError("injected")

    monkeypatch.setattr(RunStore, "_insert", boom)
    with pytest.raises(RuntimeError):
        save_result(sims[1], store=st)
    monkeypatch.undo()
    monkeypatch.setattr(runs_mod.os, "replace", boom)
    with pytest.raises(RuntimeError):
        save_result(sims[1], store=st)
    monkeypatch.undo()
    assert [r["id"] for r in st.list()] == [keep]
    assert st.orphans() == [] and sorted(p.name for p in st.traces.iterdir()) == [f"{keep}.parquet"]


KILLER = textwrap.dedent("""
    import os, signal, sys
    from looplab.plants.birotor.setup import BirotorScenario, simulate
    from looplab.store import RunStore, save_result
    from looplab.store import runs as R
    where = sys.argv[2]
    st = RunStore(sys.argv[1])
    die = lambda *a, **k: os.kill(os.getpid(), signal.SIGKILL)
    if where == "fsync":          # trace written to the temporary file, not yet renamed
        R.os.fsync = die
    elif where == "before_row":   # trace renamed into place, index row not written
        R.RunStore._insert = die
    elif where == "in_transaction":  # row inserted, transaction not committed
        def insert(self, row):
            con = self._connect()
            con.execute("BEGIN")
            con.execute(f"INSERT INTO runs ({', '.join(R.COLUMNS)}) VALUES ({', '.join('?' * len(R.COLUMNS))})",
                        [row[c] for c in R.COLUMNS])
            die()
        R.RunStore._insert = insert
    save_result(simulate(BirotorScenario(duration=6.0), seed=2), store=st)
""")


@pytest.mark.parametrize("where", ["fsync", "before_row", "in_transaction"])
def test_a_save_killed_midway_leaves_no_listed_record(tmp_path, sims, capsys, where):
    st = RunStore(tmp_path)
    keep = save_result(sims[0], store=st)
    proc = subprocess.run([sys.executable, "-c", KILLER, str(tmp_path), where], capture_output=True, timeout=120)
    assert proc.returncode == -9, proc.stderr.decode()[-500:]
    rc, out, _ = cli(capsys, "runs", "list", "--store", str(tmp_path), "--json")
    listed = json.loads(out)
    assert rc == 0 and [r["id"] for r in listed["runs"]] == [keep]
    assert all(r["trace_present"] for r in listed["runs"])
    assert len(listed["orphans"]) == 1  # the file of the interrupted save, not listed as a run
    rc, out, _ = cli(capsys, "runs", "gc", "--store", str(tmp_path))
    assert st.orphans() == []
    st.load(keep)  # the earlier run is intact
    again = save_result(sims[1], store=st)  # and the store still takes new runs
    assert {r["id"] for r in st.list()} == {keep, again}


def test_a_trace_changed_on_disk_is_refused(tmp_path, sims):
    st = RunStore(tmp_path)
    rid = save_result(sims[0], store=st)
    path = st.traces / f"{rid}.parquet"
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 1
    path.write_bytes(bytes(data))
    with pytest.raises(ValueError, match="checksum"):
        st.load(rid)


def test_bad_kind_is_one_clear_error(tmp_path, sims):
    with pytest.raises(ValueError, match="kind='sim': allowed simulation, hil, rig"):
        save_result(sims[0], kind="sim", store=tmp_path)


def board_log(path, res, drop=(), fault_from=None):
    """A log in the board program's format (docs/rig.md) made from a simulation."""
    lines = ["# looplab board log", "t_ms,alpha_deg,r_deg,setpoint_deg,u_us,u1_us,u2_us,overruns,fault"]
    from looplab.plants.birotor.model import TABLE2, distribute

    for k, t in enumerate(res.time):
        if k in drop:
            continue
        u = res["u"][k]
        u1, u2 = distribute(u, TABLE2.u_lowest, TABLE2.u_max)
        fault = "stop command" if fault_from is not None and t >= fault_from else ""
        lines.append(
            f"{round(t * 1000)},{res['alpha_meas'][k]:.3f},{res['alpha_ref'][k]:.3f},{0.0:.2f},"
            f"{u * 1e6:.2f},{u1 * 1e6:.2f},{u2 * 1e6:.2f},0,{fault}"
        )
    path.write_text("\n".join(lines) + "\n")
    return path


def test_a_board_log_is_imported_as_a_rig_run_and_compared(tmp_path, sims, capsys):
    from looplab.store.rig_log import read_board_log

    st = RunStore(tmp_path)
    sim_id = save_result(sims[0], store=st)
    log = board_log(tmp_path / "board.csv", sims[0])
    rc, out, _ = cli(
        capsys,
        "runs",
        "import",
        str(log),
        "--controller",
        "ctc",
        "--lambda",
        "2.25",
        "--window",
        "5,10",
        "--store",
        str(tmp_path),
        "--json",
    )
    rid = json.loads(out)["run_id"]
    rec = st.get(rid)
    df = read_board_log(log)
    expect = np.sum(np.abs(df["ref"] - df["y_meas"])[(df["time"] >= 5 - 1e-9) & (df["time"] < 10 - 1e-9)]) * 0.016
    assert rc == 0 and rec["kind"] == "rig" and rec["iae"] == pytest.approx(expect, rel=1e-9)
    # against the simulation's own Eq. 24 on its measured angle (the log rounds to 1e-3 deg)
    from looplab.analysis.metrics import iae

    sim_meas = iae(sims[0].time, sims[0]["alpha_ref"] - sims[0]["alpha_meas"], 5.0, 10.0)
    assert abs(rec["iae"] - sim_meas) < 5 * 1e-3
    rc, out, _ = cli(capsys, "compare", sim_id, rid, "--window", "5,10", "--store", str(tmp_path), "--json")
    d = json.loads(out)
    assert d["b"]["angle"] == "y_meas" and d["a"]["angle"] == "y"
    assert d["rms_angle_difference"] == pytest.approx(0.5053, rel=0.15)  # the sensor noise, sigma


def test_a_log_with_skipped_deadlines_weighs_each_sample_by_its_interval(tmp_path, sims):
    from looplab.store.rig_log import log_run

    full = log_run(board_log(tmp_path / "a.csv", sims[0]), window=(5.0, 10.0))[1]["iae"]
    gaps = log_run(board_log(tmp_path / "b.csv", sims[0], drop=set(range(350, 600, 7))), window=(5.0, 10.0))[1]["iae"]
    assert gaps == pytest.approx(full, rel=0.02) and gaps != full


@pytest.mark.parametrize(
    "edit, msg",
    [
        (lambda L: [L[0], L[1].replace("u1_us,", ""), *L[2:]], "header lacks column(s) u1_us"),
        (lambda L: [*L[:5], L[3], *L[5:]], "b.csv:6: t_ms=16 does not increase (previous 32)"),
        (
            lambda L: [*L[:4], L[4].replace(L[4].split(",")[1], "abc", 1), *L[5:]],
            "b.csv:5: alpha_deg='abc' is not a number",
        ),
        (lambda L: [*L[:4], L[4].replace(L[4].split(",")[2], "nan", 1), *L[5:]], "b.csv:5: r_deg='nan' is not finite"),
        (lambda L: L[:2], "needs at least 2 data lines, found 0"),
    ],
)
def test_bad_board_logs_name_the_line_and_field(tmp_path, sims, edit, msg):
    from looplab.store.rig_log import read_board_log

    log = board_log(tmp_path / "b.csv", sims[0])
    log.write_text("\n".join(edit(log.read_text().splitlines())) + "\n")
    with pytest.raises(ValueError) as err:
        read_board_log(log)
    assert msg in str(err.value)


def test_a_faulted_log_has_no_eq24(tmp_path, sims):
    from looplab.store.rig_log import log_run

    _, m = log_run(board_log(tmp_path / "f.csv", sims[0], fault_from=8.0), window=(5.0, 10.0))
    assert m["iae"] is None and m["status"] == "fault: stop command" and m["iae_partial"] > 0


def test_birotor_simulate_save(tmp_path, capsys):
    rc, out, _ = cli(
        capsys, "birotor", "simulate", "--seed", "1", "--duration", "10", "--save", "--store", str(tmp_path), "--json"
    )
    d = json.loads(out)
    df, rec = RunStore(tmp_path).load(d["run_id"])
    sim = simulate(BirotorScenario(duration=10.0, metric_window=(5.0, 10.0)), seed=1)
    assert rc == 0 and rec["iae"] == pytest.approx(d["iae_5_85"], rel=1e-12)
    np.testing.assert_allclose(df["y"], sim["alpha"], rtol=1e-9, atol=1e-12)  # the CLI runs the numba backend
    assert rec["meta"]["parameters"]["theta"] == BirotorScenario().plant.theta
