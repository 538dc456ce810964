"""Exported board programs in a real MicroPython interpreter (the npm WebAssembly port
under Node.js, installed by ``make test``): the controller step equals CPython's, the
board loop equals the simulator's, and the glue runs on stub hardware modules."""

import binascii
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from looplab.deploy.export import ExportSpec, generate
from looplab.deploy.export.micropython import find_port, run_micropython
from looplab.deploy.export.replay import STEP_REPLAY, load_program
from looplab.plants.birotor.setup import BirotorScenario
from looplab.plants.birotor.system import general_engine_run

ROOT = Path(__file__).resolve().parents[1]
#: the general engine's traces the controller step reads: y, v, r, r', r''
STEP_INPUTS = ("alpha_meas", "alpha_meas_rate", "alpha_ref", "alpha_ref_d", "alpha_ref_dd")


def simulate(s, seed):
    """The general engine's run of ``s`` (interpreted)."""
    return general_engine_run(s, seed=seed, backend="python")


@pytest.fixture(scope="module")
def micropython():
    if shutil.which("node") is None or shutil.which("npm") is None:
        pytest.skip("Node.js/npm are not installed: the MicroPython (WebAssembly) tests need them")
    if find_port() is None:  # pytest run without `make test`: install the pinned port now
        proc = subprocess.run(["npm", "ci", "--no-audit", "--no-fund"], cwd=ROOT, capture_output=True, text=True)
        assert proc.returncode == 0 and find_port() is not None, f"npm ci failed: {proc.stderr[-500:]}"
    return run_micropython


def _hex(rows) -> str:
    return binascii.hexlify(np.ascontiguousarray(rows, dtype="<f8").tobytes()).decode()


def _unhex(text) -> np.ndarray:
    return np.frombuffer(binascii.unhexlify(text.strip()), dtype="<f8")


@pytest.mark.parametrize("controller, lam", [("ctc", 2.75), ("pid-ff", 2.25)])
def test_controller_step_equals_cpython(micropython, controller, lam):
    """A recorded 85 s input trace (y, v, r, r', r'' per period from a looplab simulation)
    through the exported controller step: MicroPython's outputs equal CPython's to 1e-9
    (relative to the largest command), and CPython's equal the engine's where unsaturated."""
    s = BirotorScenario(controller=controller, lam=lam)
    res = simulate(s, seed=1)
    k0 = int(np.ceil(s.t_control / s.period - 1e-9))  # the engine's first controlled period
    rows = np.column_stack([res[n][k0:] for n in STEP_INPUTS])
    src = generate(ExportSpec(controller=controller, lam=lam))
    ns = load_program(src)
    st = list(ns["CTRL_STATE0"])
    u_cpy = np.array([ns["CONTROLLER_STEP"](st, ns["CTRL_PARAMS"], *map(float, r)) for r in rows])
    out = micropython(STEP_REPLAY, files={"/lib/prog.py": src, "/trace.hex": _hex(rows)})
    u_mpy = _unhex(out)
    assert len(u_mpy) == len(rows) > 4000
    err = np.max(np.abs(u_mpy - u_cpy)) / np.max(np.abs(u_cpy))
    assert err <= 1e-9, err
    free = np.abs(u_cpy) < s.plant.u_max
    np.testing.assert_array_equal(u_cpy[free], res["u"][k0:][free])


LOOP_REPLAY = """
import prog, struct, binascii
raw = binascii.unhexlify(open('/y.hex').read())
loop = prog.Loop()
out = []
for i in range(len(raw) // 8):
    y = struct.unpack_from('<d', raw, 8 * i)[0]
    u, r, v = loop.step(y, prog.schedule_level(loop.k * prog.TS))
    out.append(struct.pack('<d', u))
print(binascii.hexlify(b''.join(out)).decode())
"""


def test_board_loop_in_micropython_equals_the_engine(micropython):
    """The whole per-period logic (the engine's controller frame: spin-up, smoother, rate,
    saturation) in MicroPython, fed the general engine's measured angles, issues the
    engine's saturated commands bit for bit."""
    s = BirotorScenario(controller="ctc", lam=2.25, duration=40.0, metric_window=(5.0, 40.0))
    res = simulate(s, seed=2)
    src = generate(ExportSpec(lam=2.25, setpoint="schedule"))
    u = _unhex(micropython(LOOP_REPLAY, files={"/lib/prog.py": src, "/y.hex": _hex(res["alpha_meas"])}))
    np.testing.assert_array_equal(u, res["u"])
    assert np.all(u[:313] == 0.0) and u[313] != 0.0  # 5 s spin-up: ticks 0..312


def test_programs_compile_under_micropython(micropython):
    files, code = {}, ["import sys"]
    for target in ("circuitpython", "micropython"):
        for controller in ("ctc", "pid-ff"):
            name = f"p_{target}_{controller.replace('-', '_')}"
            files[f"/lib/{name}.py"] = generate(ExportSpec(target=target, controller=controller))
            code.append(f"import {name}; print('{name}', {name}.TS_MS, {name}.K_START, {name}.rotor_duties(1e-4)[3:])")
    out = micropython("\n".join(code), files=files).splitlines()
    assert out == [
        f"p_{t}_{c} {ms} {ks} (4030, 3703)"
        for t in ("circuitpython", "micropython")
        for c, ms, ks in (("ctc", 16, 313), ("pid_ff", 8, 625))
    ]


CIRCUITPYTHON_STUBS = {
    "/lib/stub_hw.py": """
clock = [0]
writes = []
class AnalogIn:
    value = 0
    def __init__(self, pin):
        self.pin = pin
class PWMOut:
    def __init__(self, pin, frequency, duty_cycle):
        self.pin = pin
        self.frequency = frequency
        self.duty_cycle = duty_cycle
class IncrementalEncoder:
    def __init__(self, a, b):
        self.position = 0
class _Runtime:
    serial_bytes_available = 0
runtime = _Runtime()
def ticks_ms():
    clock[0] += 1
    return clock[0] % (1 << 29)
A0 = 'A0'
D2 = 'D2'
D3 = 'D3'
D5 = 'D5'
D6 = 'D6'
""",
}

CIRCUITPYTHON_RUN = """
import sys
import stub_hw
for name in ('board', 'analogio', 'pwmio', 'rotaryio', 'supervisor'):
    sys.modules[name] = stub_hw
stub_hw.clock[0] = (1 << 29) - 4000   # the tick counter wraps during the run
import prog
hw = prog.Hardware()
# 10 deg on the sensor: volts = 2.5 + 10/36 at the sensor, / divider at the pin
hw.adc.value = int((2.5 + 10.0 / 36.0) / prog.DIVIDER / prog.ADC_REF_V * 65535 + 0.5)
def sleep_ms(ms):
    stub_hw.clock[0] += ms
hw.sleep_ms = sleep_ms
orig_write = hw.write
def write(d1, d2):
    orig_write(d1, d2)
    stub_hw.writes.append((hw.esc1.duty_cycle, hw.esc2.duty_cycle))
hw.write = write
feed = {400: 'r 20\\n', 450: 'bogus\\n', 500: 'r 5'}
n = [0]
def serial_text():
    n[0] += 1
    return feed.get(n[0], '')
hw.serial_text = serial_text
loop, ticker = prog.run(hw, max_ticks=600)
print('writes', len(stub_hw.writes), stub_hw.writes[0], min(min(w) for w in stub_hw.writes[1:]),
      max(max(w) for w in stub_hw.writes[1:]), prog.DUTY_MIN, prog.DUTY_MAX, prog.pulse_to_duty_off())
print('fault', repr(loop.fault), 'overruns', ticker.overruns)
"""


def _log_rows(lines):
    return [l.split(",") for l in lines if l and l[0].isdigit()]


def test_circuitpython_glue_on_stub_hardware(micropython):
    src = generate(ExportSpec(target="circuitpython", lam=2.75))
    out = micropython(CIRCUITPYTHON_RUN, files={**CIRCUITPYTHON_STUBS, "/lib/prog.py": src}).splitlines()
    assert out[0] == "t_ms,alpha_deg,r_deg,setpoint_deg,u_us,u1_us,u2_us,overruns,fault"
    rows = _log_rows(out)
    assert len(rows) == 600
    t = np.array([int(r[0]) for r in rows])
    assert np.all(np.diff(t) == 16)  # on the 16 ms grid, across the wrap of the 2**29 ms counter
    alpha = np.array([float(r[1]) for r in rows])
    assert np.allclose(alpha, 10.0, atol=0.01)  # the calibration reads the stub's 10 deg back
    u1, u2 = np.array([float(r[5]) for r in rows]), np.array([float(r[6]) for r in rows])
    spin = 313  # ticks of the 5 s spin-up
    assert np.all(u1[:spin] == 130.0) and np.all(u2[:spin] == 130.0)  # both rotors at u_lowest
    # after it one rotor idles and the other works, within the hard limits; the static
    # feedforward at 10 deg (F > 0) drives rotor 1 first, and the 20 deg setpoint of the
    # serial link (above the 10 deg held) keeps it there at the end
    assert np.all(np.minimum(u1, u2) == 130.0) and np.all(np.maximum(u1, u2) <= 730.0)
    assert u1[spin] > 130.0 and u1[-1] > 130.0 and u2[-1] == 130.0
    sp = np.array([float(r[3]) for r in rows])
    assert sp[398] == 0.0 and sp[400] == 20.0 and sp[-1] == 20.0  # 'r 5' lacks its newline: not applied
    assert any(l.startswith("# not a setpoint: 'bogus'") for l in out)
    writes = next(l for l in out if l.startswith("writes")).split(" ", 1)[1]
    assert writes.startswith("601 (3277, 3277)")  # armed at the bare 1 ms pulse first
    vals = writes.replace("(", " ").replace(")", " ").replace(",", " ").split()
    lo, hi, dmin, dmax = int(vals[3]), int(vals[4]), int(vals[5]), int(vals[6])
    assert dmin <= lo and hi <= dmax
    assert "fault ''" in out[-1] and out[-1].endswith("overruns 0")


MICROPYTHON_STUBS = {
    "/lib/stub_machine.py": """
handlers = []
class Pin:
    IN = 0
    PULL_UP = 1
    IRQ_RISING = 1
    IRQ_FALLING = 2
    def __init__(self, name, mode=None, pull=None):
        self.name = name
        self.v = 0
    def value(self):
        return self.v
    def irq(self, handler, trigger):
        handlers.append((self, handler))
class ADC:
    counts = 0
    def __init__(self, pin):
        pass
    def read_u16(self):
        return ADC.counts
class PWM:
    def __init__(self, pin, freq, duty_u16):
        self.freq = freq
        self.d = duty_u16
    def duty_u16(self, d):
        self.d = d
""",
    "/lib/stub_select.py": """
POLLIN = 1
class _Poll:
    def register(self, f, m):
        pass
    def poll(self, t):
        return []
def poll():
    return _Poll()
""",
}

MICROPYTHON_RUN = """
import sys, time
import stub_machine, stub_select
sys.modules['machine'] = stub_machine
sys.modules['select'] = stub_select
import prog
hw = prog.Hardware()
stub_machine.ADC.counts = int(prog.SENSOR_ZERO_V / prog.DIVIDER / prog.ADC_REF_V * 65535 + 0.5)  # 0 deg
clock = [time.ticks_ms()]
def now():
    clock[0] = time.ticks_add(clock[0], 1)
    return clock[0]
def sleep_ms(ms):
    clock[0] = time.ticks_add(clock[0], ms)
hw.now = now
hw.sleep_ms = sleep_ms
pa, pb = hw.pa, hw.pb
def turn(seq):  # edges through the pins' interrupt handler
    for a, b in seq:
        pa.v, pb.v = a, b
        stub_machine.handlers[0][1](pa)
turn(((1, 0), (1, 1), (0, 1), (0, 0)) * 3)  # three detents before the loop starts
print('detents', hw.detents())
orig_read = hw.read_counts
reads = [0]
def read_counts(n):
    reads[0] += 1
    if reads[0] == 10:  # during tick 10: two detents the other way
        turn(((0, 1), (1, 1), (1, 0), (0, 0)) * 2)
    return orig_read(n)
hw.read_counts = read_counts
loop, ticker = prog.run(hw, max_ticks=20)
print('esc', hw.esc1.d, hw.esc2.d, prog.DUTY_MIN)
"""


def test_micropython_glue_on_stub_hardware(micropython):
    src = generate(ExportSpec(target="micropython", lam=2.75))
    out = micropython(MICROPYTHON_RUN, files={**MICROPYTHON_STUBS, "/lib/prog.py": src}).splitlines()
    assert out[0] == "detents 3"
    rows = _log_rows(out)
    assert len(rows) == 20
    assert all(abs(float(r[1])) < 0.01 for r in rows)  # 0 deg read back
    # turns before the loop set the knob's zero; two detents back during tick 10: -4 deg
    sp = [float(r[3]) for r in rows]
    assert sp[:9] == [0.0] * 9 and sp[9:] == [-4.0] * 11
    assert out[-1] == "esc {0} {0} {0}".format(load_program(src)["DUTY_MIN"])  # spin-up: both at u_lowest
