"""The FPID's state vector is its seven named entries and its FLC's work buffer, no more.

That vector is what the engine keeps per lane, what ``SystemResult.final_controller_state``
returns and what an exported board program allocates (its ``S`` list): on a microcontroller
every float of it is RAM. The reference is a hand count of the fuzzy engine's documented work
layout (controllers/fuzzy/engine.py and FuzzySystem.pack: inputs, outputs, scaled inputs, input
memberships, rule firings, output cuts, crossings) for the chapter's FLC (2 inputs of 7 terms,
3 outputs of 7 terms, 49 rules), and the FPID's state layout ``i d ep on kp ki kd`` (7).
"""

from __future__ import annotations

import re

import pytest

from looplab import registry as R
from looplab.controllers.fpid import FPIDParams, fpid
from looplab.deploy.export.generic import generate_generic

#: the work buffer by hand: 2 inputs + 3 outputs + 2 scaled inputs + (7 + 7) memberships
#: + 49 firings + 7 cuts (the most terms of an output) + the crossings, the most a cut can make
#: with one output's sampled terms: one per monotone run of each term's samples.
#: grid step 0.01: the two end terms fall (or rise) once, the five inside rise and fall: 12.
#: grid step 0.6 (the grid -0.6, 0, 0.6): only ZO, sampled (0, 1, 0), rises and falls: 8.
WORK = {0.01: 2 + 3 + 2 + 14 + 49 + 7 + 12, 0.6: 2 + 3 + 2 + 14 + 49 + 7 + 8}
N_NAMED = 7  # i, d, ep, on, kp, ki, kd


@pytest.mark.parametrize("grid_step", sorted(WORK))
@pytest.mark.parametrize("fuzzy", [True, False])
def test_the_state_is_the_named_entries_and_the_flc_work(grid_step, fuzzy):
    pm = R.plant("srm")
    plant = pm.system(pm.params())
    params = FPIDParams(grid_step=grid_step, fuzzy=fuzzy)
    # the fuzzy system's own declaration (controllers/fuzzy/system.py) agrees with the hand count
    assert params.flc().work_size() == WORK[grid_step]
    ctrl = fpid(params, 0.001, plant)
    assert len(ctrl.state0) == N_NAMED + WORK[grid_step]


def test_the_board_program_allocates_that_state():
    pm = R.plant("srm")
    plant = pm.system(pm.params())
    ctrl = fpid(FPIDParams(), 0.001, plant)
    src = generate_generic(plant, ctrl, [100.0] * len(plant.outputs))
    m = re.search(r'^S = \[float\(x\) for x in "([^"]*)"\.split\(","\)\]', src, re.MULTILINE)
    assert m is not None
    assert len(m.group(1).split(",")) == N_NAMED + WORK[0.01]
