"""The parts of a board program that are not controller arithmetic.

The program has four layers, in this order in the generated file:

1. the kernels (from :mod:`.kernels`: the simulator's own source);
2. the configuration (numbers from the parameter file and the options);
3. pure logic that runs anywhere (tick arithmetic, the per-period loop around the
   engine's controller frame, the distribution to pulse widths with hard limits, the setpoint parser, a
   quadrature decoder); the tests run it under MicroPython;
4. hardware glue per target (CircuitPython: ``analogio``, ``pwmio``, ``rotaryio``,
   ``supervisor``; MicroPython: ``machine``), imported only inside ``Hardware`` so the
   file imports cleanly without a board.

Why hand-written here: this is the glue around the kernels (sensor calibration, tick
grid, setpoint, distribution to duties); the controller side of a period itself is the
engine's ``controller_frame`` kernel, so the tests can check the board's commands
against a simulation period by period, bit for bit.
"""

from __future__ import annotations

LOGIC = r'''
# ---------------------------------------------------------------------------------------
# pure logic (no hardware): runs under CPython, MicroPython and CircuitPython
# ---------------------------------------------------------------------------------------
class Mat:
    """A row-major matrix that answers m[i, j] (read and write), as the kernels index
    numpy arrays: the controller frame's rows (N_FRAME, one column per output)."""

    def __init__(self, rows, cols, data=None):
        self.cols = cols
        self.data = list(data) if data is not None else [0.0] * (rows * cols)

    def __getitem__(self, ij):
        return self.data[ij[0] * self.cols + ij[1]]

    def __setitem__(self, ij, v):
        self.data[ij[0] * self.cols + ij[1]] = v


class Ticker:
    """Fixed-period deadlines on the integer millisecond clock: each deadline is the last
    one plus the period (never "now + period"), so timing does not drift; a deadline
    missed by whole periods is skipped and counted, keeping the grid."""

    def __init__(self, now, period_ms):
        self.period = period_ms
        self.next = ticks_add(now, period_ms)
        self.overruns = 0

    def wait(self, now_fn, sleep_ms_fn):
        while True:
            d = ticks_diff(self.next, now_fn())
            if d <= 0:
                break
            if d > 1:
                sleep_ms_fn(d - 1)
        late = -ticks_diff(self.next, now_fn())
        missed = 0
        if late >= self.period:
            missed = late // self.period
            self.next = ticks_add(self.next, missed * self.period)
            self.overruns += missed
        self.next = ticks_add(self.next, self.period)
        return missed


def schedule_level(t):
    """Level of the rough setpoint schedule at t (s since the loop started)."""
    v = SCHEDULE[0][1]
    for start, level in SCHEDULE:
        if t >= start - 1e-9:
            v = level
    return v


def parse_setpoint(line):
    """A serial command: ``"20"``, ``"r 20"`` or ``"r=20"`` sets the setpoint (deg),
    ``"stop"`` latches the safe output. Returns (kind, value, error)."""
    text = line.strip()
    if not text:
        return None, None, None
    if text == "stop":
        return "stop", None, None
    if text[0] in "rR" and len(text) > 1 and text[1] in " =":
        text = text[2:].strip()
    try:
        v = float(text)
    except ValueError:
        return None, None, "not a setpoint: %r (send e.g. 'r 20' or 'stop')" % line.strip()
    if not (v == v) or v > SETPOINT_LIMIT or v < -SETPOINT_LIMIT:
        return None, None, "setpoint %r out of range: allowed -%g..%g deg" % (line.strip(), SETPOINT_LIMIT,
                                                                          SETPOINT_LIMIT)
    return "r", v, None


class Quadrature:
    """Incremental encoder from its two phases (Gray code): counts quarter steps, one
    detent is QUAD_PER_DETENT of them."""

    # transition table indexed by (previous state << 2) | new state
    STEP = (0, -1, 1, 0, 1, 0, 0, -1, -1, 0, 0, 1, 0, 1, -1, 0)

    def __init__(self, a=0, b=0):
        self.state = (a << 1) | b
        self.count = 0

    def update(self, a, b):
        new = (a << 1) | b
        self.count += self.STEP[(self.state << 2) | new]
        self.state = new

    @property
    def detents(self):
        q = self.count // QUAD_PER_DETENT if self.count >= 0 else -((-self.count) // QUAD_PER_DETENT)
        return q


def volts_to_angle(volts):
    """Tilt sensor calibration: linear, ANGLE_PER_VOLT deg/V about SENSOR_ZERO_V."""
    return (volts - SENSOR_ZERO_V) * ANGLE_PER_VOLT


def counts_to_volts(mean_counts):
    """16-bit ADC counts at the pin -> volts at the sensor (through the divider)."""
    return mean_counts * ADC_REF_V / 65535.0 * DIVIDER


def pulse_to_duty(pulse):
    """ESC pulse width (s) -> 16-bit PWM duty at PWM_FREQ, clamped to the hard limits."""
    d = int(pulse * PWM_FREQ * 65535.0 + 0.5)
    if d < DUTY_MIN:
        return DUTY_MIN
    if d > DUTY_MAX:
        return DUTY_MAX
    return d


def rotor_duties(u):
    """Fig. 4 distribution of the signed command u (s) to the two ESC duties, with hard
    limits: each rotor's pulse stays in [u_lowest, u_lowest + u_max] above PULSE_BASE.
    The clamp to +-U_MAX is the distribution's domain, a hardware limit; the command's
    saturation is the frame's [U_SAT_MIN, U_SAT_MAX] (the engine's loop limits, inside it)."""
    uc = min(max(u, -U_MAX), U_MAX)
    u1, u2 = distribute(uc, U_LOWEST, U_MAX)
    u1 = min(max(u1, U_LOWEST), U_LOWEST + U_MAX)
    u2 = min(max(u2, U_LOWEST), U_LOWEST + U_MAX)
    return uc, u1, u2, pulse_to_duty(PULSE_BASE + u1), pulse_to_duty(PULSE_BASE + u2)


class Loop:
    """The controller side of each period: the engine's controller frame
    (``controller_frame``, copied above from looplab.engine.frame: the kernel the engine's
    loop and the HIL host call), so the board does the simulator's arithmetic in the
    simulator's order: the rate by difference over the measurement gap, the reference
    (``smoothed_setpoint_ref``: the four-lag smoother fed the rough set point the loop
    writes into its state, the measured angle during the spin-up), the angle limit on the
    MEASUREMENT before commanding, the controller (``CONTROLLER_FRAME``; u = 0 during the
    spin-up: both rotors at u_lowest), saturation to [U_SAT_MIN, U_SAT_MAX]. A measurement
    beyond ANGLE_LIMIT, a non-finite command or ``stop`` latches the safe output u = 0.
    ``k`` is the tick number: a tick whose deadline was overrun is passed to ``skip``, so
    the next rate divides by the time that really passed."""

    def __init__(self):
        self.k = 0
        self.cs = list(CTRL_STATE0)
        self.rs = list(REF_STATE0)
        self.fs = [0.0] * (N_FS + 1)
        frame_reset(self.fs)
        self.fr = Mat(N_FRAME, 1)
        self.ym = [0.0]
        self.vx = [0.0]
        self.vsrc = [-1]  # the rate by difference: no velocity sensor
        self.u = [0.0]
        self.uc = [0.0]
        self.umin = [U_SAT_MIN]
        self.umax = [U_SAT_MAX]
        self.ylim = [ANGLE_LIMIT]
        self.fault = ""

    def skip(self, setpoint):
        """Tick k had no measurement (its deadline was overrun): keep the reference on the
        tick grid; no command."""
        self.rs[SETPOINT_SLOT] = setpoint
        frame_skip(smoothed_setpoint_ref, self.rs, REF_PARAMS, self.fs, self.fr, self.k, TS, self.k >= K_START)
        self.k += 1

    def stop(self, why):
        """Latch the safe output from outside (the serial ``stop``)."""
        if self.fs[FS_FAULT] == FAULT_NONE:
            self.fs[FS_FAULT] = FAULT_STOP
        if not self.fault:
            self.fault = why

    def step(self, y, setpoint):
        """Returns (u saturated, r, v) for the measured angle y and the rough setpoint."""
        k = self.k
        self.k = k + 1
        self.rs[SETPOINT_SLOT] = setpoint
        self.ym[0] = y
        fault = controller_frame(CONTROLLER_FRAME, smoothed_setpoint_ref, self.cs, CTRL_PARAMS, self.rs, REF_PARAMS,
                                 self.fs, self.fr, self.ym, self.vx, self.vsrc, self.u, self.uc, k, TS, k >= K_START,
                                 self.umin, self.umax, self.ylim, 1, 1)
        if fault != FAULT_NONE and not self.fault:
            if fault == FAULT_LIMIT:
                self.fault = "angle %.2f deg beyond +-%g" % (y, ANGLE_LIMIT)
            elif fault == FAULT_COMMAND:
                self.fault = "non-finite command at tick %d" % k
            else:
                self.fault = "stopped"
        return self.uc[0], self.fr[F_R, 0], self.fr[F_V, 0]


class Setpoint:
    """The rough setpoint: the serial link sets it, the knob moves it KNOB_DEG per detent
    from there; or the built-in SCHEDULE when SETPOINT_SOURCE is "schedule"."""

    def __init__(self, detents=0):
        self.base = INITIAL_SETPOINT
        self.detents0 = detents
        self.buf = ""
        self.stop = False

    def feed(self, text, detents):
        """Serial characters; returns an error line or None."""
        err = None
        for ch in text:
            if ch in "\r\n":
                kind, value, e = parse_setpoint(self.buf)
                self.buf = ""
                if kind == "r":
                    self.base = value
                    self.detents0 = detents
                elif kind == "stop":
                    self.stop = True
                elif e:
                    err = e
            elif len(self.buf) < 40:
                self.buf += ch
        return err

    def value(self, t, detents):
        if SETPOINT_SOURCE == "schedule":
            return schedule_level(t)
        v = self.base + KNOB_DEG * (detents - self.detents0)
        return min(max(v, -SETPOINT_LIMIT), SETPOINT_LIMIT)


def log_header():
    return "t_ms,alpha_deg,r_deg,setpoint_deg,u_us,u1_us,u2_us,overruns,fault"


def log_line(t_ms, y, r, sp, uc, u1, u2, overruns, fault):
    return "%d,%.3f,%.3f,%.2f,%.2f,%.2f,%.2f,%d,%s" % (t_ms, y, r, sp, uc * 1e6, u1 * 1e6, u2 * 1e6,
                                                       overruns, fault)


def run(hw, max_ticks=None):
    """Arm the ESCs, then run the loop on the tick grid, streaming the log."""
    duty_off = pulse_to_duty_off()
    hw.write(duty_off, duty_off)
    t0 = hw.now()
    while ticks_diff(hw.now(), t0) < int(ARM_S * 1000):
        hw.sleep_ms(10)
    hw.log(log_header())
    loop = Loop()
    sp = Setpoint(hw.detents())
    ticker = Ticker(hw.now(), TS_MS)
    start = hw.now()
    n = 0
    while max_ticks is None or n < max_ticks:
        missed = ticker.wait(hw.now, hw.sleep_ms)
        y = volts_to_angle(counts_to_volts(hw.read_counts(N_OVERSAMPLE)))
        det = hw.detents()
        err = sp.feed(hw.serial_text(), det)
        if err:
            hw.log("# " + err)
        if sp.stop:
            loop.stop("stop command")
        for _ in range(missed):  # overrun deadlines: ticks without a measurement
            loop.skip(sp.value(loop.k * TS, det))
        target = sp.value(loop.k * TS, det)
        uc, r, v = loop.step(y, target)
        uc, u1, u2, d1, d2 = rotor_duties(uc)
        hw.write(d1, d2)
        if n % LOG_EVERY == 0:
            hw.log(log_line(ticks_diff(hw.now(), start), y, r, target, uc, u1, u2, ticker.overruns, loop.fault))
        n += 1
    return loop, ticker


def pulse_to_duty_off():
    """Duty of the bare PULSE_BASE: the ESCs armed, rotors stopped (below the hard limits)."""
    return int(PULSE_BASE * PWM_FREQ * 65535.0 + 0.5)
'''

TICKS_CIRCUITPYTHON = r'''
# supervisor.ticks_ms() wraps at 2**29; the arithmetic of adafruit_ticks
_TICKS_PERIOD = 1 << 29
_TICKS_MAX = _TICKS_PERIOD - 1
_TICKS_HALF = _TICKS_PERIOD // 2


def ticks_add(ticks, delta):
    return (ticks + delta) % _TICKS_PERIOD


def ticks_diff(t1, t2):
    """Signed t1 - t2 in ms, correct across the wrap."""
    return ((t1 - t2 + _TICKS_HALF) & _TICKS_MAX) - _TICKS_HALF
'''

TICKS_MICROPYTHON = r"""
def ticks_add(ticks, delta):
    return time.ticks_add(ticks, delta)


def ticks_diff(t1, t2):
    return time.ticks_diff(t1, t2)
"""

HARDWARE_CIRCUITPYTHON = r"""
# ---------------------------------------------------------------------------------------
# hardware glue: CircuitPython (tested with stub modules only; flash and check on the rig)
# ---------------------------------------------------------------------------------------
class Hardware:
    def __init__(self):
        import analogio
        import board
        import pwmio
        import supervisor

        self._supervisor = supervisor
        self.adc = analogio.AnalogIn(getattr(board, SENSOR_PIN))
        self.esc1 = pwmio.PWMOut(getattr(board, ESC1_PIN), frequency=int(PWM_FREQ), duty_cycle=0)
        self.esc2 = pwmio.PWMOut(getattr(board, ESC2_PIN), frequency=int(PWM_FREQ), duty_cycle=0)
        self.enc = None
        if KNOB_PINS:
            import rotaryio

            self.enc = rotaryio.IncrementalEncoder(getattr(board, KNOB_PINS[0]), getattr(board, KNOB_PINS[1]))

    def now(self):
        return self._supervisor.ticks_ms()

    def sleep_ms(self, ms):
        time.sleep(ms / 1000)

    def read_counts(self, n):
        acc = 0
        for _ in range(n):
            acc += self.adc.value
        return acc / n

    def write(self, d1, d2):
        self.esc1.duty_cycle = d1
        self.esc2.duty_cycle = d2

    def detents(self):
        # rotaryio counts one per detent on the usual 4-step encoders
        return self.enc.position if self.enc is not None else 0

    def serial_text(self):
        n = self._supervisor.runtime.serial_bytes_available
        return sys.stdin.read(n) if n else ""

    def log(self, line):
        print(line)
"""

HARDWARE_MICROPYTHON = r"""
# ---------------------------------------------------------------------------------------
# hardware glue: MicroPython (tested with stub modules only; flash and check on the rig)
# ---------------------------------------------------------------------------------------
class Hardware:
    def __init__(self):
        import machine
        import select

        self.adc = machine.ADC(machine.Pin(SENSOR_PIN))
        self.esc1 = machine.PWM(machine.Pin(ESC1_PIN), freq=int(PWM_FREQ), duty_u16=0)
        self.esc2 = machine.PWM(machine.Pin(ESC2_PIN), freq=int(PWM_FREQ), duty_u16=0)
        self.quad = None
        if KNOB_PINS:
            self.pa = machine.Pin(KNOB_PINS[0], machine.Pin.IN, machine.Pin.PULL_UP)
            self.pb = machine.Pin(KNOB_PINS[1], machine.Pin.IN, machine.Pin.PULL_UP)
            self.quad = Quadrature(self.pa.value(), self.pb.value())
            handler = self._edge
            self.pa.irq(handler, machine.Pin.IRQ_RISING | machine.Pin.IRQ_FALLING)
            self.pb.irq(handler, machine.Pin.IRQ_RISING | machine.Pin.IRQ_FALLING)
        self.poll = select.poll()
        self.poll.register(sys.stdin, select.POLLIN)

    def _edge(self, pin):
        self.quad.update(self.pa.value(), self.pb.value())

    def now(self):
        return time.ticks_ms()

    def sleep_ms(self, ms):
        time.sleep_ms(ms)

    def read_counts(self, n):
        acc = 0
        for _ in range(n):
            acc += self.adc.read_u16()
        return acc / n

    def write(self, d1, d2):
        self.esc1.duty_u16(d1)
        self.esc2.duty_u16(d2)

    def detents(self):
        return self.quad.detents if self.quad is not None else 0

    def serial_text(self):
        out = ""
        while self.poll.poll(0) and len(out) < 64:
            out += sys.stdin.read(1)
        return out

    def log(self, line):
        print(line)
"""

MAIN = r"""

if __name__ == "__main__":
    run(Hardware())
"""
