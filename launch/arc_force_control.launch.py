"""
Launch the controller and the simulated robot, optionally with the recorder.

For full ROS 2 installs (``launch`` is not on the package index this package is tested
against; ``arc-force-control run`` does the same without it):

    ros2 launch arc_force_control arc_force_control.launch.py scenario:=s2 controller:=arc
    ros2 launch arc_force_control arc_force_control.launch.py sim:=false params_file:=arm.yaml

Arguments: ``scenario`` (s1, s2), ``controller`` (arc, drc, ac, hybrid, admittance),
``timing`` (lock_step, realtime), ``duration`` [s], ``params_file`` (an extra ROS parameter
file for both nodes, read last), ``sim`` (true: start the simulated robot; false: a real
arm's drivers publish the inputs), ``record`` (an .mcap path: start the recorder),
``autostart`` (true: the controller configures and activates itself; false: drive its
lifecycle services).
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

PACKAGE = 'arc_force_control'

#: The launch arguments and their defaults (the README lists the same).
ARGUMENTS = {
    'scenario': 's1',
    'controller': 'arc',
    'timing': 'lock_step',
    'duration': '10.0',
    'params_file': '',
    'sim': 'true',
    'record': '',
    'autostart': 'true',
}


def _nodes(context):
    share = get_package_share_directory(PACKAGE)
    config = os.path.join(share, 'config')

    def arg(name):
        return LaunchConfiguration(name).perform(context)

    extra = [arg('params_file')] if arg('params_file') else []
    timing = arg('timing')
    controller = Node(
        package=PACKAGE, executable='controller_node', name='arc_controller', output='screen',
        parameters=[os.path.join(config, 'robot.yaml'), os.path.join(config, 'controller.yaml'),
                    *extra, {'mode': arg('controller'), 'timing': timing,
                             'autostart': arg('autostart') == 'true'}])
    nodes = [controller]
    if arg('sim') == 'true':
        nodes.append(Node(
            package=PACKAGE, executable='sim_node', name='scara_sim', output='screen',
            parameters=[os.path.join(config, 'robot.yaml'), os.path.join(config, 'sim.yaml'),
                        os.path.join(config, 'scenarios', arg('scenario') + '.yaml'), *extra,
                        {'timing': timing, 'duration': float(arg('duration')),
                         'min_subscribers': 2 if arg('record') else 1,
                         'clock_subscribers': 1 if arg('record') else 0}]))
    if arg('record'):
        nodes.append(Node(package=PACKAGE, executable='recorder_node', name='arc_recorder',
                          output='screen', parameters=[{'output': arg('record')}]))
    return nodes


def generate_launch_description():
    """Declare the arguments and the nodes."""
    return LaunchDescription(
        [DeclareLaunchArgument(name, default_value=value) for name, value in ARGUMENTS.items()]
        + [OpaqueFunction(function=_nodes)])
