"""A 10-minute (simulated) lock-step soak: nothing lost, memory flat, estimates in bounds."""

from pathlib import Path
import time

from arc_force_control.core.config.params import ControllerConfig
from arc_force_control.core.law.projection import outer_bounds
import numpy as np
import pytest
from test_ros_nodes import CFG, CONTROLLER_FILES, node_file, NodeProcess

DURATION = 600.0


def rss_mb(pid: int) -> float:
    for line in Path(f'/proc/{pid}/status').read_text().splitlines():
        if line.startswith('VmRSS:'):
            return int(line.split()[1]) / 1024
    return float('nan')


@pytest.mark.soak
def test_ten_minute_lock_step_soak(tmp_path):
    import rclpy
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import JointState

    from arc_force_control.ros.runtime import QOS
    c = ControllerConfig()
    lo_t, hi_t = outer_bounds(c.theta_n, c.w_theta, c.eps_theta)
    bounds = {'theta_hat': (lo_t, hi_t), 'mu_hat': (c.mu_min, c.mu_max)}
    for i in range(3):
        bounds[f'beta_hat{i + 1}'] = (c.beta_min[i], c.beta_max[i])
        bounds[f'vartheta_hat{i + 1}'] = (c.vartheta_min[i], c.vartheta_max[i])
    ctl = NodeProcess('controller_node', CONTROLLER_FILES, tmp_path / 'c.log')
    ctl.wait_for('active')
    rclpy.init()
    node = rclpy.create_node('arc_soak_check')
    seen = {'n': 0, 'checked': 0, 'out': [], 'last_t': -1}
    index = {}

    def on_internals(data: bytes) -> None:
        seen['n'] += 1
        if seen['n'] % 50 and seen['n'] > 3:
            return
        msg = deserialize_message(data, JointState)
        if not index:
            index.update({n: i for i, n in enumerate(msg.name)})
        values = list(msg.position)
        assert np.all(np.isfinite(values))
        for name, (lo, hi) in bounds.items():
            v = values[index[name]]
            if not lo - 1e-12 <= v <= hi + 1e-12:
                seen['out'].append((name, v))
        seen['checked'] += 1

    sub = node.create_subscription(JointState, '/arc_controller/internals', on_internals, QOS,
                                   raw=True)
    try:
        deadline = time.monotonic() + 30
        while sub.get_publisher_count() == 0:
            assert time.monotonic() < deadline
            rclpy.spin_once(node, timeout_sec=0.05)
        files = [CFG / 'robot.yaml', CFG / 'sim.yaml', CFG / 'scenarios' / 's2.yaml',
                 node_file(tmp_path, 'arc_sim', duration=DURATION)]
        sim = NodeProcess('sim_node', files, tmp_path / 's.log')
        mem = []
        t0 = time.monotonic()
        while sim.proc.poll() is None:
            assert time.monotonic() - t0 < 1500, 'soak too slow'
            rclpy.spin_once(node, timeout_sec=0.05)
            if not mem and seen['n'] > 10_000:
                mem.append(rss_mb(ctl.proc.pid))
            if seen['n'] > 290_000 and len(mem) == 1:
                mem.append(rss_mb(ctl.proc.pid))
        end = time.monotonic() + 5
        while seen['n'] < 300_001 and time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.05)
        wall = time.monotonic() - t0
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    assert sim.proc.returncode == 0, sim.output()
    assert 'run complete: 300001 samples' in sim.output()
    assert seen['n'] == 300_001
    assert seen['checked'] > 6000 and not seen['out'], seen['out'][:5]
    assert len(mem) == 2 and mem[1] - mem[0] < 5.0, mem
    assert ctl.proc.poll() is None
    assert ctl.stop() == 0
    print(f'soak: {DURATION:g} s simulated in {wall:.0f} s wall, {seen["n"]} samples, '
          f'{seen["checked"]} checked inside their sets; controller RSS {mem[0]:.1f} MB after '
          f'10k samples, {mem[1]:.1f} MB after 290k')
