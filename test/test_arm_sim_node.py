"""
The arm sim node from another process: the MuJoCo arm as a ROS plant, in lock-step.

This test process plays the controller: it answers every sample with the stamped torque of
an offline ArmSimulation (the guarded law) and checks that the node's joint states and F/T
wrench are, bit for bit, the offline plant's under those same torques, that the wrench is
in the sensor's frame with its moment, and that the URDF is latched on /robot_description.
"""

import time

from arc_force_control.core.config.urdf_params import (arm_config_dir, load_arm_config,
                                                       load_arm_plant_config)
from arc_force_control.core.plant.mujoco_simulate import ArmSimulation
from arc_force_control.robots import load_urdf
from arc_force_control.ros import conversions as cv
import numpy as np
import pytest
from test_ros_nodes import node_file, NodeProcess

SAMPLES = 50


@pytest.mark.parametrize('robot', ['ur5e', 'panda'])
def test_the_arm_sim_in_lock_step_is_the_offline_plant(tmp_path, ros_node, robot):
    import rclpy
    from geometry_msgs.msg import WrenchStamped
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray

    from arc_force_control.ros.robot_description import wait_for_robot_description
    from arc_force_control.ros.runtime import QOS
    files = [arm_config_dir() / f'{robot}.yaml', arm_config_dir() / 'scenarios' / 'a1.yaml',
             node_file(tmp_path, 'arc_sim', duration=SAMPLES * 0.002)]
    sim_proc = NodeProcess('sim_node', files, tmp_path / 'arm_sim.log')
    got = {'js': {}, 'w': {}}
    ros_node.create_subscription(JointState, '/joint_states',
                                 lambda m: got['js'].__setitem__(cv.stamp_to_ns(m.header.stamp),
                                                                 m), QOS)
    ros_node.create_subscription(WrenchStamped, '/ft_sensor/wrench',
                                 lambda m: got['w'].__setitem__(cv.stamp_to_ns(m.header.stamp),
                                                                m), QOS)
    pub = ros_node.create_publisher(Float64MultiArray, '/effort_controller/commands', QOS)
    urdf, source = wait_for_robot_description(ros_node, timeout=30.0)
    assert urdf == load_urdf(robot) and source == '/robot_description'
    arm, law = load_arm_config(robot)
    offline = ArmSimulation(arm, law, load_arm_plant_config('a1'), 'arc')
    held = offline.sim.holding
    for k in range(SAMPLES + 1):
        stamp = offline.sim.stamp_ns
        deadline = time.monotonic() + 30.0
        while stamp not in got['js'] or stamp not in got['w']:
            assert sim_proc.proc.poll() is None, sim_proc.output()
            assert time.monotonic() < deadline, (k, sim_proc.output())
            rclpy.spin_once(ros_node, timeout_sec=0.01)
        js, w = got['js'][stamp], got['w'][stamp]
        q, qd = offline.sim.measured_joints()
        y = offline.sim.output()
        assert list(js.name) == list(offline.setup.model.joint_names)
        assert np.array_equal(js.position, q) and np.array_equal(js.velocity, qd), k
        # the effort: the torque held over the sample before (at first, the holding torque)
        np.testing.assert_array_equal(js.effort, held, err_msg=str(k))
        force = (w.wrench.force.x, w.wrench.force.y, w.wrench.force.z)
        torque = (w.wrench.torque.x, w.wrench.torque.y, w.wrench.torque.z)
        assert w.header.frame_id == arm.ft_frame
        assert np.array_equal(force, y.ft_force) and np.array_equal(torque, y.ft_torque), k
        tau, _ = offline.sample()
        pub.publish(cv.make_effort_command(tau, stamp))   # the last sample is answered too
        if k < SAMPLES:
            offline.advance(tau)
            held = tau
    assert sim_proc.proc.wait(timeout=20) == 0, sim_proc.output()
    assert f'run complete: {SAMPLES + 1} samples' in sim_proc.output()
