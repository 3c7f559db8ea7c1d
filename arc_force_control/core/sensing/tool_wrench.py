"""
The contact force at the tool tip from a wrist F/T sensor's wrench.

A real arm's force sensor sits at the flange: what it reads (the robot side's wrench on the
tool side, in its own frame, the moment about its origin) is the contact force plus the
weight and inertia of everything beyond it, the probe (known, from the URDF's links below
the F/T frame) and a payload (unknown: the law's estimate of it). The law takes F, the force
the tool exerts on the surface, in the base frame. Newton on the tool side (mass m, centre
of mass c, acceleration a), with f_ft, tau_ft what the sensor reads and R_ft its frame::

    F = R_ft f_ft + m g - m a                                       (the force)
    R_ft tau_ft = (p_tip - p_ft) x F - (c - p_ft) x m (g - a) + ...  (the moment)

:class:`ToolWrench` takes the quasi-static part, a = 0: a controller measures no joint
accelerations. Held still it is exact (the plant's sensor gives the contact force to 1e-15
with the true payload). Moving, its error is the tool side's m a: on a1 once the start's
transient has settled, 0.15 N for the UR5e's 2.15 kg tool side; while the tool rings at the
start, several newtons (7.8 N at the first sample, still 3.6 N at 0.1 s, settled within
2 s), a disturbance the law must then cover. A tip force sensor has no such term.

The moment is not used by the law: its residual against the moment of F at the tool tip is
a check that the contact is at the tip (a force taken elsewhere on the tool leaves a moment
the tip's force cannot explain), returned for a caller to report. The signs are MuJoCo's
sensors' (what the robot side exerts on the tool side); a vendor's driver may report the
opposite (the load on the tool) or subtract a configured payload itself: a node taking a
real sensor must say which. Needs the optional ``pin`` package.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pinocchio as pin

__all__ = ['ToolWrench', 'ContactEstimate', 'payload_inertia']


class ContactEstimate(NamedTuple):
    """
    The contact estimate of one sample.

    ``force`` (3,) [N]: F, the force the tool exerts at its tip, base frame.
    ``moment_residual`` (3,) [N m]: the sensor's moment less that of F at the tip and of the
    tool side's weight, base frame, about the sensor.
    """

    force: np.ndarray
    moment_residual: np.ndarray


def payload_inertia(params) -> pin.Inertia:
    """Return the pinocchio Inertia of 10 inertial parameters (the last joint's frame)."""
    return pin.Inertia.FromDynamicParameters(np.asarray(params, dtype=float))


def _joint_tree(urdf: str) -> dict[str, tuple[str, str, str]]:
    """
    Return the URDF's tree: each child link -> (its joint's name, the joint's type, parent link).

    ValueError if the URDF does not parse.
    """
    import xml.etree.ElementTree as ElementTree
    try:
        root = ElementTree.fromstring(urdf)
    except ElementTree.ParseError as exc:
        raise ValueError(f'the URDF does not parse: {exc}') from exc
    tree = {}
    for joint in root.iter('joint'):
        parent, child = joint.find('parent'), joint.find('child')
        if parent is None or child is None:
            continue
        tree[child.get('link')] = (joint.get('name'), joint.get('type'), parent.get('link'))
    return tree


def _subtree_joints(tree: dict, link: str) -> tuple[set, set]:
    """
    Return (the URDF joints that create ``link`` and the links below it, those links' names).

    ``tree``: :func:`_joint_tree`'s. ValueError if the URDF has no such link.
    """
    children: dict[str, list] = {}
    for child, (_, _, parent) in tree.items():
        children.setdefault(parent, []).append(child)
    if link not in tree and link not in children:
        raise ValueError(f'the F/T frame {link!r} is not a link of the URDF')
    links, stack = set(), [link]
    while stack:
        name = stack.pop()
        links.add(name)
        stack.extend(children.get(name, ()))
    return {tree[name][0] for name in links if name in tree}, links


def _moving_joints(tree: dict, a: str, b: str) -> list[tuple[str, str]]:
    """Return (name, type) of every joint between links ``a`` and ``b`` that is not fixed."""
    def up(link: str) -> list[str]:
        chain = [link]
        while chain[-1] in tree:
            chain.append(tree[chain[-1]][2])
        return chain
    above_a, above_b = up(a), up(b)
    common = next(link for link in above_a if link in set(above_b))
    path = above_a[:above_a.index(common)] + above_b[:above_b.index(common)]
    return [tree[link][:2] for link in path if tree[link][1] != 'fixed']


class ToolWrench:
    """
    The quasi-static tool-side model of the module docstring for one arm and F/T frame.

    Parameters
    ----------
    model : ArmModel
        The arm at its tool frame (the contact point).
    ft_frame : str
        The sensor's link; it and every link below it in the URDF (by fixed joints, or by
        joints the model locks, a gripper's) are the tool side, which must carry the tool.
    urdf : str
        The URDF text the model was built from (its tree tells what is below the sensor).

    """

    def __init__(self, model, ft_frame: str, urdf: str) -> None:
        pm = model.model
        if not pm.existFrame(ft_frame):
            raise ValueError(f'the F/T frame {ft_frame!r} is not in the URDF')
        self.model = model
        self._ft = pm.getFrameId(ft_frame)
        self._last = pm.njoints - 1
        if pm.frames[self._ft].parentJoint != self._last:
            raise ValueError(f"the F/T frame {ft_frame!r} is not on the last joint's body")
        # the tool side: the F/T link and every link below it in the URDF's tree (fixed or
        # locked joints alike), as the sensor sees them. pinocchio keeps each such link's
        # inertia on the frame of the joint that creates it, placed in the last joint's frame
        self._tree = _joint_tree(urdf)
        creators, below = _subtree_joints(self._tree, ft_frame)
        if model.tool_frame not in below and model.tool_frame != ft_frame:
            raise ValueError(f'the tool frame {model.tool_frame!r} is not below the F/T frame '
                             f'{ft_frame!r}: the sensor must carry the tool')
        tool = pin.Inertia.Zero()
        for f in pm.frames:
            if f.name in creators and f.parentJoint == self._last:
                tool += f.placement.act(f.inertia)
        self.tool = tool
        self.gravity = np.array(pm.gravity.linear, dtype=float)
        self._tip = pm.getFrameId(model.tool_frame)
        self._data = pm.createData()
        self.ft_frame = ft_frame
        self._rotations: dict = {ft_frame: None}   # frame -> rotation, or why it is refused

    def frame_rotation(self, frame: str) -> np.ndarray | None:
        """
        Return R (3, 3) that turns a vector in ``frame`` into the F/T frame's axes.

        None for the F/T frame itself (nothing to turn). ``frame`` must be a link the URDF
        fixes to the sensor's, through fixed joints only: then R is constant (on the packaged
        UR5e, tool0, the frame ur_robot_driver reports its wrench in, is ft_sensor's,
        identity; the ROS-Industrial flange is turned). A force turns by R alone; a moment
        would need the offset too. ValueError, saying why, for a frame that is not a link of
        the URDF or that a moving joint separates from the sensor's. Each answer is kept:
        a wrench's frame is asked for every sample.
        """
        if frame in self._rotations:
            value = self._rotations[frame]
        else:
            value = self._rotation_of(frame)
            if len(self._rotations) < 64:   # a stream of made-up frame ids stays bounded
                self._rotations[frame] = value
        if isinstance(value, str):
            raise ValueError(value)
        return value

    def _rotation_of(self, frame: str) -> np.ndarray | str:
        """Return R of :meth:`frame_rotation`, or the reason it is refused."""
        pm = self.model.model
        if frame not in self._tree and frame not in {p for _, _, p in self._tree.values()}:
            return f'{frame!r} is not a link of the URDF'
        moving = _moving_joints(self._tree, frame, self.ft_frame)
        if moving:
            joints = ', '.join(f'{name!r} ({kind})' for name, kind in moving)
            return (f'the URDF does not fix {frame!r} to the F/T frame {self.ft_frame!r}: '
                    f'{joints} {"moves" if len(moving) == 1 else "move"} between them')
        if not pm.existFrame(frame):
            return f'the arm model has no frame {frame!r}'
        placed = pm.frames[pm.getFrameId(frame)]
        sensor = pm.frames[self._ft]
        if placed.parentJoint != sensor.parentJoint:   # fixed in the URDF, not in the model
            return (f'the arm model does not carry {frame!r} with the F/T frame '
                    f'{self.ft_frame!r}')
        return sensor.placement.rotation.T @ placed.placement.rotation

    def sensor_rotation(self, q) -> np.ndarray:
        """Return R_ft (3, 3): the sensor's axes in the base frame at q."""
        pm, d = self.model.model, self._data
        pin.framesForwardKinematics(pm, d, np.asarray(q, dtype=float))
        return d.oMf[self._ft].rotation.copy()

    def contact(self, q, f_ft, tau_ft, payload: pin.Inertia | None = None
                ) -> ContactEstimate:
        """
        Return F and the moment residual from the sensor's (f_ft, tau_ft) at q.

        ``payload``: the load's inertia in the last joint's frame (the law's estimate, see
        :func:`payload_inertia`); None: the tool side is the URDF's links alone.
        """
        pm, d = self.model.model, self._data
        pin.framesForwardKinematics(pm, d, np.asarray(q, dtype=float))
        side = self.tool if payload is None else self.tool + payload
        ft = d.oMf[self._ft]
        r_ft, p_ft = ft.rotation, ft.translation
        p_tip = d.oMf[self._tip].translation
        weight = side.mass * self.gravity
        force = r_ft @ np.asarray(f_ft, dtype=float) + weight
        com = d.oMi[self._last].act(side.lever)
        moment = np.cross(p_tip - p_ft, force) - np.cross(com - p_ft, weight)
        return ContactEstimate(force, r_ft @ np.asarray(tau_ft, dtype=float) - moment)
