"""The mechanism contract: a link or a chain, per-joint overrides, the disturbance's joint, the arm's migration."""

from __future__ import annotations

import pytest

from jtfsim.errors import JtfsimError
from jtfsim.scenario import from_dict, set_path

COGGING = {"type": "cogging", "harmonics": [{"periods_per_rev": 8, "amplitude": 0.5}]}


def _chain(**extra):
    return {"mechanism": {"type": "chain", "plane": "vertical"}, **extra}


def test_a_joints_entry_overrides_the_shared_sections_for_its_joint_only():
    s = from_dict(_chain(joints=[
        {"controller": {"law": "pid_dob"}},
        {"plant": {"effects": [COGGING]}, "reference": {"type": "step", "amplitude": 0.05}},
    ], controller={"pid": {"kp": 3000.0}}))
    one, two = s.joint(1), s.joint(2)
    assert (one.controller.law, two.controller.law) == ("pid_dob", "pid_jtf")
    assert one.controller.pid.kp == two.controller.pid.kp == 3000.0  # the shared key survives the override
    assert (one.plant.effects, [e.type for e in two.plant.effects]) == ([], ["cogging"])
    assert (one.reference.type, two.reference.type) == ("sine", "step")  # a reference replaces the shared one whole
    assert s.n_joints == 2 and not one.plant.gravity  # the chain's gravity is the chain model's


@pytest.mark.parametrize(
    ("data", "message"),
    [
        (_chain(joints=[{}]), r"^joints: 1 entries for a mechanism of 2 joints"),
        (_chain(joints=[{"seed": 3}, {}]), r"^joints.0.seed: not a per-joint section"),
        (_chain(joints=[{}, {"controller": {"law": "pid_magic"}}]), r"^joints.1.controller.law: 'pid_magic'"),
        (_chain(joints=[{"plant": {"link": {"mass": 1.0}}}, {}]), r"^joints.0.plant.link: a chain's links"),
        (_chain(disturbance={"type": "step", "joint": 3}), r"^disturbance.joint = 3 names no joint"),
        ({"disturbance": {"type": "step", "joint": 2}}, r"^disturbance.joint = 2 names no joint of a mechanism of 1"),
        (_chain(mechanism={"type": "chain", "links": []}), r"^mechanism\.links: "),
    ],
)
def test_a_bad_joint_entry_is_one_line_naming_the_field(data, message):
    with pytest.raises(JtfsimError, match=message) as err:
        from_dict(data)
    assert "\n" not in str(err.value)


def test_a_disturbance_acts_on_the_joint_it_names_or_all():
    on_two = from_dict(_chain(disturbance={"type": "step", "amplitude": 2.0, "joint": 2}))
    assert (on_two.joint(1).disturbance.type, on_two.joint(2).disturbance.type) == ("none", "step")
    everywhere = from_dict(_chain(disturbance={"type": "step", "amplitude": 2.0, "joint": "all"}))
    assert [everywhere.joint(i).disturbance.amplitude for i in (1, 2)] == [2.0, 2.0]


def test_the_earlier_arm_keys_still_vary_a_chain():
    base = from_dict({"arm": {"payload": {"mass": 1.0}, "elbow_reference": {"type": "sine", "amplitude": 0.0, "offset": 0.5}}})
    varied = base.with_values({"arm.elbow_reference.offset": 1.2, "arm.payload.mass": 1.5})
    assert (varied.joint(2).reference.offset, varied.chain.payload.mass) == (1.2, 1.5)
    assert varied == base.with_values({"joints.1.reference.offset": 1.2, "mechanism.payload.mass": 1.5})


def test_a_dotted_key_indexes_a_list_and_names_a_bad_index():
    data = {"joints": [{}, {"reference": {"offset": 0.1}}]}
    set_path(data, "joints.1.reference.offset", 0.4)
    set_path(data, "joints.0.controller.law", "pid_dob")
    assert data == {"joints": [{"controller": {"law": "pid_dob"}}, {"reference": {"offset": 0.4}}]}
    with pytest.raises(JtfsimError, match=r"joints.5.reference: 5 is not an index below 2"):
        set_path(data, "joints.5.reference", {})
