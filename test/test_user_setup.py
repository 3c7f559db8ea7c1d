"""
A user's setup does what the docs say: parameter files in order, remaps, the tare's frames.

The package's reader of parameter files (core/config/params.py: read_params_files) is checked
against live rclpy nodes over many file and ``-p`` combinations, the oracle being what rclpy
itself gives the node. The plain console scripts are then started as a user starts them
(``--ros-args`` with the package's files, a cell file of theirs, remaps, a namespace), and
what they do is read from this process: the parameters through the parameter services, the
topics they use, the tare's answers on /diagnostics.
"""

import itertools
import os
from pathlib import Path
import random
import subprocess
import sys

from arc_force_control.core.config.params import (config_dir, ConfigError, node_key, ParamRule,
                                                  read_params_files)
import pytest
from test_arm_controller import _spin_until
from test_fail_safe import _lifecycle
from test_ros_nodes import NodeProcess, parameter_client

CFG = config_dir()
ARMS = CFG / 'arms'

#: Keys a section may have, as a user may write them; each a YAML head and the key rcl files.
KEYS = ['/**', 'arc_controller', '/arc_controller', '/**/arc_controller', '/*', '/**/*',
        'other_node', '/*/arc_controller', 'arm1/arc_controller', ('/**', 'arc_controller'),
        ('arm1', 'arc_controller')]


def _section(key, values: dict) -> str:
    """Return the YAML text of one section: ``key`` flat, or a (namespace, name) nesting."""
    body = ''.join(f'{name}: {value}\n' for name, value in values.items())
    if isinstance(key, tuple):
        ns, name = key
        return (f"'{ns}':\n  {name}:\n    ros__parameters:\n"
                + ''.join('      ' + line + '\n' for line in body.splitlines()))
    return f"'{key}':\n  ros__parameters:\n" + ''.join('    ' + line + '\n'
                                                       for line in body.splitlines())


def _combinations(tmp_path, count: int, seed: int):
    """
    Yield (entries, command-line arguments) of random files and -p rules.

    Each section sets x to a value of its own (and sometimes y), so the value the node ends
    with says which section won; keys repeat within and across files, and -p rules stand
    between files.
    """
    rng = random.Random(seed)
    counter = itertools.count(1)
    for k in range(count):
        entries, args = [], []
        for j in range(rng.randint(1, 4)):
            if rng.random() < 0.2:
                value = next(counter)
                if rng.random() < 0.5:
                    entries.append(ParamRule({'x': value}))
                    args += ['-p', f'x:={value}']
                else:
                    entries.append(ParamRule({'x': value}, node='arc_controller'))
                    args += ['-p', f'arc_controller:x:={value}']
                continue
            text = ''
            for _ in range(rng.randint(1, 3)):
                values = {'x': next(counter)} if rng.random() < 0.8 else {}
                if rng.random() < 0.4 or not values:
                    values['y'] = next(counter)
                text += _section(rng.choice(KEYS), values)
            path = tmp_path / f'c{k}_{j}.yaml'
            path.write_text(text)
            entries.append(path)
            args += ['--params-file', str(path)]
        yield entries, args


@pytest.fixture
def context():
    """Give an rclpy context of the test's own (initialized, shut down after)."""
    import rclpy
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    yield ctx
    ctx.try_shutdown()


def _live(context, args, namespace: str) -> dict:
    """Return x and y as rclpy gives them to a node named arc_controller with ``args``."""
    return {n: v for n, v in _live_all(context, args, namespace).items() if n in ('x', 'y')}


def test_the_reader_gives_what_rclpy_gives_a_node_over_many_combinations(tmp_path, context):
    """The oracle: live rclpy nodes, at the root and in a namespace, over 120 combinations."""
    agree = 0
    for entries, args in _combinations(tmp_path, 120, seed=2026):
        for namespace in ('/', '/arm1'):
            live = _live(context, args, namespace)
            read = read_params_files(entries, 'arc_controller', namespace)
            assert {k: v for k, v in read.items() if k in ('x', 'y')} == live, (args, namespace)
            agree += 1
    assert agree == 240


def test_the_rule_on_the_examples_the_docs_give(tmp_path, context):
    """[a: /** x=1, b: arc_controller x=2] gives 2, [b, a] 1, [b, d, c] 4, -p then b 2."""
    files = {}
    for name, key, x in (('a', '/**', 1), ('b', 'arc_controller', 2), ('c', 'arc_controller', 3),
                         ('d', '/**/arc_controller', 4)):
        files[name] = tmp_path / f'{name}.yaml'
        files[name].write_text(_section(key, {'x': x}))
    cases = ((['a', 'b'], '/', 2), (['b', 'a'], '/', 1), (['b', 'd', 'c'], '/', 4),
             ([{'x': 9}, 'b'], '/', 2), (['b', {'x': 9}], '/', 9), (['b'], '/arm1', None),
             (['d'], '/arm1', 4), (['b', 'd'], '/arm1', 4))
    for names, namespace, expected in cases:
        entries = [ParamRule(n) if isinstance(n, dict) else files[n] for n in names]
        args = []
        for n in names:
            args += (['-p', f'x:={n["x"]}'] if isinstance(n, dict)
                     else ['--params-file', str(files[n])])
        assert _live(context, args, namespace).get('x') == expected, (names, namespace)
        assert read_params_files(entries, 'arc_controller', namespace).get('x') == expected


@pytest.mark.parametrize('text, reason', [
    ("'/**':\n  ros__parameters: &p\n    x: 1\narc_controller:\n  ros__parameters: *p\n",
     'Will not support aliasing'),
    ("'/**/arc_*':\n  ros__parameters:\n    x: 1\n", 'alphanumerics'),
    ('1abc:\n  ros__parameters:\n    x: 1\n', 'start with a number'),
    ("'//arc_controller':\n  ros__parameters:\n    x: 1\n", 'repeated forward slash'),
    ("'/**':\n  ros__parameters:\n    x: 1\n  arc_controller:\n    ros__parameters:\n"
     '      x: 2\n', 'beside other keys'),
    ('arc_controller:\n  ros__parameters: [1, 2]\n', 'no ros__parameters mapping'),
    ('arc_controller:\n  ros__parameters:\n    x:\n', 'has no value'),
    ('arc_controller:\n  ros__parameters:\n    x: [1, 2.5]\n', 'mixed types'),
])
def test_what_rcl_refuses_the_reader_refuses_with_the_reason(tmp_path, context, text, reason):
    """Each file here fails rclpy's start-up; the reader refuses it too, saying why."""
    path = tmp_path / 'bad.yaml'
    path.write_text(text)
    with pytest.raises(Exception) as live:
        _live(context, ['--params-file', str(path)], '/')
    with pytest.raises(ConfigError, match=reason):
        read_params_files([path], 'arc_controller')
    assert "Couldn't parse params file" in str(live.value), live.value


#: Values as a user may write them, where rcl's typing is not YAML 1.1's (1e3, 1_000, 1:30,
#: ~, a date, Y) and where it is (yes, 0x10, 012, .inf, quotes).
VALUES = ['1e3', '-.5e-3', '1.', '.5', '1_000', '1:30', '~', '2025-01-01', 'Y', 'n', 'yes',
          'Off', 'tRue', '0x10', '-0x10', '012', '09', '+5', '.inf', '-.inf', 'infinity',
          '.NaN', 'nan', '0b101', "'1.5'", '"yes"', "''", '[1e3, 2.5]', '[yes, no]', '[1, 2]',
          "['a', b]"]


def test_values_are_typed_as_rcl_types_them(tmp_path, context):
    """Every value here: the reader's type and value are what rclpy gives the node."""
    path = tmp_path / 'values.yaml'
    path.write_text('arc_controller:\n  ros__parameters:\n'
                    + ''.join(f'    v{k}: {v}\n' for k, v in enumerate(VALUES)))
    live = _live_all(context, ['--params-file', str(path)], '/')
    read = read_params_files([path], 'arc_controller')
    live.pop('use_sim_time')
    assert len(read) == len(VALUES)
    assert {k: repr(v) for k, v in read.items()} == {k: repr(v) for k, v in live.items()}
    assert (read['v0'], read['v4'], read['v6'], read['v8']) == (1000.0, '1_000', '~', True)


def test_every_package_file_keys_each_node_by_one_key_and_shared_blocks_agree():
    """/**/<node> and nothing else; a robot file read by two nodes gives both the same values."""
    import yaml
    files = [p for p in CFG.rglob('*.yaml') if 'sweeps' not in p.parts]
    assert len(files) >= 21   # 21 today
    for path in files:
        keys = list(yaml.safe_load(path.read_text()))
        assert keys and all(k in {node_key(n) for n in ('arc_controller', 'arc_sim')}
                            for k in keys), (path, keys)
        assert len(keys) == len(set(keys)), path
    for path, nodes in ((CFG / 'robot.yaml', ('arc_controller', 'arc_sim')),
                        (ARMS / 'ur5e.yaml', ('arc_controller', 'arc_sim')),
                        (ARMS / 'panda.yaml', ('arc_controller', 'arc_sim'))):
        first, second = (read_params_files([path], n) for n in nodes)
        assert first == second and len(first) >= 6, path


# ----------------------------------------------------------------- the plain executables
BIN = Path(sys.executable).parent
#: A user's cell: the plane, the start posture and the F/T frame of their own.
CELL = {'plane_normal': [0.0, 0.6, 0.8], 'plane_tangent': [1.0, 0.0, 0.0],
        'home': [0.1, -1.9, 1.9, -1.5707963267948966, -1.5707963267948966, 0.0],
        'ft_frame': 'tool0', 'hardware_id': 'my_cell'}
#: What the package's files set for the UR5e and a user's cell may override.
PACKAGE = {'plane_normal': [0.0, 0.0, 1.0], 'ft_frame': 'ft_sensor', 'hardware_id': 'arm',
           'home': [0.0, -1.9, 1.9, -1.5707963267948966, -1.5707963267948966, 0.0]}


def _yaml(tmp_path, name: str, key: str, values: dict) -> Path:
    import yaml
    path = tmp_path / name
    path.write_text(yaml.safe_dump({key: {'ros__parameters': values}}))
    return path


def _plain(executable: str, args, log: Path) -> NodeProcess:
    """Start a console script as a user does, ``executable --ros-args ...``."""
    exe = BIN / executable
    if not exe.is_file():
        pytest.skip(f'{exe} is not installed (pip install -e . puts it there)')
    return NodeProcess(executable, (), log, command=[str(exe), '--ros-args', *map(str, args)])


def _remote(ros_node, node: str, names) -> dict:
    """Return the named parameters of ``node`` as its parameter services give them."""
    from rclpy.parameter import parameter_value_to_python
    client, call = parameter_client(ros_node, node)
    values = call(client.get_parameters(list(names))).values
    return {n: (list(v) if isinstance(v, (list, tuple)) or hasattr(v, 'tolist') else v)
            for n, v in zip(names, (parameter_value_to_python(v) for v in values))}


@pytest.mark.parametrize('files, robot, named', [
    (('arms/ur5e.yaml',), 'scara', 'ft_frame'),   # an arm's file, the robot left at scara
    (('robot.yaml', 'sim.yaml'), 'ur5e', 'l1'),   # the SCARA's files on an arm's sim
])
def test_the_sim_refuses_another_robot_s_files(tmp_path, files, robot, named):
    """The plain sim_node given the other kind of robot's files: it says so and exits 1."""
    args = [a for f in files for a in ('--params-file', CFG / f)] + ['-p', f'robot:={robot}']
    exe = BIN / 'sim_node'
    if not exe.is_file():
        pytest.skip(f'{exe} is not installed (pip install -e . puts it there)')
    p = subprocess.run([str(exe), '--ros-args', *map(str, args)], capture_output=True,
                       text=True, timeout=60, env=dict(os.environ))
    assert p.returncode == 1, p.stdout + p.stderr
    assert f"robot = '{robot}', but it was given parameters of the other kind" in p.stderr
    assert named in p.stderr, p.stderr


def test_the_old_arm_sim_executable_is_an_arm_s_sim(tmp_path):
    """arm_sim_node: sim_node whose robot is ur5e unless set, saying it is the old name."""
    exe = BIN / 'arm_sim_node'
    if not exe.is_file():
        pytest.skip(f'{exe} is not installed (pip install -e . puts it there)')
    p = subprocess.run([str(exe), '--ros-args', '--params-file', str(ARMS / 'ur5e.yaml'),
                        '--params-file', str(ARMS / 'scenarios' / 'a1.yaml'),
                        '-p', 'duration:=0.01', '-p', 'start_timeout:=1.0'],
                       capture_output=True, text=True, timeout=60,
                       env=dict(os.environ))
    assert 'an old name of sim_node' in p.stderr, p.stderr
    assert 'scenario a1' in p.stdout + p.stderr, p.stdout + p.stderr   # the arm's plant
    assert 'no controller on' in p.stderr   # it waited for one, as a sim does


def test_a_users_cell_file_wins_through_the_plain_executables(tmp_path, ros_node):
    """
    Keyed arc_controller, /** or /**/arc_controller, a cell file after the package's wins.

    Read from this process through the parameter services of three arm controllers (at the
    root, in /arm1 where a key arc_controller does not apply, in /arm2 with a -p after the
    files) and a SCARA controller; each value is the cell's, and the reader's prediction.
    """
    from arc_force_control.robots import load_urdf
    from arc_force_control.ros.robot_description import publish_robot_description
    package = [ARMS / 'law.yaml', ARMS / 'ur5e.yaml']
    by_name = _yaml(tmp_path, 'cell_by_name.yaml', 'arc_controller', CELL)
    wild = _yaml(tmp_path, 'cell_wild.yaml', '/**', CELL)
    anywhere = _yaml(tmp_path, 'cell_anywhere.yaml', node_key('arc_controller'),
                     {'hardware_id': 'arm1_cell'})
    runs = {   # node -> (entries, expected values)
        '/arc_controller': ([*package, by_name], CELL),
        '/arm1/arc_controller': ([*package, by_name, anywhere],
                                 {**PACKAGE, 'hardware_id': 'arm1_cell'}),
        '/arm2/arc_controller': ([*package, wild, ParamRule({'hardware_id': 'from_p'})],
                                 {**CELL, 'hardware_id': 'from_p'}),
    }
    procs = {}
    for node, (entries, _) in runs.items():
        args = []
        for e in entries:
            args += (['-p', f'hardware_id:={e.values["hardware_id"]}']
                     if isinstance(e, ParamRule) else ['--params-file', e])
        namespace = node.rsplit('/', 1)[0] or '/'
        if namespace != '/':
            args += ['-r', f'__ns:={namespace}']
        procs[node] = _plain('arm_controller_node', args,
                             tmp_path / f'{namespace.strip("/") or "root"}.log')
    names = [*CELL, 'robot', 'tool_frame', 'mode', 'd1']
    for node, (entries, expected) in runs.items():
        namespace = node.rsplit('/', 1)[0] or '/'
        got = _remote(ros_node, node, names)
        predicted = read_params_files(entries, 'arc_controller', namespace)
        assert got == {n: predicted[n] for n in names}, node
        assert {n: got[n] for n in expected} == expected, node
        assert (got['robot'], got['tool_frame'], got['mode']) == ('ur5e', 'tool_tip', 'arc')
    # in a namespace, configure takes the URDF from the namespace's robot_description
    pub = publish_robot_description(ros_node, load_urdf('ur5e'), '/arm1/robot_description')
    assert _lifecycle(ros_node, 'configure', '/arm1/arc_controller', 30.0)
    procs['/arm1/arc_controller'].wait_for('the URDF from /arm1/robot_description')
    ros_node.destroy_publisher(pub)
    for proc in procs.values():
        assert proc.stop() == 0, proc.output()
    # the SCARA's controller: a cell keyed /**, then a -p
    scara = [CFG / 'robot.yaml', CFG / 'controller.yaml',
             _yaml(tmp_path, 'scara_cell.yaml', '/**', {'d1': 5.0, 'l1': 0.4, 'd2': 0.02})]
    ctl = _plain('controller_node', [a for f in scara for a in ('--params-file', f)]
                 + ['-p', 'd2:=0.03'], tmp_path / 'scara.log')
    got = _remote(ros_node, 'arc_controller', ['d1', 'l1', 'd2', 'k_z', 'mode'])
    assert got == {n: read_params_files([*scara, ParamRule({'d2': 0.03})],
                                        'arc_controller')[n] for n in got}
    assert (got['d1'], got['l1'], got['d2']) == (5.0, 0.4, 0.03)
    assert ctl.stop() == 0, ctl.output()


def _urdf_rotation(urdf: str, child: str, parent: str):
    """
    Return R taking a vector in link ``child`` into link ``parent``'s axes, from the URDF text.

    Composed from the rpy of the fixed joints between them with scipy (roll, pitch, yaw
    about the fixed x, y, z axes, as the URDF specifies): an oracle that owes nothing to
    pinocchio.
    """
    import xml.etree.ElementTree as ElementTree

    import numpy as np
    from scipy.spatial.transform import Rotation
    joints = {j.find('child').get('link'): j for j in ElementTree.fromstring(urdf).iter('joint')}
    rotation, link = np.eye(3), child
    while link != parent:
        joint = joints[link]
        assert joint.get('type') == 'fixed'
        origin = joint.find('origin')
        rpy = [float(v) for v in (origin.get('rpy') if origin is not None else '0 0 0').split()]
        rotation = Rotation.from_euler('xyz', rpy).as_matrix() @ rotation
        link = joint.find('parent').get('link')
    return rotation


def test_remaps_to_a_ur_driver_and_the_tare_s_frames(tmp_path, ros_node):
    """
    The plain arm_controller_node remapped to a UR driver's topics and a URDF topic of its own.

    The tare and the samples take a wrench in a frame the URDF fixes to ft_frame, turned by
    the URDF's rotation, and refuse another frame or an absent wrench, saying why.
    """
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import WrenchStamped
    import numpy as np
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray
    from std_srvs.srv import Trigger

    from arc_force_control.core.safety.guard import ArmGuard
    from arc_force_control.core.config.urdf_params import load_arm_config
    from arc_force_control.core.config.params import SafetyConfig
    from arc_force_control.core.law.urdf_setup import build_arm_law
    from arc_force_control.robots import load_urdf
    from arc_force_control.ros import conversions as cv
    from arc_force_control.ros.robot_description import publish_robot_description
    from arc_force_control.ros.runtime import QOS
    urdf = load_urdf('ur5e')
    commands, status = {}, []
    ros_node.create_subscription(Float64MultiArray, '/forward_effort_controller/commands',
                                 lambda m: commands.__setitem__(cv.command_stamp(m),
                                                                tuple(m.data)), QOS)
    ros_node.create_subscription(DiagnosticArray, '/diagnostics',
                                 lambda m: status.extend(s.message for s in m.status), QOS)
    pub_js = ros_node.create_publisher(JointState, '/my_arm/joint_states', QOS)
    pub_w = ros_node.create_publisher(WrenchStamped, '/force_torque_sensor_broadcaster/wrench',
                                      QOS)
    default_js = ros_node.create_publisher(JointState, '/joint_states', QOS)
    default_w = ros_node.create_publisher(WrenchStamped, '/ft_sensor/wrench', QOS)
    keep = publish_robot_description(ros_node, urdf, '/my_arm/robot_description')
    cell = _yaml(tmp_path, 'cell.yaml', 'arc_controller',
                 {'tare_samples': 5, 'tare_timeout': 0.5, 'description_timeout': 20.0})
    ctl = _plain('arm_controller_node', [
        '--params-file', ARMS / 'law.yaml', '--params-file', ARMS / 'ur5e.yaml',
        '--params-file', cell, '-r', 'robot_description:=/my_arm/robot_description',
        '-r', 'joint_states:=/my_arm/joint_states',
        '-r', 'ft_sensor/wrench:=/force_torque_sensor_broadcaster/wrench',
        '-r', 'effort_controller/commands:=/forward_effort_controller/commands',
        '-r', '~/tare:=/my_arm/tare'], tmp_path / 'ctl.log')
    ctl.wait_for('mode arc')
    assert _lifecycle(ros_node, 'configure', timeout=30.0), ctl.output()
    ctl.wait_for('the URDF from /my_arm/robot_description')
    _spin_until(ros_node, lambda: pub_w.get_subscription_count() > 0
                and pub_js.get_subscription_count() > 0, ctl.output)
    assert default_js.get_subscription_count() == default_w.get_subscription_count() == 0
    ros_node.destroy_publisher(keep)
    tare = ros_node.create_client(Trigger, '/my_arm/tare')
    assert tare.wait_for_service(timeout_sec=20.0)

    def call_tare(frame=None, force=(0.0, 0.0, 0.0), ending='tare '):
        """Ask for a tare, publish wrenches in ``frame`` (None: none) until it ends."""
        import rclpy
        before = len(status)
        future = tare.call_async(Trigger.Request())
        rclpy.spin_until_future_complete(ros_node, future, timeout_sec=10.0)
        assert future.result().success, future.result().message
        k = [0]

        def ended():
            if frame is not None:
                w = cv.make_wrench((0.0, 0.0), frame, 1000 * k[0])
                w.wrench.force.x, w.wrench.force.y, w.wrench.force.z = (float(v) for v in force)
                pub_w.publish(w)
                k[0] += 1
            return any(s.startswith(ending) for s in status[before:])
        _spin_until(ros_node, ended, ctl.output, 30.0)
        return future.result().message, [s for s in status[before:] if s.startswith(ending)][0]

    answer, end = call_tare(None)
    assert 'within tare_timeout = 0.5 s' in answer
    assert end == ('tare failed: no wrench came on /force_torque_sensor_broadcaster/wrench '
                   '(1 publisher(s)) within tare_timeout = 0.5 s; ft_tare unchanged'), end
    _, end = call_tare('wrist_2_link', (1.0, 2.0, 3.0))
    assert end == ("tare failed: the wrench is in frame 'wrist_2_link', not the F/T sensor's "
                   "'ft_sensor' (ft_frame), and the URDF does not fix 'wrist_2_link' to the "
                   "F/T frame 'ft_sensor': 'wrist_3_joint' (revolute) moves between them; "
                   'ft_tare unchanged'), end
    # the UR driver's frame: tool0, the same axes as ft_sensor in the shipped URDF
    _, end = call_tare('tool0', (1.5, -2.0, 3.25))
    assert end == ('tare done: ft_tare = (1.5, -2, 3.25) N (wrenches in tool0 turned into '
                   "'ft_sensor' by the URDF)"), end
    # the ROS-Industrial flange: turned; the oracle's rotation from the URDF's rpy
    r_flange = _urdf_rotation(urdf, 'flange', 'wrist_3_link')
    r_ft = _urdf_rotation(urdf, 'ft_sensor', 'wrist_3_link')
    rotation = r_ft.T @ r_flange               # flange axes -> ft_sensor axes
    assert np.abs(rotation - np.eye(3)).max() > 0.5
    tared = np.array([2.5, -1.25, 4.0])
    _, end = call_tare('flange', rotation.T @ tared)
    assert end == ('tare done: ft_tare = (2.5, -1.25, 4) N (wrenches in flange turned into '
                   "'ft_sensor' by the URDF)"), end

    # samples: one in the flange frame gives the law's own command on the turned force
    assert _lifecycle(ros_node, 'activate', timeout=30.0), ctl.output()
    arm, law = load_arm_config('ur5e')
    setup = build_arm_law(arm, law, urdf)
    q, qd = np.array(arm.home), np.zeros(6)
    names = list(setup.model.joint_names)
    f_ft = np.array([0.5, -0.25, 18.0])   # pressing, in ft_sensor's axes, with the tared part

    def sample(stamp, frame, force):
        w = cv.make_wrench((0.0, 0.0), frame, stamp)
        w.wrench.force.x, w.wrench.force.y, w.wrench.force.z = (float(v) for v in force)
        pub_w.publish(w)
        pub_js.publish(cv.make_joint_state(names, q, qd, [0.0] * 6, stamp))
        _spin_until(ros_node, lambda: stamp in commands, ctl.output, 30.0)
        return np.array(commands[stamp])

    first = sample(0, 'flange', rotation.T @ (f_ft + tared))
    guard = ArmGuard(setup, SafetyConfig(), law.sample_period,
                     abs(law.f_nd_offset) + abs(law.f_nd_amplitude),
                     (arm.payload_mass_min, arm.payload_mass_max, arm.payload_inertia_max),
                     law.delta_e)
    from arc_force_control.core.sensing.tool_wrench import ToolWrench
    force = ToolWrench(setup.model, arm.ft_frame, urdf).sensor_rotation(q) @ f_ft
    expected = guard.step(0.0, q, qd, force).tau
    np.testing.assert_allclose(first, expected, rtol=1e-9, atol=1e-9)
    assert np.abs(expected).max() > 1.0
    # one in a frame a joint moves: refused, the held torque, the reason in the log
    held = sample(2_000_000, 'wrist_2_link', f_ft)
    np.testing.assert_array_equal(held, first)
    assert ctl.stop() == 0, ctl.output()
    assert ("sample refused: the wrench is in frame 'wrist_2_link', not the F/T sensor's "
            "'ft_sensor' (ft_frame)") in ctl.output()


@pytest.mark.parametrize('robot', ['ur5e', 'panda'])
def test_the_rotation_into_ft_frame_is_the_urdf_s_fixed_joints(robot):
    """Every link the URDF fixes to ft_frame: its rpy's rotation; every other link refused."""
    import xml.etree.ElementTree as ElementTree

    import numpy as np

    from arc_force_control.core.config.urdf_params import load_arm_config
    from arc_force_control.core.models.robot_description import load_description
    arm, _ = load_arm_config(robot)
    urdf = arm.load_urdf()
    tool = load_description(urdf, arm).tool
    last = {'ur5e': 'wrist_3_link', 'panda': 'panda_link7'}[robot]   # the last joint's body
    joints = {j.find('child').get('link'): j for j in ElementTree.fromstring(urdf).iter('joint')}
    links = {link for j in joints.values()
             for link in (j.find('child').get('link'), j.find('parent').get('link'))}

    def fixed_to_last(link):
        while link != last:
            if link not in joints or joints[link].get('type') != 'fixed':
                return False
            link = joints[link].find('parent').get('link')
        return True
    rigid = sorted(link for link in links if fixed_to_last(link))
    assert len(rigid) >= 4 and 'ft_sensor' in rigid, rigid
    r_ft = _urdf_rotation(urdf, 'ft_sensor', last)
    for link in rigid:
        got = tool.frame_rotation(link)
        expected = r_ft.T @ _urdf_rotation(urdf, link, last)
        np.testing.assert_allclose(np.eye(3) if got is None else got, expected, atol=1e-12)
    for link in sorted(links - set(rigid)):
        with pytest.raises(ValueError, match='does not fix .* to the F/T frame'):
            tool.frame_rotation(link)
    with pytest.raises(ValueError, match="'nowhere' is not a link of the URDF"):
        tool.frame_rotation('nowhere')


def test_the_guide_s_parameter_blocks_name_only_parameters_the_nodes_declare(tmp_path):
    """A name a node does not declare is dropped by rcl without a word: none in the docs."""
    import re

    import yaml

    from arc_force_control.core.config.params import NODE_SECTIONS, specs
    from arc_force_control.ros.arm_controller_node import ARM_CONTROLLER_SECTIONS
    from arc_force_control.ros.sim_node import ARM_SIM_SECTIONS
    declared = {
        'arc_controller': {n for cls in (*NODE_SECTIONS['arc_controller'],
                                         *ARM_CONTROLLER_SECTIONS) for n in specs(cls)},
        'arc_sim': {'robot', *(n for cls in (*NODE_SECTIONS['arc_sim'], *ARM_SIM_SECTIONS)
                               for n in specs(cls))}}
    docs = Path(__file__).resolve().parents[1] / 'docs'
    checked = 0
    for page in sorted(docs.glob('*.md')):
        for block in re.findall(r'```yaml\n(.*?)```', page.read_text(), flags=re.S):
            path = tmp_path / 'block.yaml'
            for node, names in declared.items():
                for key, section in (yaml.safe_load(block) or {}).items():
                    if key.rsplit('/', 1)[-1] not in (node, '**'):
                        continue
                    path.write_text(yaml.safe_dump({key: section}))
                    params = read_params_files([path], node)
                    unknown = sorted(set(params) - names - {'use_sim_time'})
                    assert not unknown, (page.name, key, unknown)
                    checked += bool(params)
    assert checked >= 2   # real_arm.md's and real_robot.md's arc_controller blocks


#: A cell file whose sections rank by rcl's rule: its /** after its node section, so it wins
#: (a reader that put /** first within a file would give k_z 310, 510 and lock_step).
TRICKY = ('arc_controller:\n  ros__parameters:\n    k_z: [310.0, 510.0]\n    d1: 7.0\n'
          '    mode: ac\n    timing: lock_step\n'
          "'/**':\n  ros__parameters:\n    timing: realtime\n    autostart: true\n"
          '    internals_every: 3\n    k_z: [300.0, 500.0]\n')


def test_the_launch_file_keeps_its_order_for_any_cell_file(tmp_path, context):
    """Package < params_file (by rcl's rule) < the arguments given < the run's needs."""
    import importlib.util

    import yaml
    root = Path(__file__).resolve().parents[1]
    spec = importlib.util.spec_from_file_location(
        'arc_launch', root / 'launch' / 'arc_force_control.launch.py')
    launch = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(launch)
    cell = tmp_path / 'cell.yaml'
    cell.write_text(TRICKY)
    for robot in ('scara', 'ur5e'):
        args = {**launch.ARGUMENTS, 'robot': robot, 'sim': 'false', 'params_file': str(cell),
                'controller': 'hybrid', 'record': 'r.mcap'}
        written = Path(launch.node_parameter_file(
            'arc_controller', launch.node_specs(args.__getitem__, str(CFG))[0][2]))
        doc = yaml.safe_load(written.read_text())
        assert list(doc) == [node_key('arc_controller')]
        # rclpy gives the node what the file says, at the root and in a namespace
        for namespace in ('/', '/arm1'):
            node = _live_all(context, ['--params-file', str(written)], namespace)
            got = {n: node[n] for n in ('mode', 'timing', 'autostart', 'internals_every',
                                        'k_z', 'd1')}
            assert got == {'mode': 'hybrid', 'timing': 'realtime', 'autostart': True,
                           'internals_every': 1, 'k_z': [300.0, 500.0], 'd1': 7.0}, robot
        written.unlink()


def test_a_run_s_own_values_win_over_any_cell_file(tmp_path, context):
    """arc-force-control run --params-file: the cell by rcl's rule, the run's values over it."""
    from arc_force_control.ros.bringup import run, RunSpec
    cell = tmp_path / 'cell.yaml'
    cell.write_text(TRICKY.replace('mode: ac', 'mode: arc'))
    result = run(RunSpec('s1', 'arc', duration=0.1, params_files=[str(cell)],
                         controller_params={'d2': 0.02}, log_dir=str(tmp_path),
                         internals_every=None))
    assert 'run complete: 51 samples' in result.sim_log and result.internals_every == 3
    files = [CFG / 'robot.yaml', CFG / 'controller.yaml', tmp_path / 'run_overrides.yaml']
    node = _live_all(context, [a for f in files for a in ('--params-file', str(f))], '/')
    assert read_params_files(files, 'arc_controller') == node
    assert (node['timing'], node['autostart'], node['k_z'], node['d1'], node['d2']) == (
        'lock_step', False, [300.0, 500.0], 7.0, 0.02)


def _live_all(context, args, namespace: str) -> dict:
    """Return every parameter rclpy gives a node named arc_controller with ``args``."""
    import rclpy
    node = rclpy.create_node('arc_controller', namespace=namespace, context=context,
                             cli_args=['--ros-args', *args], use_global_arguments=False,
                             automatically_declare_parameters_from_overrides=True,
                             start_parameter_services=False, enable_rosout=False)
    try:
        return {n: (list(p.value) if isinstance(p.value, (list, tuple)) else p.value)
                for n, p in node.get_parameters_by_prefix('').items()
                if n != 'start_type_description_service'}
    finally:
        node.destroy_node()
