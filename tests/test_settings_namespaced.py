"""Settings by role: ``--set plant.b=0.1 --set controller.kp=2 --set scenario.Ts=0.01``,
unqualified names where one role has them, the ambiguous ones refused with the qualified
choices, BSM1's nested records by dotted path (``plant.asm1.mu_H``), and every declared
bound checked before any work (one line, exit 2). The parameters are declared once
(:func:`looplab.core.params.param`; a plant function's keyword defaults through
:func:`looplab.plants.function.function_params`).

Expected values are typed from the sources (Table 2 of Varga et al. 2021, Table 2 of Alex et
al. 2008, the Control Tutorials' DC motor) or are the values the test sets; runs use the
interpreted backend and short durations."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from looplab import registry as R
from looplab.core.params import Spec, bounds_of, flatten, param, spec_of, unit_of, validate, with_changes
from looplab.plants.function import from_function, function_params
from pinned import EQ24_SEED1, close_across_machines


# the DC motor of the Control Tutorials for MATLAB and Simulink ("DC Motor Speed"): J = 0.01
# kg m^2, b = 0.1 N m s, K = 0.01 V s/rad, R = 1 ohm, L = 0.5 H; declared once, in the function
def motor(x, u, J=0.01, b=0.1, K=0.01, R=1.0, L=0.5):
    return ((K * x[1] - b * x[0]) / J, (u[0] - R * x[1] - K * x[0]) / L)


MotorParams = function_params(
    motor,
    J=param(unit="kg m^2", gt=0),
    b=param(unit="N m s", ge=0),
    K=param(unit="V s/rad", gt=0),
    R=param(unit="ohm", gt=0),
    L=param(unit="H", gt=0),
)


@R.register_plant
class SettingsMotor(R.PlantModel):
    name = "settings-test-motor"
    summary = "DC motor speed (a test plant of test_settings_namespaced)"
    Params = MotorParams

    def system(self, p):
        return from_function(motor, states=("omega", "i"), inputs=("V",), outputs=("omega",), params=p)

    def scenario(self):
        return R.Scenario(Ts=0.01, duration=0.5, reference={"omega": 1.0}, substeps=4)

    def controller_defaults(self, controller):
        return {"kp": (100.0,), "ki": (200.0,)} if controller in ("pi", "pid") else {}


def _split(plant, controller, **settings):
    pm = R.plant(plant)
    cm = R.get_controller(controller, pm)
    return R.split_settings(settings, pm, cm, pm.scenario())


def _one_line_exit_2(cli, *argv) -> str:
    rc, out, err = cli(*argv)
    assert rc == 2 and out == "" and len(err.strip().splitlines()) == 1, (rc, out, err)
    return err.strip()


# -- the declaration -----------------------------------------------------------------------------


def test_param_keeps_the_default_and_declares_unit_and_bounds():
    @dataclasses.dataclass(frozen=True)
    class P:
        J: float = param(0.01, "kg m^2", gt=0)
        frac: float = param(0.5, ge=0, le=1)
        mode: str = param("a", choices=("a", "b"))
        gains: tuple = param((1.0, 2.0), ge=0)

        def __post_init__(self):
            validate(self)

    f = {x.name: x for x in dataclasses.fields(P)}
    assert P().J == 0.01 and P().gains == (1.0, 2.0)
    assert unit_of(f["J"]) == "kg m^2" and bounds_of(f["J"]) == "> 0"
    assert bounds_of(f["frac"]) == "in [0, 1]" and bounds_of(f["mode"]) == "a, b"
    with pytest.raises(ValueError, match=r"^J=-1: must be a finite number > 0$"):
        P(J=-1)
    with pytest.raises(ValueError, match=r"^frac=1.5: must be a finite number in \[0, 1\]$"):
        P(frac=1.5)
    with pytest.raises(ValueError, match=r"^mode='c': allowed a, b$"):
        P(mode="c")
    with pytest.raises(ValueError, match=r"gains=\(1.0, -2.0\): .*\(each value\)"):
        P(gains=(1.0, -2.0))
    with pytest.raises(ValueError, match=r"J=nan: must be a finite number > 0"):
        P(J=float("nan"))
    assert Spec(lt=3).bounds_text() == "< 3" and Spec(gt=0, lt=1).bounds_text() == "in (0, 1)"


def test_nested_records_by_dotted_path():
    from looplab.plants.bsm1 import BSM1Params
    from looplab.plants.bsm1.params import BSM1_LAYOUT

    p = with_changes(BSM1Params, {"asm1.mu_H": 4.5, "settler.feed_layer": 6})
    assert p.asm1.mu_H == 4.5 and p.asm1.K_S == 10.0 and p.settler.feed_layer == 6 and p.layout == BSM1_LAYOUT
    flat = flatten(BSM1Params())
    assert flat["asm1.mu_H"] == 4.0 and flat["settler.area"] == 1500.0  # Alex et al. 2008 Tables 2, 5
    with pytest.raises(ValueError, match=r"^asm1.mu_H=-1.0: must be a finite number >= 0$"):
        with_changes(BSM1Params, {"asm1.mu_H": -1.0})


def test_a_subclass_with_another_source_keeps_the_declaration():
    from looplab.plants.bldc import ChapterMotorParams
    from looplab.plants.wood_berry import WoodBerryCh07Params

    f = {x.name: x for x in dataclasses.fields(WoodBerryCh07Params)}
    # book ch. 7, Eq. 53: the signs of P12 and P22 changed
    assert WoodBerryCh07Params().k12 == 18.9 and unit_of(f["k12"]) == "mol % per lb/min"
    with pytest.raises(ValueError, match=r"^J=0.0: must be a finite number > 0$"):
        ChapterMotorParams(J=0.0)


def test_a_plant_function_declares_its_parameters_once():
    f = {x.name: x for x in dataclasses.fields(MotorParams)}
    assert list(f) == ["J", "b", "K", "R", "L"] and MotorParams() == MotorParams(J=0.01, b=0.1, K=0.01, R=1.0, L=0.5)
    assert unit_of(f["K"]) == "V s/rad" and spec_of(f["J"]).gt == 0
    with pytest.raises(ValueError, match=r"^J=-1: must be a finite number > 0$"):
        MotorParams(J=-1)
    # the record packs in the function's order, a value by name overriding it
    plant = from_function(motor, ("omega", "i"), ("V",), ("omega",), params=MotorParams(b=0.2), R=2.0)
    assert plant.params.tolist() == [0.01, 0.2, 0.01, 2.0, 0.5]
    with pytest.raises(ValueError, match="the default is the function's"):
        function_params(motor, J=param(0.02, "kg m^2"))
    with pytest.raises(ValueError, match="no parameter 'j'"):
        function_params(motor, j=param(unit="kg m^2"))


# -- --set by role -------------------------------------------------------------------------------


def test_qualified_and_unqualified_names_reach_the_same_fields():
    p, c, s = _split("settings-test-motor", "pi", **{"plant.b": 0.2, "controller.kp": "2", "scenario.Ts": "0.02"})
    assert p.b == 0.2 and c.kp == (2.0,) and s.Ts == 0.02
    assert c.b == (1.0,) and c.ki == (200.0,)  # the PID's set-point weight and the plant's ki untouched
    p, c, s = _split("settings-test-motor", "pi", J="0.02", kp="3")  # one role has each
    assert p.J == 0.02 and p.b == 0.1 and c.kp == (3.0,)
    p, c, s = _split("settings-test-motor", "pi", **{"controller.b": "0.5"})
    assert c.b == (0.5,) and p.b == 0.1


def test_an_ambiguous_name_names_the_qualified_choices(cli):
    err = _one_line_exit_2(cli, "simulate", "settings-test-motor", "--set", "b=0.2", "--backend", "python")
    assert "--set b: ambiguous: plant.b or controller.b" in err
    # the paper's PID-FF has its own period, beside the scenario's
    err = _one_line_exit_2(cli, "simulate", "birotor", "--controller", "pid-ff", "--set", "Ts=0.01")
    assert "--set Ts: ambiguous: controller.Ts or scenario.Ts" in err
    with pytest.raises(ValueError, match=r"ambiguous: plant.asm1.source, plant.layout.source or plant.settler.source"):
        _split("bsm1", "open-loop", source="x")


def test_the_same_setting_twice_and_an_unknown_qualified_one(cli):
    err = _one_line_exit_2(cli, "simulate", "birotor", "--set", "theta=0.03", "--set", "plant.theta=0.04")
    assert "plant.theta: given twice" in err
    err = _one_line_exit_2(cli, "simulate", "birotor", "--set", "plant.lam=2")
    assert "no plant setting 'lam'" in err and "plant.theta" in err


def test_bsm1_nested_parameters_from_the_command_line():
    from looplab.plants.bsm1.params import ASM1_15C, BSM1_LAYOUT

    p, _, _ = _split("bsm1", "open-loop", **{"plant.asm1.mu_H": "4.5"})
    assert p.asm1 == dataclasses.replace(ASM1_15C, mu_H=4.5) and p.layout == BSM1_LAYOUT
    p2, _, _ = _split("bsm1", "open-loop", mu_H="4.5")  # its own name is found in one place
    assert p2 == p
    p3, _, _ = _split("bsm1", "open-loop", **{"plant.layout.kla": "0,0,200,200,84"})
    assert p3.layout.kla == (0.0, 0.0, 200.0, 200.0, 84.0)


def test_bsm1_nested_setting_runs(cli):
    rc, out, err = cli(
        "simulate", "bsm1", "--set", "plant.asm1.mu_H=4.0", "--set", "scenario.duration=0.001",
        "--backend", "python", "--json",
    )  # fmt: skip
    assert rc == 0, err
    assert json.loads(out)["status"] == "ok"


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["birotor", "--set", "plant.theta=-1"], "--set plant.theta=-1.0: must be a finite number > 0"),
        (["birotor", "--set", "theta=-1"], "--set plant.theta=-1.0: must be a finite number > 0"),
        (["birotor", "--set", "controller.lam=0"], "--set controller.lam=0.0: must be a finite number > 0"),
        (["birotor", "--set", "plant.actuator=spring"], "allowed delay, lag, taylor"),
        (["birotor", "--set", "scenario.Ts=0"], "--set scenario.Ts=0.0: must be a finite number > 0"),
        (["settings-test-motor", "--set", "J=-1"], "--set plant.J=-1.0: must be a finite number > 0"),
        (["wood-berry", "--set", "plant.T11=-1"], "T11=-1.0: a time constant must be > 0 min"),
        (
            ["bsm1", "--set", "plant.settler.feed_layer=11"],
            "plant.settler.feed_layer=11: must be a finite number in [1, 10]",
        ),
        (["wood-berry", "--set", "controller.Tf=-1,0"], "controller.Tf=(-1.0, 0.0): must be a finite number >= 0"),
    ],
)
def test_out_of_bounds_is_one_line_exit_2_before_any_work(argv, needle, cli, monkeypatch):
    def no_work(*a, **k):
        raise AssertionError("simulated despite a refused setting")

    monkeypatch.setattr(R.PlantModel, "simulate", no_work)
    monkeypatch.setattr(R.PlantModel, "system", no_work)
    monkeypatch.setattr(type(R.plant(argv[0])), "simulate", no_work)
    monkeypatch.setattr(type(R.plant(argv[0])), "system", no_work)
    err = _one_line_exit_2(cli, "simulate", *argv, "--backend", "python")
    assert needle in err


def test_eq24_with_the_qualified_lambda(cli):
    rc, out, err = cli("simulate", "birotor", "--controller", "ctc", "--set", "controller.lam=2.25", "--json",
                       "--backend", "python")  # fmt: skip
    assert rc == 0, err
    assert close_across_machines(json.loads(out)["iae"], EQ24_SEED1)


# -- the Python API --------------------------------------------------------------------------


def test_python_api_takes_qualified_names():
    res = R.simulate(
        "settings-test-motor",
        "pi",
        backend="python",
        **{"plant.b": 0.2, "controller.b": (0.5,), "controller.kp": 50.0, "scenario.duration": 0.3},
    )
    pm, cm = R.plant("settings-test-motor"), R.get_controller("pi")
    ref = pm.simulate(
        MotorParams(b=0.2),
        cm,
        cm.Params(kp=50.0, ki=(200.0,), b=(0.5,)),
        dataclasses.replace(pm.scenario(), duration=0.3),
        backend="python",
    )
    assert len(res.time) == 30 and np.array_equal(res.signals["omega"], ref.signals["omega"])
    assert res.metrics["iae"] == ref.metrics["iae"] > 0
    with pytest.raises(ValueError, match=r"^--set plant.T11=-1: a time constant must be > 0 min$"):
        R.simulate("wood-berry", "pi", backend="python", **{"plant.T11": -1})


def test_list_reads_the_declared_units_and_bounds(cli):
    rc, out, err = cli("list", "bsm1", "--json")
    assert rc == 0, err
    par = {p["name"]: p for p in json.loads(out)["parameters"]}
    # Alex et al. 2008 Table 2: mu_H = 4.0 1/d; Table 5: the feed layer is 5 of 10
    assert par["asm1.mu_H"]["default"] == 4.0 and par["asm1.mu_H"]["unit"] == "1/d"
    assert par["asm1.mu_H"]["bounds"] == ">= 0" and par["settler.feed_layer"]["bounds"] == "in [1, 10]"
    rc, out, err = cli("list", "settings-test-motor", "--json")
    d = json.loads(out)
    par = {p["name"]: p for p in d["parameters"]}
    assert par["J"] == {"default": 0.01, "unit": "kg m^2", "bounds": "> 0", "description": "", "name": "J"}
    assert d["scenario"]["fields"]["Ts"]["bounds"] == "> 0"
