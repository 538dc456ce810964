"""The reference builders' refusals at their edges (engine/references.py's mutation run): a
zero amplitude or a negative duration of the smoothed-start chirp, two outputs or none, and a
reference model with more commands than its B has columns, each refused in one line naming
the value. The values just inside are accepted."""

import numpy as np
import pytest

from looplab.engine.references import reference_model, smoothed_start_chirp

TS = 0.016


@pytest.mark.parametrize(
    ("outputs", "duration", "amplitude", "message"),
    [
        (("a",), 10.0, 0.0, r"^chirp duration=10\.0, amplitude=0\.0: both must be > 0$"),
        (("a",), -10.0, 30.0, r"^chirp duration=-10\.0, amplitude=30\.0: both must be > 0$"),
        ((), 10.0, 30.0, r"^chirp with a smoothed start: one output, not 0$"),
        (("a", "b"), 10.0, 30.0, r"^chirp with a smoothed start: one output, not 2$"),
    ],
)
def test_the_smoothed_start_chirp_refuses_its_edges(outputs, duration, amplitude, message):
    with pytest.raises(ValueError, match=message):
        smoothed_start_chirp(outputs, 0.001, 0.57, duration, amplitude, TS)
    ref = smoothed_start_chirp(("a",), 0.001, 0.57, 1e-9, 1e-9, TS)  # just inside: accepted
    assert ref.params[-2:].tolist() == [1e-9, 1e-9]


def test_a_reference_model_refuses_more_commands_than_columns_of_b():
    A, B, C = [[-1.0]], [[1.0]], [[1.0]]
    with pytest.raises(ValueError, match=r"^reference model: 2 command\(s\) for the 1 column\(s\) of B$"):
        reference_model(("y",), A, B, C, [1.0, 2.0], TS)
    with pytest.raises(ValueError, match=r"^reference model: 0 command\(s\) for the 1 column\(s\) of B$"):
        reference_model(("y",), A, B, C, [], TS)
    assert np.isfinite(reference_model(("y",), A, B, C, [1.0], TS).params).all()
