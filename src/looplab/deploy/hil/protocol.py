"""The HIL wire protocol: framing, sequence numbers, CRC and a resynchronising parser.

One frame (all multi-byte fields little-endian; ``docs/hil-protocol.md`` has the table)::

    A5 5A | type u8 | seq u16 | len u8 | payload (len bytes) | crc u16

The CRC is CRC-16/CCITT-FALSE (polynomial 0x1021, initial value 0xFFFF, no reflection,
no final xor; ``binascii.crc_hqx(data, 0xFFFF)``) over ``type .. payload``. Each
direction numbers its frames with its own ``seq`` (mod 2**16), so a receiver sees
duplicates and gaps; the control ``tick`` inside MEASUREMENT and COMMAND ties a command
to the measurement it answers.

Written by hand because the framing is the contract with a microcontroller: no library
frames a serial byte stream this way, and the board side (a few lines of ``struct``)
must be able to match it byte for byte.
"""

from __future__ import annotations

import binascii
import math
import struct
from dataclasses import dataclass

SYNC = b"\xa5\x5a"
VERSION = 1
HEADER = struct.Struct("<2sBHB")  # sync, type, seq, len
CRC = struct.Struct("<H")
OVERHEAD = HEADER.size + CRC.size

# message types
T_HELLO, T_PARAMS, T_MEASUREMENT, T_COMMAND, T_BYE = 0x01, 0x02, 0x10, 0x20, 0x30

# MEASUREMENT flags (about the command of the *previous* tick, as the rig applied it)
MF_CMD_MISSING = 0x01  # no valid command arrived in time: the rig held the last one
MF_RIG_SAFE = 0x02  # the rig applies the safe output (u = 0) on its own
MF_CMD_LATE = 0x04  # a command arrived after its deadline and was discarded
MF_CMD_BAD = 0x08  # a command failed the rig's limit check and was discarded
# PARAMS flags
PF_LOCKSTEP = 0x01  # the rig waits for each command instead of keeping real time
# COMMAND flags
CF_SPINUP = 0x01  # uncontrolled start-up (u = 0 by design)
CF_HOLD = 0x02  # measurement missing: the previous command repeated
CF_SAFE = 0x04  # safe output u = 0 after a lost link or a fault
CF_END = 0x08  # last command of the run


def crc16(data: bytes) -> int:
    """CRC-16/CCITT-FALSE of ``data`` (check value of b"123456789": 0x29B1)."""
    return binascii.crc_hqx(data, 0xFFFF)


@dataclass(frozen=True)
class Hello:
    """host -> rig: start (or re-join) a run of ``n_ticks`` periods of ``ts`` seconds."""

    session: int
    ts: float
    n_ticks: int
    version: int = VERSION
    TYPE = T_HELLO
    FMT = struct.Struct("<BHdI")

    def pack(self) -> bytes:
        return self.FMT.pack(self.version, self.session, self.ts, self.n_ticks)

    @classmethod
    def unpack(cls, b):
        v, s, ts, n = cls.FMT.unpack(b)
        return cls(session=s, ts=ts, n_ticks=n, version=v)


@dataclass(frozen=True)
class Params:
    """rig -> host: the rig's answer to HELLO, with its period and output limits."""

    session: int
    ts: float
    u_lowest: float
    u_max: float
    n_ticks: int
    flags: int = 0
    version: int = VERSION
    TYPE = T_PARAMS
    FMT = struct.Struct("<BHBdddI")

    def pack(self) -> bytes:
        return self.FMT.pack(self.version, self.session, self.flags, self.ts, self.u_lowest, self.u_max, self.n_ticks)

    @classmethod
    def unpack(cls, b):
        v, s, f, ts, ul, um, n = cls.FMT.unpack(b)
        return cls(session=s, ts=ts, u_lowest=ul, u_max=um, n_ticks=n, flags=f, version=v)


@dataclass(frozen=True)
class Measurement:
    """rig -> host, once per tick: measured angle (deg), the true angle where the rig
    knows it (a simulated rig; NaN on hardware) and flags ``MF_*``."""

    tick: int
    alpha: float
    alpha_true: float = math.nan
    flags: int = 0
    TYPE = T_MEASUREMENT
    FMT = struct.Struct("<IddB")

    def pack(self) -> bytes:
        return self.FMT.pack(self.tick, self.alpha, self.alpha_true, self.flags)

    @classmethod
    def unpack(cls, b):
        return cls(*cls.FMT.unpack(b))


@dataclass(frozen=True)
class Command:
    """host -> rig, once per tick: the signed command u (s) and its Fig. 4 split into the
    two rotors' pulse widths u1, u2 (s); flags ``CF_*``."""

    tick: int
    u: float
    u1: float
    u2: float
    flags: int = 0
    TYPE = T_COMMAND
    FMT = struct.Struct("<IdddB")

    def pack(self) -> bytes:
        return self.FMT.pack(self.tick, self.u, self.u1, self.u2, self.flags)

    @classmethod
    def unpack(cls, b):
        return cls(*cls.FMT.unpack(b))


@dataclass(frozen=True)
class Bye:
    """host -> rig: the run is over."""

    TYPE = T_BYE
    FMT = struct.Struct("<")

    def pack(self) -> bytes:
        return b""

    @classmethod
    def unpack(cls, b):
        return cls()


MESSAGES = {m.TYPE: m for m in (Hello, Params, Measurement, Command, Bye)}


def encode(msg, seq: int) -> bytes:
    """One frame carrying ``msg`` with sequence number ``seq`` (taken mod 2**16)."""
    payload = msg.pack()
    body = HEADER.pack(SYNC, msg.TYPE, seq & 0xFFFF, len(payload))[2:] + payload
    return SYNC + body + CRC.pack(crc16(body))


@dataclass(frozen=True)
class Frame:
    """A frame that passed the CRC and decoded: ``raw`` is its exact bytes."""

    type: int
    seq: int
    msg: object
    raw: bytes


class Parser:
    """Streaming frame parser: feed it any bytes, get back the valid frames in order.

    Garbage, truncated frames and frames with a bad CRC are skipped; after a bad
    candidate the search restarts one byte after its sync, so a real frame that a
    false sync swallowed is still found. A header of an unknown type, or whose length
    does not fit its type, is given up at once; one that fits waits for its bytes, so a
    truncated frame can
    hold back the next frame until a longest frame's worth of bytes (40) follows it (a
    length-prefixed stream cannot do better without timing). Counters say what was skipped.
    """

    def __init__(self):
        self._buf = bytearray()
        self.bytes_skipped = 0
        self.crc_errors = 0
        self.malformed = 0  # headers of an unknown type or a length that does not fit it
        self.frames = 0

    def errors(self) -> int:
        return self.crc_errors + self.malformed

    def feed(self, data: bytes) -> list[Frame]:
        self._buf += data
        out = []
        buf = self._buf
        while True:
            i = buf.find(SYNC)
            if i < 0:
                # keep a trailing first sync byte: it may be the start of a frame
                keep = 1 if buf[-1:] == SYNC[:1] else 0
                self.bytes_skipped += len(buf) - keep
                del buf[: len(buf) - keep]
                break
            if i > 0:
                self.bytes_skipped += i
                del buf[:i]
            if len(buf) < HEADER.size:
                break
            _, typ, seq, n = HEADER.unpack_from(buf)
            cls = MESSAGES.get(typ)
            if cls is None or n != cls.FMT.size:
                # a false sync (or a type this version does not know): give it up now
                # rather than wait for the bytes it claims
                self.malformed += 1
                self.bytes_skipped += 1
                del buf[:1]
                continue
            end = HEADER.size + n + CRC.size
            if len(buf) < end:
                break
            body = bytes(buf[2 : HEADER.size + n])
            (crc,) = CRC.unpack_from(buf, HEADER.size + n)
            if crc != crc16(body):
                self.crc_errors += 1
                self.bytes_skipped += 1
                del buf[:1]
                continue
            out.append(Frame(typ, seq, cls.unpack(body[HEADER.size - 2 :]), bytes(buf[:end])))
            self.frames += 1
            del buf[:end]
        return out
