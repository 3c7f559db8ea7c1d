"""
An arm from its ``robot_description``: the URDF a ros2_control setup hands a controller.

:func:`load_description` builds what the law and the force sensor need from the URDF text
and the arm's configuration (:class:`~arc_force_control.core.config.urdf_params.ArmConfig`: its
frames and joints), and refuses, with the reason, what does not fit: an empty or unparsable
URDF, a configured joint that is not in it or is out of chain order, a tool or F/T frame
that is missing or not on the last arm joint's body, a base frame that moves with the arm,
an arm that is not 6 or 7 joints. Movable joints not configured (a gripper's fingers) are
locked at 0; a joint state that carries them is read by name. Needs the optional ``pin``
package.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .urdf_model import ArmModel
from ..config.params import ConfigError
from ..config.urdf_params import ArmConfig
from ..sensing.tool_wrench import ToolWrench

__all__ = ['RobotDescription', 'load_description']


class RobotDescription(NamedTuple):
    """What :func:`load_description` built: the model, the F/T sensor's tool side, the base."""

    model: ArmModel
    tool: ToolWrench
    base_rotation: np.ndarray      # (3, 3): the base frame's axes in the URDF's root frame
    base_translation: np.ndarray   # (3,) [m]: its origin in the root frame


def load_description(urdf: str, arm: ArmConfig) -> RobotDescription:
    """Return the arm of ``urdf`` at ``arm``'s frames and joints; ConfigError says why not."""
    if not urdf or not urdf.strip():
        raise ConfigError('robot_description is empty: give the URDF as the parameter '
                          'robot_description or publish it on /robot_description')
    try:
        model = ArmModel.from_urdf(urdf, arm.tool_frame, arm.joint_names)
    except ValueError as exc:
        raise ConfigError(f'robot_description: {exc}') from exc
    if model.n not in (6, 7):
        raise ConfigError(f'robot_description: the arm has {model.n} joints '
                          f'({", ".join(model.joint_names)}); the plane task needs 6 or 7 '
                          "(set 'joints' to the arm's own)")
    try:
        model.tool_placement()
        tool = ToolWrench(model, arm.ft_frame, urdf)
    except ValueError as exc:
        raise ConfigError(f'robot_description: {exc}') from exc
    pm = model.model
    if not pm.existFrame(arm.base_frame):
        raise ConfigError(f'robot_description: the base frame {arm.base_frame!r} is not in '
                          'the URDF')
    base = pm.frames[pm.getFrameId(arm.base_frame)]
    if base.parentJoint != 0:
        raise ConfigError(f'robot_description: the base frame {arm.base_frame!r} moves with '
                          f'joint {pm.names[base.parentJoint]!r}; the plane is given in a '
                          "frame fixed to the robot's root")
    return RobotDescription(model, tool, base.placement.rotation.copy(),
                            base.placement.translation.copy())
