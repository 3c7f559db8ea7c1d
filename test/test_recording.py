"""MCAP recording: the round trip, independent readers, the rosbag2 conventions, crashes."""

import json
import signal
import subprocess
import time

from arc_force_control.analysis.bag import read_bag, run_columns
from arc_force_control.analysis.metrics import run_metrics
from arc_force_control.core.config.loading import load_run
from arc_force_control.core.plant.scara_simulate import simulate
from arc_force_control.ros.bringup import node_command, run, RunSpec
from arc_force_control.ros.recorder import RUN_TOPICS
import numpy as np
import pytest
from test_ros_nodes import (CONTROLLER_FILES, node_file, NodeProcess, SIM_FILES,
                            wait_for_samples)
import yaml

QOS_KEYS = {'history', 'depth', 'reliability', 'durability', 'deadline', 'lifespan',
            'liveliness', 'liveliness_lease_duration', 'avoid_ros_namespace_conventions'}


@pytest.fixture(scope='module')
def recorded(tmp_path_factory):
    """One recorded lock-step run of S2 ARC, 2 s: (bag path, RunResult)."""
    out = tmp_path_factory.mktemp('rec')
    bag = out / 's2_arc.mcap'
    result = run(RunSpec('s2', 'arc', 2.0, record=str(bag), log_dir=str(out)))
    return bag, result


def test_round_trip_metrics_equal_the_offline_core(recorded):
    bag_path, _ = recorded
    bag = read_bag(bag_path)
    assert not bag.truncated and bag.profile == 'ros2'
    geometry, plant, ctrl = load_run('s2', 'arc')
    offline = simulate(geometry, plant, ctrl, 2.0)
    cols = run_columns(bag)
    assert run_metrics(cols) == run_metrics(offline.columns)
    for name in ('q1', 'qd2', 'tau1', 'theta_hat', 'e_f'):
        np.testing.assert_array_equal(cols[name], offline[name])


def test_every_topic_recorded_with_the_rosbag2_conventions(recorded):
    from mcap.reader import make_reader
    bag_path, _ = recorded
    with open(bag_path, 'rb') as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert reader.get_header().profile == 'ros2'
        topics = {ch.topic: ch for ch in summary.channels.values()}
        for topic in ('/joint_states', '/ft_sensor/wrench', '/effort_controller/commands',
                      '/clock', '/arc_controller/internals'):
            ch = topics[topic]
            schema = summary.schemas[ch.schema_id]
            assert ch.message_encoding == 'cdr'
            assert schema.encoding == 'ros2msg' and schema.name == RUN_TOPICS[topic]
            # the controller's last command is the zero torque it ends with (the SCARA's
            # end_reaction: zero)
            n = 1002 if topic == '/effort_controller/commands' else 1001
            assert summary.statistics.channel_message_counts[ch.id] == n, topic
            profiles = yaml.safe_load(ch.metadata['offered_qos_profiles'])
            assert profiles and set(profiles[0]) == QOS_KEYS
            assert profiles[0]['reliability'] == 'reliable'
            assert profiles[0]['durability'] == 'volatile'
            assert set(profiles[0]['deadline']) == {'sec', 'nsec'}
        text = summary.schemas[topics['/ft_sensor/wrench'].schema_id].data.decode()
        sep = '=' * 80
        for dep in ('std_msgs/Header', 'builtin_interfaces/Time', 'geometry_msgs/Wrench',
                    'geometry_msgs/Vector3'):
            assert f'{sep}\nMSG: {dep}\n' in text, dep
        assert all(ci.compression == 'zstd' for ci in summary.chunk_indexes)
        # log_time is the sample's stamp: 0, 2 ms, 4 ms, ... on every topic
        times = {}
        for _, channel, message in reader.iter_messages():
            times.setdefault(channel.topic, []).append(message.log_time)
        for topic, t in times.items():
            if topic == '/diagnostics':  # on events and every 250 samples
                assert t == sorted(t) and len(t) >= 4
            elif topic == '/effort_controller/commands':  # the end's zero: the last stamp
                assert t == [2_000_000 * k for k in range(1001)] + [2_000_000_000], topic
            else:
                assert t == [2_000_000 * k for k in range(1001)], topic
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
    run = meta['arc_force_control']
    assert run['scenario'] == 's2' and run['controller'] == 'arc'
    assert json.loads(run['arc_controller.k_z']) == [200.0, 400.0]
    assert json.loads(run['arc_sim.w_e']) == pytest.approx(18.84955592153876)
    assert json.loads(run['arc_controller.mode']) == 'arc'


def test_the_bag_reads_with_rclpy_and_with_a_strict_cdr_reader(recorded):
    """rclpy.serialization and rosbags (strict about trailing bytes) decode every message."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from rclpy.serialization import deserialize_message
    from rosbags.typesys import get_typestore, Stores
    from sensor_msgs.msg import JointState
    store = get_typestore(Stores.ROS2_JAZZY)
    bag_path, _ = recorded
    n = 0
    with open(bag_path, 'rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            strict = store.deserialize_cdr(message.data, schema.name)
            if channel.topic in ('/joint_states', '/arc_controller/internals'):
                msg = deserialize_message(message.data, JointState)
                assert list(msg.position) == list(decoded.position) == list(strict.position)
                assert list(msg.name) == list(decoded.name)
                stamp = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
                assert stamp == message.log_time
            n += 1
    assert n >= 5 * 1001 + 4


def test_run_interrupted_by_sigint_leaves_a_finalized_bag(tmp_path):
    bag = tmp_path / 'interrupted.mcap'
    cmd = [*node_command('controller_node', [])[:1], '-m', 'arc_force_control.cli', 'run',
           '--duration', '60', '--record', str(bag), '--log-dir', str(tmp_path)]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    out = wait_for_samples(proc, 500)  # the run prints its progress once a second
    proc.send_signal(signal.SIGINT)
    rest, _ = proc.communicate(timeout=30)
    out += rest
    b = read_bag(bag)
    assert not b.truncated, out
    n = b.count('/arc_controller/internals')
    assert 100 < n < 30001
    assert b.count('/joint_states') >= n - 1
    assert b.run['scenario'] == 's1'
    for log in ('sim.log', 'controller.log'):
        text = (tmp_path / log).read_text()
        assert 'Traceback' not in text and 'FATAL' not in text, text


def test_recorder_killed_leaves_its_complete_chunks_readable(tmp_path):
    ctl = NodeProcess('controller_node', CONTROLLER_FILES, tmp_path / 'c.log')
    ctl.wait_for('timing lock_step')
    bag = tmp_path / 'killed.mcap'
    rec = subprocess.Popen(node_command('recorder_node', [], [
        '-p', f'output:={bag}', '-p', 'chunk_size:=65536']),
        stdout=open(tmp_path / 'r.log', 'w'), stderr=subprocess.STDOUT)
    files = SIM_FILES + [node_file(tmp_path, 'arc_sim', duration=600.0, min_subscribers=2,
                                   clock_subscribers=1)]
    sim = NodeProcess('sim_node', files, tmp_path / 's.log')
    try:
        deadline = time.monotonic() + 60
        while not bag.exists() or bag.stat().st_size < 400_000:
            assert rec.poll() is None and time.monotonic() < deadline, \
                (tmp_path / 'r.log').read_text()
            time.sleep(0.1)
        rec.kill()
        rec.wait()
    finally:
        sim.stop()
        ctl.stop()
    b = read_bag(bag)
    assert b.truncated
    n = b.count('/arc_controller/internals')
    assert n > 100
    cols = run_columns(b)  # the readable part is a usable run
    assert np.all(np.diff(cols['t']) > 0) and np.all(np.isfinite(cols['e_f']))


ALL = ('/joint_states', '/clock', '/effort_controller/commands')


def _replay(bag_path, *args, subscribe=ALL):
    """Run `arc-force-control replay` while this process listens; (received, output, rc)."""
    import sys

    import rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray
    types = {'/joint_states': JointState, '/clock': Clock,
             '/effort_controller/commands': Float64MultiArray}
    rclpy.init()
    node = rclpy.create_node('arc_replay_check')
    got = {t: [] for t in subscribe}
    # deeper than the bag: a listener slowed by a loaded machine loses nothing it had
    qos = QoSProfile(depth=20000, reliability=ReliabilityPolicy.RELIABLE)
    for topic in subscribe:
        node.create_subscription(types[topic], topic, got[topic].append, qos)
    try:
        proc = subprocess.Popen([sys.executable, '-m', 'arc_force_control.cli', 'replay',
                                 str(bag_path), *args], stdout=subprocess.PIPE,
                                stderr=subprocess.STDOUT, text=True)
        deadline = time.monotonic() + 60
        while proc.poll() is None and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.05)
        end = time.monotonic() + 1
        while time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.05)
        out = proc.stdout.read()
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return got, out, proc.returncode


def test_replay_republishes_the_bag_on_its_topics_but_not_the_commands(recorded):
    """
    arc-force-control replay: every joint state and /clock message, the recorded bytes.

    The joint torques are left out unless named: on a live graph they would move a robot.
    """
    bag_path, _ = recorded
    got, out, rc = _replay(bag_path, '--rate', '4', '--wait-for-subscribers', '2')
    assert rc == 0, out
    from mcap.reader import make_reader
    with open(bag_path, 'rb') as f:
        stats = make_reader(f).get_summary()
    counts = {ch.topic: stats.statistics.channel_message_counts[cid]
              for cid, ch in stats.channels.items()}
    total = sum(counts.values()) - counts['/effort_controller/commands']
    assert f'{total} messages published' in out
    assert got['/effort_controller/commands'] == []
    # What arrives is the bag's stream in order, complete from a point at the very start (a
    # reader that matches the replay's writers a moment after they matched it misses the
    # first messages: a discovery race no publisher-side count can see).
    bag = read_bag(bag_path, topics=['/joint_states', '/clock'])
    key = {'/joint_states': lambda m: list(m.position),
           '/clock': lambda m: (m.clock.sec, m.clock.nanosec)}
    for topic, value in key.items():
        recorded = [value(m) for _, m in bag.messages[topic]]
        received = [value(m) for m in got[topic]]
        lost = len(recorded) - len(received)
        assert 0 <= lost < 50, (topic, lost)
        assert received == recorded[lost:], topic
    assert got['/clock'][-1].clock.sec == 2
    # asked for by name, only they are published
    got, out, rc = _replay(bag_path, '--rate', '0', '--wait-for-subscribers', '1',
                           '--topics', '/effort_controller/commands',
                           subscribe=('/effort_controller/commands', '/joint_states'))
    assert rc == 0, out
    assert f'{counts["/effort_controller/commands"]} messages published' in out
    assert 0 < len(got['/effort_controller/commands']) <= counts['/effort_controller/commands']
    assert got['/joint_states'] == []
    got, out, rc = _replay(bag_path, '--topics', '/nope', subscribe=())
    assert rc == 1 and 'the bag has no topic(s) /nope' in out


def test_the_fast_joint_state_decoder_agrees_with_mcap_ros2(tmp_path, rng=None):
    """Odd name lengths, empty arrays, frame ids: the struct decoder reads what mcap_ros2 does."""
    from arc_force_control.analysis.bag import decode_joint_state
    from arc_force_control.ros.schemas import message_definition
    from mcap_ros2.decoder import DecoderFactory
    from mcap_ros2.writer import Writer
    from mcap.reader import make_reader
    gen = np.random.default_rng(7)
    path = tmp_path / 'js.mcap'
    messages = []
    with open(path, 'wb') as f:
        writer = Writer(f)
        schema = writer.register_msgdef('sensor_msgs/msg/JointState',
                                        message_definition('sensor_msgs/msg/JointState'))
        for k in range(200):
            n = int(gen.integers(0, 7))
            names = ['j' * int(gen.integers(0, 9)) + str(i) for i in range(n)]
            msg = {'header': {'stamp': {'sec': int(gen.integers(0, 2**31)),
                                        'nanosec': int(gen.integers(0, 10**9))},
                              'frame_id': 'f' * int(gen.integers(0, 6))},
                   'name': names,
                   'position': list(gen.normal(size=n)),
                   'velocity': list(gen.normal(size=int(gen.integers(0, 3)) and n)),
                   'effort': list(gen.normal(size=int(gen.integers(0, 4)) and n))}
            writer.write_message('/js', schema, msg, log_time=k, publish_time=k)
            messages.append(msg)
        writer.finish()
    with open(path, 'rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        decoded = list(reader.iter_decoded_messages())
    assert len(decoded) == 200
    from arc_force_control.analysis.bag import JointStateDecoder
    channel = JointStateDecoder()  # its name cache, fed names that change and repeat
    for (_, _, message, slow), msg in zip(decoded + decoded, messages + messages):
        fast = channel(message.data)
        assert fast == decode_joint_state(message.data)
        assert (fast.header.stamp.sec, fast.header.stamp.nanosec) == \
            (slow.header.stamp.sec, slow.header.stamp.nanosec)
        assert fast.header.frame_id == slow.header.frame_id == msg['header']['frame_id']
        assert fast.name == list(slow.name) == msg['name']
        for field in ('position', 'velocity', 'effort'):
            assert list(getattr(fast, field)) == list(getattr(slow, field)) == msg[field]
