"""``looplab sweep PLANT --scheduler``: the sweep on a Dask cluster prints the local sweep's numbers."""

import json

import pytest

pytest.importorskip("distributed")

# the sweep, shortened (20 s of the column instead of 100) and with sensor noise, so that
# each of the 200 seeds gives its own numbers and a run out of place would change the sd
SWEEP = (
    "sweep",
    "wood-berry",
    "--vary",
    "kp=0.375,-0.075;0.3,-0.06",
    "--seeds",
    "200",
    "--set",
    "duration=20",
    "--set",
    "sigma=0.01",
)


def test_sweep_on_a_local_cluster_equals_the_local_sweep(cli_json):
    here = cli_json(*SWEEP)
    there = cli_json(*SWEEP, "--scheduler", "local")  # a LocalCluster: 2 workers, 1 thread each
    assert there["rows"] == here["rows"]  # means and sds of 200 runs per point, bit for bit
    assert (there["scheduler"], here["scheduler"]) == ("local", None)
    assert there["runs"] == 400
    assert all(r["diverged"] == 0 and r["iae_sd"] > 0 for r in here["rows"])


@pytest.mark.parametrize("address", ["nowhere", "tcp://host", "tcp://host:port", "http://host:8786"])
def test_a_bad_scheduler_is_one_line_before_any_work(cli, address):
    rc, out, err = cli(*SWEEP, "--scheduler", address, "--json")
    assert rc == 2 and out == ""
    rec = json.loads(err)
    assert (rec["field"], rec["value"]) == ("scheduler", address)
    assert rec["error"].startswith(f"--scheduler={address!r}: allowed 'local' or an address like tcp://host:8786")
    rc, out, err = cli(*SWEEP, "--scheduler", address)
    assert rc == 2 and len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_reproduce_refuses_a_bad_scheduler_in_one_line(cli):
    rc, out, err = cli("reproduce", "birotor", "--quick", "--scheduler", "tcp://nowhere")
    assert rc == 2 and out == ""
    assert err.strip() == (
        "looplab: error: --scheduler='tcp://nowhere': allowed 'local' or an address like tcp://host:8786 "
        "(schemes: tcp, tls, ws, wss, inproc, ucx)"
    )
