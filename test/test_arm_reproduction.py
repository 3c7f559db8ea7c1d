"""
The arm's run through the nodes, recorded and analyzed: the bag scores as the offline loop.

One lock-step run of ``sim_node`` and ``arm_controller_node`` through
:func:`~arc_force_control.ros.bringup.run`, recorded to MCAP; the columns read back
from the bag (truth, internals, commands) equal the offline loop's with the same force path,
bit for bit, and ``analyze`` reports from it with the metadata the bag carries.
"""

import subprocess
import sys

from arc_force_control.analysis.bag import arm_truth, parameters, read_bag, run_columns
from arc_force_control.core.plant.mujoco_simulate import simulate_arm
import numpy as np
import pytest

DURATION = 0.6


@pytest.mark.parametrize('robot, law', [('ur5e', 'arc'), ('panda', 'hybrid')])
def test_the_bag_of_a_node_run_equals_the_offline_log(tmp_path, robot, law):
    from arc_force_control.ros.bringup import run, RunSpec
    from arc_force_control.ros.runtime import ros_environment
    bag_path = tmp_path / f'{robot}.mcap'
    domain = int(ros_environment()['ROS_DOMAIN_ID'])
    result = run(RunSpec('a1', law, duration=DURATION, record=str(bag_path), robot=robot,
                         log_dir=str(tmp_path / 'logs'), domain_id=domain))
    n = int(round(DURATION / 0.002)) + 1
    assert result.samples == n, result.controller_log
    bag = read_bag(bag_path)
    assert bag.run['robot'] == robot and '<robot' in bag.run['urdf']
    assert parameters(bag, 'arc_controller')['mode'] == law
    assert arm_truth(bag) == {'k_e': 2000.0, 'mu': 0.2, 'mass': 2.0}
    cols = run_columns(bag)
    offline = simulate_arm(robot, 'a1', law, DURATION,
                           sensor={'force_source': 'flange_tared'}, force_lowpass=30.0)
    off = offline.columns
    joints = len(offline.meta['joints'])
    keys = ['t', 'f_n', 'f_nd', 'e_f', 'path1', 'path2', 'path_d1', 'path_d2', 'path_error',
            'orientation_error', 'theta_hat', 'mu_hat', 'beta_hat1', 'saturated', 'fault',
            'stop', *[f'q{i + 1}' for i in range(joints)],
            *[f'tau{i + 1}' for i in range(joints)]]
    for key in keys:
        np.testing.assert_array_equal(cols[key], off[key], err_msg=key)
    print(f'{robot} {law}: {n} samples through the nodes, {len(keys)} columns equal offline')


def test_a_bag_with_internals_on_every_5th_sample_scores_those_samples(tmp_path):
    """internals_every = 5: the bag's columns are the offline log's every 5th sample."""
    from arc_force_control.ros.bringup import run, RunSpec
    bag_path = tmp_path / 'every5.mcap'
    result = run(RunSpec('a1', 'arc', duration=0.3, record=str(bag_path), robot='ur5e',
                         log_dir=str(tmp_path / 'logs'), internals_every=5))
    assert result.samples == 31, result.controller_log          # samples 0, 5, ..., 150
    cols = run_columns(read_bag(bag_path))
    off = simulate_arm('ur5e', 'a1', 'arc', 0.3, sensor={'force_source': 'flange_tared'},
                       force_lowpass=30.0).columns
    for key in ('t', 'f_n', 'e_f', 'path_error', 'theta_hat', 'q6', 'tau1'):
        np.testing.assert_array_equal(cols[key], off[key][::5], err_msg=key)


def test_analyze_reads_an_arm_bag(tmp_path):
    from arc_force_control.ros.bringup import run, RunSpec
    bags = []
    for law in ('arc', 'drc'):
        bags.append(str(tmp_path / f'{law}.mcap'))
        run(RunSpec('a1', law, duration=0.3, record=bags[-1], robot='ur5e',
                    log_dir=str(tmp_path / law)))
    out = subprocess.run([sys.executable, '-m', 'arc_force_control.cli', 'analyze', *bags,
                          '--out', str(tmp_path / 'report')], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    assert '| a1 | ARC |' in out.stdout and '| a1 | DRC |' in out.stdout, out.stdout
    assert "ur5e a1: ARC's final errors at most a third of DRC's" in out.stdout
    figures = sorted(p.name for p in (tmp_path / 'report').glob('*.png'))
    assert figures == ['arm_ur5e_a1_estimates.png', 'arm_ur5e_a1_force.png',
                       'arm_ur5e_a1_path.png', 'arm_ur5e_a1_torques.png']


def test_an_arm_bag_replays_on_its_topics(tmp_path):
    """arc-force-control replay: an arm run's joint states and truth, every message."""
    import time

    import rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState

    from arc_force_control.ros.bringup import run, RunSpec
    bag = tmp_path / 'panda.mcap'
    run(RunSpec('a1', 'arc', duration=0.2, record=str(bag), robot='panda',
                log_dir=str(tmp_path / 'logs')))   # its own rclpy context, shut down
    counts = {t: read_bag(bag, topics=[t]).count(t) for t in ('/joint_states', '/arc_sim/truth')}
    got = {t: [] for t in counts}
    rclpy.init()
    node = rclpy.create_node('arc_arm_replay_check')
    try:
        qos = QoSProfile(depth=5000, reliability=ReliabilityPolicy.RELIABLE)
        for topic in got:
            node.create_subscription(JointState, topic, got[topic].append, qos)
        proc = subprocess.Popen([sys.executable, '-m', 'arc_force_control.cli', 'replay',
                                 str(bag), '--rate', '0', '--wait-for-subscribers', '2'],
                                stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        deadline = time.monotonic() + 60
        while proc.poll() is None and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.05)
        end = time.monotonic() + 1.0
        while time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.05)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    assert proc.returncode == 0, proc.stdout.read()
    assert {t: len(v) for t, v in got.items()} == counts and counts['/arc_sim/truth'] == 101
    assert len(got['/joint_states'][0].name) == 7


def test_a_sweep_on_an_arm(tmp_path):
    """A small arm sweep: its rows, what is inside the law's sets, resume, the rerun command."""
    from arc_force_control.analysis.sweep import run_sweep, spec_from_dict
    from arc_force_control.analysis.sweep_report import arm_sweep_markdown
    spec = spec_from_dict({'name': 'arm test', 'robot': 'ur5e', 'duration': 1.0,
                           'controllers': ['arc', 'hybrid'], 'design': 'grid',
                           'axes': {'k_e': [2000.0, 8000.0]}})
    out = tmp_path / 'results.csv'
    rows = run_sweep(spec, out, workers=1, progress=False)
    assert [(r['controller'], r['k_e'], r['inside']) for r in rows] == [
        ('arc', 2000.0, 1), ('hybrid', 2000.0, 1), ('arc', 8000.0, 0), ('hybrid', 8000.0, 0)]
    assert all(r['robot'] == 'ur5e' and r['failed'] == 0 for r in rows)
    assert rows[2]['outside_why'] == 'k_e = 8000 outside [250, 5000]'
    assert rows[0]['certificate_held'] == 1.0 and np.isnan(rows[1]['certificate_held'])
    again = run_sweep(spec, out, workers=1, progress=False)   # resumed: nothing run again
    assert [(r['case_id'], r['wall']) for r in again] == [(r['case_id'], r['wall'])
                                                          for r in rows]
    text = arm_sweep_markdown(rows, 'arm test', spec.controllers)
    assert '| arc | 2 | 0 | 0 of 1 | 0 of 1 |' in text
    # the row's command reruns the case alone: the same largest path error
    cmd = rows[2]['command'].split()
    assert cmd[:2] == ['arc-force-control', 'simulate']
    out = subprocess.run([sys.executable, '-m', 'arc_force_control.cli', *cmd[1:]],
                         capture_output=True, text=True, timeout=120)
    assert f'max {rows[2]["max_path_mm"]:8.3f} mm' in out.stdout, out.stdout + out.stderr


def test_a_user_s_file_and_set_reach_the_arm_run_s_sensing(tmp_path):
    """
    The run's tare and low-pass are defaults a user's file may change; --set reaches the tare.

    A 3 kg payload of the user's is in the free-air reading the controller is given.
    """
    import yaml
    from arc_force_control.ros import bringup
    user = tmp_path / 'user.yaml'
    user.write_text(yaml.safe_dump({'/**': {'ros__parameters': {'force_lowpass': 20.0}}}))
    spec = bringup.RunSpec('a1', 'arc', 1.0, robot='ur5e', params_files=(str(user),))
    robot = bringup.ROBOT_RUNS['ur5e']
    ctrl = bringup._parameters(spec, robot, None, 'lock_step')[1]
    assert ctrl['force_lowpass'] == 20.0   # the user's file wins over the run's default
    assert bringup._parameters(bringup.RunSpec('a1', 'arc', 1.0, robot='ur5e'), robot, None,
                               'lock_step')[1]['force_lowpass'] == bringup.REPRODUCTION_LOWPASS
    heavy = bringup.RunSpec('a1', 'arc', 1.0, robot='ur5e', sim_params={'payload_mass': 3.0})
    tare = bringup._parameters(heavy, robot, None, 'lock_step')[1]['ft_tare']
    package = bringup.free_air_tare(heavy)
    # the payload's weight, 1 kg more than the package's 2 kg, along gravity in the sensor
    assert np.linalg.norm(np.subtract(tare, package)) == pytest.approx(9.81, rel=0.02)
