"""Scenario schema: defaults, strict validation, overrides, JSON Schema."""

import pytest

from jtfsim import scenario
from jtfsim.errors import JtfsimError


def test_defaults_are_design_md_values():
    s = scenario.from_dict({})
    # docs/model.md §2 default table
    assert s.plant.rotor.inertia == 0.2 and s.plant.rotor.damping == 0.5
    assert s.plant.sensor.stiffness == 2.0e5 and s.plant.sensor.damping == 8.0
    assert s.actuator.time_constant_s == 0.0015 and s.actuator.delay_s == 0.0005
    assert (s.controller.pid.kp, s.controller.pid.ki, s.controller.pid.kd) == (789.6, 4961.0, 25.13)
    assert s.controller.rate_hz == 1000


def test_resolved_scenario_round_trips():
    s = scenario.from_dict(
        {"plant": {"link": {"load_inertia": 1.9}}, "controller": {"torque_feedback": {"gain": 0.8}}}
    )
    again = scenario.from_dict(s.to_dict())
    assert again == s and again.digest() == s.digest()


@pytest.mark.parametrize(
    ("link", "radius", "inertia"),
    [
        # docs/model.md §2: 0.7 / 1.9 kg m^2 <-> payload radius about 0.312 / 0.514 m
        ({"load_inertia": 0.7}, 0.312, 0.7),
        ({"load_inertia": 1.9}, 0.514, 1.9),
        ({"payload_radius": 0.514}, 0.514, 1.9),
    ],
)
def test_payload_placement(link, radius, inertia):
    s = scenario.from_dict({"plant": {"link": link}})
    assert s.plant.link.radius == pytest.approx(radius, abs=1e-3)
    assert s.plant.link.inertia == pytest.approx(inertia, rel=2e-3)


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ({"foo": 1}, r"^foo: unknown key"),
        ({"plant": {"rotor": {"inertai": 1}}}, r"^plant\.rotor\.inertai: unknown key"),
        (
            {"plant": {"rotor": {"inertia": -1}}},
            r"^plant\.rotor\.inertia: .*greater than or equal to 0\.000001",
        ),
        (
            {"plant": {"link": {"load_inertia": 1e-4}}},
            r"plant\.link: load_inertia = 0\.0001 .* below .* payload_inertia",
        ),
        ({"plant": {"link": {"load_inertia": 1, "payload_radius": 0.3}}}, r"not both"),
        ({"actuator": {"delay_s": "soon"}}, r"^actuator\.delay_s: .*valid number"),
        (
            {"controller": {"torque_feedback": "bogus"}},
            r"^controller\.torque_feedback: 'bogus' is not an accepted form .*none, unity",
        ),
        (
            {"controller": {"torque_feedback": {"gian": 1}}},
            r"^controller\.torque_feedback: expected none, unity",
        ),
        ({"controller": {"torque_feedback": {"num": [1, 0, 0], "den": [1, 1]}}}, r"not proper"),
        ({"controller": {"pid": {"derivative_filter_hz": 600}}}, r"derivative_filter_hz = 600.* Nyquist"),
        ({"reference": {"type": "triangle"}}, r"^reference: type must be one of"),
        ({"reference": {"type": "sine", "amp": 1}}, r"^reference\.amp: unknown key"),
        ({"disturbance": {"type": "noise", "bandwidth_hz": 800}}, r"bandwidth_hz = 800.* Nyquist"),
        ({"duration_s": 0}, r"^duration_s: .*greater than 0"),
        ({"seed": -3}, r"^seed: "),
    ],
)
def test_bad_input_names_the_field(data, message):
    with pytest.raises(JtfsimError, match=message) as info:
        scenario.from_dict(data)
    assert "\n" not in str(info.value)


def test_overrides_parse_yaml_values():
    data = scenario.apply_overrides(
        {"plant": {"link": {"load_inertia": 0.7}}},
        [
            "plant.link.load_inertia=1.9",
            "controller.torque_feedback={gain: 0.5}",
            "seed=11",
        ],
    )
    s = scenario.from_dict(data)
    assert s.plant.link.load_inertia == 1.9
    assert s.controller.torque_feedback == scenario.Gain(gain=0.5)
    assert s.seed == 11


def test_override_without_equals_is_an_error():
    with pytest.raises(JtfsimError, match="expected key.path=value"):
        scenario.apply_overrides({}, ["plant.link.load_inertia"])


def test_json_schema_lists_the_sections():
    schema = scenario.json_schema()
    assert schema["additionalProperties"] is False
    for key in ("plant", "actuator", "controller", "reference", "disturbance", "duration_s", "seed"):
        assert key in schema["properties"]


def test_an_unused_dob_section_does_not_refuse_a_low_control_rate():
    # 10 Hz: Nyquist 5 Hz, below the DOB's default 10 Hz corner, which only pid_dob uses
    low = {"controller": {"rate_hz": 10.0, "pid": {"derivative_filter_hz": 2.0}}, "simulation": {"timestep_s": 1e-4}}
    assert scenario.from_dict(low).controller.rate_hz == 10.0
    low["controller"]["law"] = "pid_dob"
    with pytest.raises(JtfsimError, match=r"dob.bandwidth_hz = 10.0 must be below rate_hz/2 = 5.0"):
        scenario.from_dict(low)
