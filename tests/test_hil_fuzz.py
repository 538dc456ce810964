"""The frame parser under hypothesis: arbitrary bytes, truncations and bit flips never
crash it, and it never returns a frame whose CRC is wrong."""

import struct

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from looplab.deploy.hil import protocol as P
from test_hil_protocol import crc16_bitwise

SETTINGS = settings(max_examples=300, derandomize=True, deadline=None, suppress_health_check=[HealthCheck.too_slow])

f64 = st.floats(allow_nan=False, width=64)
messages = st.one_of(
    st.builds(P.Measurement, st.integers(0, 2**32 - 1), f64, f64, st.integers(0, 255)),
    st.builds(P.Command, st.integers(0, 2**32 - 1), f64, f64, f64, st.integers(0, 255)),
    st.builds(P.Hello, st.integers(0, 2**16 - 1), f64, st.integers(0, 2**32 - 1)),
    st.just(P.Bye()),
)
frames = st.tuples(messages, st.integers(0, 2**16 - 1)).map(lambda ms: P.encode(*ms))


def check_frames(out):
    for fr in out:
        raw = fr.raw
        assert raw[:2] == P.SYNC
        n = raw[5]
        assert len(raw) == 8 + n
        assert struct.unpack("<H", raw[-2:])[0] == crc16_bitwise(raw[2:-2])
        assert P.encode(fr.msg, fr.seq) == raw


@SETTINGS
@given(st.binary(max_size=600), st.integers(1, 64))
def test_arbitrary_bytes_never_crash_nor_give_bad_frames(data, chunk):
    p = P.Parser()
    for i in range(0, len(data), chunk):
        check_frames(p.feed(data[i : i + chunk]))


@SETTINGS
@given(
    st.lists(st.tuples(st.binary(max_size=40).map(lambda b: b.replace(b"\xa5", b"")), frames), max_size=8),
    st.integers(1, 50),
)
def test_every_frame_between_garbage_is_recovered(parts, chunk):
    # garbage without the sync byte cannot forge a frame, so every frame must come out
    stream = b"".join(g + f for g, f in parts)
    p = P.Parser()
    out = []
    for i in range(0, len(stream), chunk):
        out += p.feed(stream[i : i + chunk])
    check_frames(out)
    assert [fr.raw for fr in out] == [f for _, f in parts]


@SETTINGS
@given(frames, frames, frames, st.data())
def test_truncated_frame_then_whole_ones(first, second, third, data):
    # a truncated header may claim bytes of the next frame: that frame comes out once
    # the stream goes on by a longest frame's length, never a frame with a bad CRC
    cut = data.draw(st.integers(0, len(first) - 1))
    longest = P.OVERHEAD + max(m.FMT.size for m in P.MESSAGES.values())
    more = third * (longest // len(third) + 1)
    out = P.Parser().feed(first[:cut] + second + more)
    check_frames(out)
    assert second in [fr.raw for fr in out]


@SETTINGS
@given(frames, st.data())
def test_bit_flips_are_never_accepted(frame, data):
    n = data.draw(st.integers(1, 3))
    # outside the length byte: CRC-16/CCITT has Hamming distance 4 at these lengths,
    # so 1 to 3 flipped bits are always detected
    positions = [i for i in range(8 * len(frame)) if i // 8 != 5]
    bits = data.draw(st.lists(st.sampled_from(positions), min_size=n, max_size=n, unique=True))
    b = bytearray(frame)
    for bit in bits:
        b[bit // 8] ^= 1 << (bit % 8)
    assert P.Parser().feed(bytes(b)) == []


@SETTINGS
@given(frames, st.integers(0, 7))
def test_a_flipped_length_byte_gives_no_bad_frame(frame, bit):
    b = bytearray(frame)
    b[5] ^= 1 << bit
    check_frames(P.Parser().feed(bytes(b) + b"\x00" * 70))
