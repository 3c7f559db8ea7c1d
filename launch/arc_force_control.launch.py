"""
Launch the controller and the simulated robot, optionally with the recorder.

For full ROS 2 installs (``launch`` is not on the package index this package is tested
against; ``arc-force-control run`` and ``reproduce`` do the same without it):

    ros2 launch arc_force_control arc_force_control.launch.py scenario:=s2 controller:=arc
    ros2 launch arc_force_control arc_force_control.launch.py robot:=ur5e scenario:=a2
    ros2 launch arc_force_control arc_force_control.launch.py robot:=panda sim:=false \
        params_file:=my_cell.yaml autostart:=false

Arguments: ``robot`` (scara: the paper's 2-DOF arm; ur5e, panda: the law on n joints, the
URDF from /robot_description), ``scenario`` (s1, s2 on the SCARA, a1, a2 on an arm; default
the first), ``controller`` (arc, drc, ac, hybrid, admittance; the baselines with their
tuned gains), ``timing`` (lock_step, realtime), ``duration`` [s], ``params_file`` (an extra
ROS parameter file for both nodes, read after the package's), ``sim`` (true: start the
simulated robot; false: a real arm's drivers publish the inputs and robot_state_publisher
the URDF), ``record`` (an .mcap path: start the recorder), ``autostart`` (true: the
controller configures and activates itself; false: drive its lifecycle services).

Precedence, lowest first: the package's parameter files, ``params_file`` (whether its
sections are keyed by node name or ``/**``: the package's files key each node ``/**/<name>``
alone, so rcl applies it after them), the arguments given on the command line
(``controller``, ``timing``, ``autostart`` count only when given), and what the run itself
needs (the recorder's subscribers, every sample's internals when recording). Each node gets
one file with its parameters merged in that order (:func:`node_parameter_file`).

With ``robot:=ur5e|panda sim:=true`` the controller gets the sim's F/T reading in free air
at the start posture as ``ft_tare`` and a 30 Hz force low-pass, as ``reproduce --robot``
does; on a real arm set ``ft_tare`` (or call ``~/tare`` in free air) in ``params_file``.
"""

import os

PACKAGE = 'arc_force_control'

#: The launch arguments and their defaults (docs/nodes.md lists the same).
#: ``controller``, ``timing`` and ``autostart`` default to '' (not given): the parameter files'
#: value stands (the package's: arc, lock_step, true; a ``params_file``'s, if it sets one).
ARGUMENTS = {
    'robot': 'scara',
    'scenario': '',
    'controller': '',
    'timing': '',
    'duration': '10.0',
    'params_file': '',
    'sim': 'true',
    'record': '',
    'autostart': '',
}
ARMS = ('ur5e', 'panda')


def node_specs(arg, config: str) -> list:
    """
    Return the nodes to start as (executable, name, parameters) for the arguments ``arg``.

    ``arg(name)`` gives an argument's value; ``config`` is the package's config folder.
    Pure, so a test can check it without the launch package.
    """
    robot, timing = arg('robot'), arg('timing')
    law = arg('controller') or 'arc'   # the tuned gains' file, when a baseline is named
    if robot not in ('scara', *ARMS):
        raise ValueError(f'robot:={robot} is not one of scara, {", ".join(ARMS)}')
    extra = [arg('params_file')] if arg('params_file') else []
    record = arg('record')
    # explicit arguments win over the files, params_file included; what the run itself
    # needs (the recorder's subscribers, every sample's internals) comes last of all
    given = {k: v for k, v in (('mode', arg('controller')), ('timing', timing)) if v}
    if arg('autostart'):
        given['autostart'] = arg('autostart') == 'true'
    sim_given = {'timing': timing} if timing else {}
    sim_run = {'robot': robot, 'duration': float(arg('duration')),
               'min_subscribers': 2 if record else 1, 'clock_subscribers': 1 if record else 0}
    ctrl_run = {'internals_every': 1} if record else {}   # a recording is for analysis
    if robot == 'scara':
        scenario = arg('scenario') or 's1'
        controller = ('controller_node', 'arc_controller', [
            os.path.join(config, 'robot.yaml'), os.path.join(config, 'controller.yaml'),
            *extra, given, ctrl_run])
        sim = ('sim_node', 'arc_sim', [
            os.path.join(config, 'robot.yaml'), os.path.join(config, 'sim.yaml'),
            os.path.join(config, 'scenarios', scenario + '.yaml'), *extra, sim_given, sim_run])
    else:
        arms = os.path.join(config, 'arms')
        scenario = arg('scenario') or 'a1'
        tuned = os.path.join(arms, 'tuned', f'{robot}_{law}.yaml')
        files = [os.path.join(arms, 'law.yaml'), os.path.join(arms, f'{robot}.yaml')]
        if law in ('hybrid', 'admittance') and os.path.isfile(tuned):
            files.append(tuned)
        if arg('sim') == 'true':   # the simulated arm's own F/T reading in free air
            ctrl_run.update(ft_tare=_free_air(robot, scenario), force_lowpass=30.0)
        controller = ('arm_controller_node', 'arc_controller', [*files, *extra, given, ctrl_run])
        sim = ('sim_node', 'arc_sim', [
            os.path.join(arms, f'{robot}.yaml'), os.path.join(arms, 'plant', f'{robot}.yaml'),
            os.path.join(arms, 'scenarios', scenario + '.yaml'), *extra, sim_given, sim_run])
    nodes = [controller]
    if arg('sim') == 'true':
        nodes.append(sim)
    if record:
        nodes.append(('recorder_node', 'arc_recorder', [{'output': record}]))
    return nodes


def node_parameter_file(name: str, parameters: list) -> str:
    """
    Write one node's parameters, merged in the list's order, to a file keyed ``/**/<name>``.

    The files by rcl's rule (:func:`~arc_force_control.core.config.params.read_params_files`), each
    dict over what comes before it: the arguments' values win over any ``params_file``,
    whatever its keys. Passed to launch_ros as they are, a dict would be a ``/**`` section,
    which updates a ``params_file``'s own ``/**`` section in place and so loses to a
    node-keyed section that file has after it. Keyed by the node's name in any namespace,
    the merged file applies under a pushed namespace too.
    """
    import tempfile

    import yaml

    from arc_force_control.core.config.params import node_key, read_params_files
    merged = read_params_files(parameters, name)
    with tempfile.NamedTemporaryFile('w', prefix=f'{name}_', suffix='.yaml',
                                     delete=False) as f:
        yaml.safe_dump({node_key(name): {'ros__parameters': merged}}, f)
    return f.name


def _free_air(robot: str, scenario: str) -> list:
    """Return the arm sim's F/T force in free air at home: the controller's ft_tare."""
    from arc_force_control.ros.bringup import free_air_tare, RunSpec
    return free_air_tare(RunSpec(scenario, robot=robot))


def _nodes(context):
    from ament_index_python.packages import get_package_share_directory
    from launch.substitutions import LaunchConfiguration
    from launch_ros.actions import Node
    config = os.path.join(get_package_share_directory(PACKAGE), 'config')

    def arg(name):
        return LaunchConfiguration(name).perform(context)
    return [Node(package=PACKAGE, executable=exe, name=name, output='screen',
                 parameters=[node_parameter_file(name, parameters)])
            for exe, name, parameters in node_specs(arg, config)]


def generate_launch_description():
    """Declare the arguments and the nodes."""
    from launch import LaunchDescription
    from launch.actions import DeclareLaunchArgument, OpaqueFunction
    return LaunchDescription(
        [DeclareLaunchArgument(name, default_value=value) for name, value in ARGUMENTS.items()]
        + [OpaqueFunction(function=_nodes)])
