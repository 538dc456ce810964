"""Survivors of the SRM plant's mutation run after its vector was packed through a layout (session 38):
transfer()'s inverter under the "kc" reading (k_c / (1 + T s), DC gain k_c = 45, against the literal
k_c T / (1 + T s)), and the delayed command channel that only the window reading declares (module
docstring: the window's u(t - T) is a plant input channel with dead time T; the other two readings
read u(t) alone, the engine's one undelayed channel per input)."""

from __future__ import annotations

import control as ct
import pytest

from looplab.plants.srm.model import SRMParams, srm_plant

# Sect. 6.1 of the chapter, typed
KC, T, KU, J, B, KW, KN, TW = 45.0, 0.5e-3, 22.45, 1.0, 1.0, 0.05, 1.0, 1.5e-3


@pytest.mark.parametrize(("reading", "inverter_dc"), [("kc", KC), ("literal", KC * T), ("window", KC * T)])
def test_the_speed_transfer_has_the_readings_inverter_gain(reading, inverter_dc):
    gu, gl, gw = SRMParams(inverter=reading).transfer()
    assert ct.dcgain(gu) == pytest.approx(inverter_dc * KU / (B + KW), rel=1e-12)
    # the inverter's pole at -1/T and the mechanics' at -(B + kw)/J, whatever the reading
    assert sorted(ct.poles(gu).real) == pytest.approx(sorted([-1.0 / T, -(B + KW) / J]), rel=1e-12)
    assert ct.dcgain(gl) == pytest.approx(-1.0 / (B + KW), rel=1e-12)
    assert ct.dcgain(gw) == pytest.approx(KN, rel=1e-12)


@pytest.mark.parametrize("reading", ["literal", "kc"])
def test_only_the_window_reading_has_a_delayed_command_channel(reading):
    plant = srm_plant(SRMParams(inverter=reading))
    # one channel per input by default: the command itself, without delay
    assert tuple(plant.channels) == ((0, 0.0),) and tuple(plant.channel_names) == ("u_asr_applied",)
    window = srm_plant(SRMParams(inverter="window"))
    assert tuple(window.channels) == ((0, 0.0), (0, T))
    assert tuple(window.channel_names) == ("u_asr_applied", "u_asr_delayed")
