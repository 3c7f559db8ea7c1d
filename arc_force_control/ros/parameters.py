"""
ROS parameters from the config schema: declaration, descriptors, validation of changes.

Each field of a node's config sections
(:data:`~arc_force_control.core.config.params.NODE_SECTIONS`) becomes a declared parameter whose
descriptor carries the field's description, unit and range; ``--params-file`` and ``-p`` values
arrive through the declaration. A change through the parameter services is validated by building
the new dataclass: a value out of range or inconsistent with the others is refused with the
dataclass's reason and nothing changes.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Callable, Iterable

from rcl_interfaces.msg import (FloatingPointRange, ParameterDescriptor, ParameterType,
                                SetParametersResult)
from rclpy.node import Node
from rclpy.parameter import Parameter

from ..core.config.params import ConfigError, Spec, specs
from ..core.config.urdf_params import ROBOTS

__all__ = ['ParameterBridge', 'declare_robot']


def _ros_type(default) -> int:
    if isinstance(default, bool):
        return ParameterType.PARAMETER_BOOL
    if isinstance(default, int):
        return ParameterType.PARAMETER_INTEGER
    if isinstance(default, str):
        return ParameterType.PARAMETER_STRING
    if isinstance(default, tuple):
        if default and isinstance(default[0], str):
            return ParameterType.PARAMETER_STRING_ARRAY
        return ParameterType.PARAMETER_DOUBLE_ARRAY
    return ParameterType.PARAMETER_DOUBLE


def _descriptor(name: str, spec: Spec, default, read_only: bool) -> ParameterDescriptor:
    text = spec.description
    if spec.unit:
        text += f' [{spec.unit}]'
    if spec.length is not None:
        text += f'; {spec.length} elements'
    if not isinstance(default, (str, bool)) and not (isinstance(default, tuple) and default
                                                     and isinstance(default[0], str)):
        text += f'; allowed {spec.range_text()}'
    elif spec.choices:
        text += f'; {spec.range_text()}'
    if read_only:
        text += '; read-only while the node runs'
    d = ParameterDescriptor(name=name, type=_ros_type(default), description=text,
                            read_only=read_only)
    if (isinstance(default, float) and spec.lo is not None and spec.hi is not None
            and math.isfinite(spec.lo) and math.isfinite(spec.hi)):
        # ROS ranges are closed; open ends are enforced by the dataclass validation.
        d.floating_point_range = [FloatingPointRange(from_value=float(spec.lo),
                                                     to_value=float(spec.hi), step=0.0)]
    if spec.choices:
        d.additional_constraints = 'one of: ' + ', '.join(spec.choices)
    return d


def _from_ros(value, default):
    if isinstance(default, tuple):
        return tuple(value)
    return value


def _to_ros(value):
    return list(value) if isinstance(value, tuple) else value


class ParameterBridge:
    """
    Declares a node's config sections as parameters and keeps validated configs of them.

    Parameters
    ----------
    node : rclpy.node.Node
    sections : sequence of config classes
        E.g. (GeometryConfig, ControllerConfig, ControllerNodeConfig).
    read_only : iterable of str
        Parameters that cannot change while the node runs.
    on_change : callable(dict of section class -> new config), optional
        Called after a change has been accepted.

    """

    def __init__(self, node: Node, sections: Iterable[type], read_only: Iterable[str] = (),
                 on_change: Callable[[dict], None] | None = None) -> None:
        self.node = node
        self.sections = tuple(sections)
        self.read_only = set(read_only)
        self.on_change = on_change
        self.owner: dict[str, type] = {}
        for cls in self.sections:
            for name in specs(cls):
                if name in self.owner:
                    raise ValueError(f'parameter {name} is in two sections')
                self.owner[name] = cls
        self.configs: dict[type, object] = {}
        for cls in self.sections:
            values = {}
            for f in dataclasses.fields(cls):
                spec = f.metadata['spec']
                if node.has_parameter(f.name):   # declared before: the robot, which
                    p = node.get_parameter(f.name)  # chose these sections
                else:
                    desc = _descriptor(f.name, spec, f.default, f.name in self.read_only)
                    p = node.declare_parameter(f.name, _to_ros(f.default), desc)
                values[f.name] = _from_ros(p.value, f.default)
            try:
                self.configs[cls] = cls(**values)
            except ConfigError as exc:
                raise ConfigError(f'{node.get_name()}: {exc}') from None
        node.add_on_set_parameters_callback(self._on_set)

    def get(self, cls: type):
        """Return the current config of section ``cls``."""
        return self.configs[cls]

    def _on_set(self, params: list[Parameter]) -> SetParametersResult:
        changes: dict[type, dict] = {}
        for p in params:
            cls = self.owner.get(p.name)
            if cls is None:  # use_sim_time and other ROS parameters
                continue
            default = getattr(cls, p.name)
            changes.setdefault(cls, {})[p.name] = _from_ros(p.value, default)
        if not changes:
            return SetParametersResult(successful=True)
        try:
            candidate = {cls: self.configs[cls].replace(**c) for cls, c in changes.items()}
        except (ConfigError, TypeError) as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        self.configs.update(candidate)
        if self.on_change is not None:
            self.on_change(candidate)
        return SetParametersResult(successful=True)


def declare_robot(node: Node, default: str = 'scara') -> str:
    """
    Declare the read-only parameter ``robot`` and return it: which robot the node serves.

    Declared before the robot's sections, which depend on it (ConfigError for a robot the
    package does not have, with the ones it has).
    """
    desc = ParameterDescriptor(
        name='robot', type=ParameterType.PARAMETER_STRING, read_only=True,
        description=('the robot: scara (the closed form of the Section IV SCARA) or an arm '
                     'whose URDF ships with the package (ur5e, panda; or the file of the urdf '
                     'parameter); one of: ' + ', '.join(ROBOTS) + '; read-only while the node '
                     'runs'),
        additional_constraints='one of: ' + ', '.join(ROBOTS))
    robot = node.declare_parameter('robot', default, desc).value
    if robot not in ROBOTS:
        raise ConfigError(f'{node.get_name()}: robot = {robot!r} is not one of the robots of '
                          f'the package, {", ".join(ROBOTS)}')
    return robot


def refuse_other_robot(node: Node, robot: str, own: Iterable[type], other: Iterable[type]):
    """
    Refuse (ConfigError) parameters of the other kind of robot only, given to this node.

    ``own``, ``other``: the sections of this robot and of the other kind. A file of an arm's
    (``tool_frame``, ``home``, ...) given to a node whose ``robot`` is the SCARA, or the
    reverse, would otherwise be dropped without a word (ROS ignores an override it never
    declares): the node would run another robot than the file describes.
    """
    given = set(getattr(node, '_parameter_overrides', {}))
    mine = {n for cls in own for n in specs(cls)}
    foreign = sorted(given & {n for cls in other for n in specs(cls)} - mine)
    if foreign:
        raise ConfigError(
            f'{node.get_name()}: robot = {robot!r}, but it was given parameters of the other '
            f'kind of robot ({", ".join(foreign[:6])}{", ..." if len(foreign) > 6 else ""}): '
            'set robot to the one the files describe (scara, or an arm: ur5e, panda)')
