"""
An arm from its robot_description: what is built, and every refusal with its reason.

The packaged URDFs load; a gripper's finger joint beyond the tool is locked and the arm's
joints are kept; an empty or broken URDF, a missing joint, frame or base, a base that moves
with the arm and a joint count the plane task cannot take are each refused by name.
"""

from arc_force_control.core.config.params import ConfigError
from arc_force_control.core.config.urdf_params import load_arm_config
from arc_force_control.core.models.robot_description import load_description
from arc_force_control.robots import load_urdf
import numpy as np
import pytest

FINGER = """
  <joint name="finger_joint" type="prismatic">
    <parent link="tool_tip"/>
    <child link="finger"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.04" effort="20" velocity="0.2"/>
  </joint>
  <link name="finger">
    <inertial><mass value="0.05"/><inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0"
      izz="1e-5"/></inertial>
  </link>
</robot>"""


@pytest.mark.parametrize('robot', ['ur5e', 'panda'])
def test_the_packaged_descriptions_load(robot):
    arm, _ = load_arm_config(robot)
    d = load_description(load_urdf(robot), arm)
    assert d.model.n == (6 if robot == 'ur5e' else 7)
    assert d.tool.tool.mass == pytest.approx(0.15)
    np.testing.assert_array_equal(d.base_rotation, np.eye(3))


def test_a_finger_beyond_the_tool_is_locked_and_the_arm_kept():
    arm, _ = load_arm_config('ur5e')
    urdf = load_urdf('ur5e').replace('</robot>', FINGER)
    d = load_description(urdf, arm)
    assert d.model.n == 6 and 'finger_joint' not in d.model.joint_names
    # the locked finger is below the sensor: the tool side carries its 0.05 kg
    assert d.tool.tool.mass == pytest.approx(0.20)
    plain = load_description(load_urdf('ur5e'), arm)
    q = np.array(arm.home)
    np.testing.assert_allclose(d.model.forward(q)[0], plain.model.forward(q)[0], atol=1e-15)


@pytest.mark.parametrize('change, urdf_edit, match', [
    ({}, lambda u: '', 'robot_description is empty'),
    ({}, lambda u: u[: len(u) // 2], 'does not parse'),
    ({'joints': ['shoulder_pan_joint', 'nope_joint']}, None, 'nope_joint'),
    ({'tool_frame': 'no_tip'}, None, "'no_tip' is not in the model"),
    ({'ft_frame': 'no_sensor'}, None, "'no_sensor' is not in the URDF"),
    ({'ft_frame': 'upper_arm_link'}, None, "not on the last joint's body"),
    ({'ft_frame': 'finger'}, lambda u: u.replace('</robot>', FINGER),
     'not below the F/T frame'),
    ({'joints': ['shoulder_lift_joint', 'shoulder_pan_joint', 'elbow_joint', 'wrist_1_joint',
                 'wrist_2_joint', 'wrist_3_joint']}, None, 'not in the chain order'),
    ({'base_frame': 'no_base'}, None, "base frame 'no_base' is not in the URDF"),
    ({'base_frame': 'forearm_link'}, None, "moves with joint 'elbow_joint'"),
    ({'joints': ['shoulder_pan_joint', 'shoulder_lift_joint', 'elbow_joint']}, None,
     'the plane task needs 6 or 7'),
])
def test_what_does_not_fit_is_refused_with_the_reason(change, urdf_edit, match):
    arm, _ = load_arm_config('ur5e', overrides=change)
    urdf = load_urdf('ur5e')
    if urdf_edit is not None:
        urdf = urdf_edit(urdf)
    with pytest.raises(ConfigError, match=match):
        load_description(urdf, arm)
