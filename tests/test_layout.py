"""Packed vectors read by name (core/layout.py): indices, packing, numba, the board exporter."""

import types
from dataclasses import dataclass

import numpy as np
import pytest

from looplab.core.kernel import closure_digest, compiled, kernel
from looplab.core.layout import entries, is_layout, layout, layout_of, pack, unpack
from looplab.core.params import param
from looplab.deploy.export import NotPortable, kernel_source
from looplab.engine.frame import F_R, F_Y


@dataclass(frozen=True)
class Motor:
    J: float = param(0.01, "kg m^2", gt=0)
    b: float = param(0.1, "N m s", ge=0)
    winding: str = param("copper", choices=("copper", "aluminium", "silver"))
    braked: bool = False
    source: str = "a test"


M = layout_of(Motor, "inv_J", skip=("source",))


@kernel
def motor_deriv(x, u, p, dx):
    """dx = (u - b x) / J with 1/J packed: reads every entry by name, at a lane offset too."""
    dx[0] = (u - p[M.b] * x[0]) * p[M.inv_J] + p[M.winding] + 10.0 * p[M.braked]


@kernel
def lane_read(p, lane):
    return p[lane * len(M) + M.b]


@kernel
def not_an_entry(p):
    return p[M.count(0)]


def test_a_layout_is_its_indices_in_order():
    L = layout("Demo", "kp ki kd")
    assert (L.kp, L.ki, L.kd) == (0, 1, 2) and len(L) == 3 and tuple(L) == (0, 1, 2)
    assert entries(L) == ("kp", "ki", "kd") and is_layout(L)
    assert not is_layout((0, 1, 2)) and entries(layout("Other", ["a", "b"])) == ("a", "b")


@pytest.mark.parametrize(
    "names, message",
    [("", "no entries"), ("a b a", "'a' twice"), ("a 1b", "'1b' is not a plain identifier"), ("_x", "'_x'")],
)
def test_a_bad_layout_is_refused(names, message):
    with pytest.raises(ValueError, match=message):
        layout("Bad", names)


def test_layout_of_follows_the_declaration_then_the_derived_entries():
    assert entries(M) == ("J", "b", "winding", "braked", "inv_J")
    with pytest.raises(TypeError, match=r"field 'source'.*not a number"):
        layout_of(Motor)
    with pytest.raises(ValueError, match="skip names 'R'"):
        layout_of(Motor, skip=("source", "R"))
    with pytest.raises(TypeError, match="not a dataclass"):
        layout_of(dict)


def test_pack_takes_fields_by_name_words_by_their_index_and_refuses_gaps():
    rec = Motor(J=0.02, winding="silver", braked=True)
    p = pack(M, rec, inv_J=50.0)
    assert p.dtype == np.float64 and p.tolist() == [0.02, 0.1, 2.0, 1.0, 50.0]
    assert unpack(M, p) == {"J": 0.02, "b": 0.1, "winding": 2.0, "braked": 1.0, "inv_J": 50.0}
    # a keyword wins over the record's field of the same name
    assert pack(M, rec, b=0.3, inv_J=1.0)[M.b] == 0.3
    with pytest.raises(TypeError, match="no value for entry 'inv_J'"):
        pack(M, rec)
    with pytest.raises(TypeError, match="no entry 'inv_j'"):
        pack(M, rec, inv_J=1.0, inv_j=2.0)
    with pytest.raises(TypeError, match="not a layout"):
        pack((0, 1), rec)
    with pytest.raises(ValueError, match="2 values for 5 entries"):
        unpack(M, [1.0, 2.0])


def test_both_backends_read_the_entries_the_layout_names():
    p = pack(M, Motor(J=0.5, b=0.25, winding="aluminium"), inv_J=2.0)
    expected = (3.0 - 0.25 * 2.0) * 2.0 + 1.0 + 0.0  # by hand, from the values packed above
    for fn in (motor_deriv, compiled(motor_deriv)):
        dx = np.zeros(1)
        fn(np.array([2.0]), 3.0, p, dx)
        assert dx[0] == expected
    lanes = np.concatenate([p, pack(M, Motor(b=0.75), inv_J=1.0)])
    assert lane_read(lanes, 1) == 0.75  # interpreted, len(M) is the tuple's
    # compiled, a layout is its entries alone: len(M) is refused before numba sees it
    with pytest.raises(TypeError, match=r"layout M is used other than as M.<entry> .*N = len\(M\)"):
        compiled(lane_read)


def test_a_reordered_layout_is_another_cache_entry():
    """numba freezes the layout into the binding: the digest that keys the on-disk cache must
    change when the entries' order does, or a cached binding would read the wrong entries."""
    swapped = layout("MotorLayout", ("b", "J", "winding", "braked", "inv_J"))
    same = layout("MotorLayout", entries(M))
    g = dict(motor_deriv.__globals__)

    def with_layout(lay):
        g2 = {**g, "M": lay}
        fn = types.FunctionType(motor_deriv.__code__, g2, "motor_deriv")
        return kernel(fn)

    assert closure_digest([with_layout(same)]) == closure_digest([motor_deriv])
    assert closure_digest([with_layout(swapped)]) != closure_digest([motor_deriv])


def test_the_board_program_reads_entries_as_constants():
    src = kernel_source([motor_deriv])
    for n in ("b", "winding", "braked", "inv_J"):  # the entries the kernel reads, at their indices
        assert f"M_{n} = {getattr(M, n)}\n" in src
    assert "M_J" not in src  # J is packed but not read: no constant for it
    assert "M." not in src and "dx[0] = (u - p[M_b] * x[0]) * p[M_inv_J] + p[M_winding] + 10.0 * p[M_braked]" in src
    ns: dict = {}
    exec(src, ns)
    p = pack(M, Motor(J=0.5, b=0.25, winding="aluminium"), inv_J=2.0)
    dx = [0.0]
    ns["motor_deriv"]([2.0], 3.0, list(p), dx)
    ref = np.zeros(1)
    motor_deriv(np.array([2.0]), 3.0, p, ref)
    assert dx[0] == ref[0]


def test_a_layout_read_other_than_by_entry_is_not_portable():
    with pytest.raises(NotPortable, match=r"layout M is used other than as M.<entry>"):
        kernel_source([not_an_entry])
    with pytest.raises(NotPortable, match=r"N = len\(M\)"):
        kernel_source([lane_read])


# docs/adding-a-controller.md's example, as written there
Q_DOC = layout("PIVector", "kp ki Ts u_min u_max")
S_DOC = layout("PIState", "i")


@kernel
def doc_pi_step(s, p, frame, u):
    e = frame[F_R, 0] - frame[F_Y, 0]
    i = s[S_DOC.i] + p[Q_DOC.ki] * p[Q_DOC.Ts] * e
    u[0] = min(max(p[Q_DOC.kp] * e + i, p[Q_DOC.u_min]), p[Q_DOC.u_max])
    s[S_DOC.i] = i


def test_the_documented_pi_kernel_runs_on_both_backends():
    @dataclass(frozen=True)
    class PIParams:
        kp: float = param(2.0)
        ki: float = param(0.5)

    p = pack(Q_DOC, PIParams(), Ts=0.1, u_min=-1e300, u_max=1.0)
    frame = np.zeros((5, 1))
    frame[F_R, 0], frame[F_Y, 0] = 1.0, 0.75
    for fn in (doc_pi_step, compiled(doc_pi_step)):
        s, u = np.zeros(len(S_DOC)), np.zeros(1)
        fn(s, p, frame, u)
        assert s[0] == 0.5 * 0.1 * 0.25 and u[0] == 2.0 * 0.25 + 0.5 * 0.1 * 0.25
        frame[F_R, 0] = 10.0
        fn(s, p, frame, u)
        assert u[0] == 1.0  # the upper limit
        frame[F_R, 0] = 1.0
