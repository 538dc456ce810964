"""The rig side of the HIL protocol for a board (MicroPython, CircuitPython, CPython).

Copy this file to the board (``/lib/looplab_hil.py``) next to its own sensor and ESC
code. It uses only what those interpreters have: ``struct``, ``bytes``/``bytearray``,
no dataclasses; the CRC is computed bit by bit because their ``binascii`` lacks
``crc_hqx``. It is a second implementation of ``protocol.py`` on purpose, for the other
end of the wire; ``tests/test_hil_protocol.py`` checks it byte for byte against the
host's (``test_board_codec_matches_the_host_byte_for_byte``) and runs it in a real
MicroPython interpreter (``test_board_codec_in_micropython``).

A board's loop, per period of Ts (integer ticks, see ``docs/hil-protocol.md``)::

    frame = encode(T_MEASUREMENT, seq, (tick, alpha, NAN, flags)); uart.write(frame)
    for typ, seq, values in parser.feed(uart.read() or b""):
        if typ == T_COMMAND: watchdog.offer(values, tick)
    u, u1, u2, flags = watchdog.close(tick)     # the output for this period

with ``watchdog = Watchdog(u_lowest, u_max, distribute)``, ``distribute`` from the
exported program (the simulator's kernel).
"""

import struct

SYNC = b"\xa5\x5a"
T_HELLO = 0x01
T_PARAMS = 0x02
T_MEASUREMENT = 0x10
T_COMMAND = 0x20
T_BYE = 0x30
FORMATS = {T_HELLO: "<BHdI", T_PARAMS: "<BHBdddI", T_MEASUREMENT: "<IddB", T_COMMAND: "<IdddB", T_BYE: "<"}
MF_CMD_MISSING = 0x01
MF_RIG_SAFE = 0x02
MF_CMD_LATE = 0x04
MF_CMD_BAD = 0x08
NAN = float("nan")


def crc16(data, crc=0xFFFF):
    """CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF), bit by bit."""
    for b in data:
        crc ^= b << 8
        for _ in range(8):
            if crc & 0x8000:
                crc = ((crc << 1) ^ 0x1021) & 0xFFFF
            else:
                crc = (crc << 1) & 0xFFFF
    return crc


def encode(typ, seq, values):
    """One frame of type ``typ`` carrying the tuple ``values`` (the type's format)."""
    payload = struct.pack(FORMATS[typ], *values)
    body = struct.pack("<BHB", typ, seq & 0xFFFF, len(payload)) + payload
    return SYNC + body + struct.pack("<H", crc16(body))


class Parser:
    """Streaming parser: ``feed(bytes)`` returns ``[(type, seq, values), ...]``."""

    def __init__(self):
        self.buf = b""
        self.errors = 0

    def feed(self, data):
        buf = self.buf + bytes(data)
        out = []
        while True:
            i = buf.find(SYNC)
            if i < 0:
                buf = buf[-1:] if buf[-1:] == SYNC[:1] else b""
                break
            buf = buf[i:]
            if len(buf) < 6:
                break
            typ, seq, n = struct.unpack_from("<BHB", buf, 2)
            fmt = FORMATS.get(typ)
            if fmt is None or n != struct.calcsize(fmt):  # a false sync: give it up now
                self.errors += 1
                buf = buf[1:]
                continue
            end = 6 + n + 2
            if len(buf) < end:
                break
            if struct.unpack_from("<H", buf, 6 + n)[0] != crc16(buf[2 : 6 + n]):
                self.errors += 1
                buf = buf[1:]
                continue
            out.append((typ, seq, struct.unpack_from(fmt, buf, 6)))
            buf = buf[end:]
        self.buf = buf
        return out


class Watchdog:
    """The board's output decision per tick: the host's command if it came in time and
    passed the limits, else hold once, then the safe output u = 0 (both rotors idle).

    ``distribute`` is the Fig. 4 signal distribution: the simulator's kernel
    ``looplab.plants.birotor.model.distribute``, which the exported board program carries
    (``looplab export``); it is passed in so that the board never holds a retyped copy.
    """

    def __init__(self, u_lowest, u_max, distribute, hold=1):
        self.distribute = distribute
        self.u_lowest = u_lowest
        self.u_max = u_max
        self.hold = hold
        self.cmds = {}
        self.missed = 0
        self.last = 0.0
        self.flags = 0

    def offer(self, values, current_tick):
        """A COMMAND's values ``(tick, u, u1, u2, flags)`` arriving during ``current_tick``."""
        tick, u, u1, u2 = values[0], values[1], values[2], values[3]
        if tick < current_tick:
            self.flags |= MF_CMD_LATE
            return
        e1, e2 = self.distribute(u, self.u_lowest, self.u_max) if abs(u) <= self.u_max else (-1.0, -1.0)
        if u != u or abs(e1 - u1) > 1e-12 or abs(e2 - u2) > 1e-12 or tick > current_tick + 4:
            self.flags |= MF_CMD_BAD
            return
        if tick not in self.cmds:
            self.cmds[tick] = u

    def close(self, tick):
        """The output ``(u, u1, u2, flags)`` for ``tick``; flags go in the next MEASUREMENT."""
        u = self.cmds.pop(tick, None)
        for k in [k for k in self.cmds if k < tick]:
            del self.cmds[k]
        if u is None:
            self.missed += 1
            self.flags |= MF_CMD_MISSING
            if self.missed > self.hold:
                u = 0.0
                self.flags |= MF_RIG_SAFE
            else:
                u = self.last
        else:
            self.missed = 0
        self.last = u
        u1, u2 = self.distribute(u, self.u_lowest, self.u_max)
        flags = self.flags
        self.flags = 0
        return u, u1, u2, flags
