"""
Message <-> numbers: every conversion between ROS messages and the core lives here.

Inputs are validated at this edge: a message the law must not see raises
:class:`InputError` (a ``ValueError``) whose text names the problem.

Effort commands carry the stamp of the sample they answer in their layout: one dimension
``MultiArrayDimension(label='stamp_ns=<integer ns>', size=2, stride=2)``. ros2_control's
``forward_command_controller`` reads ``data`` only, so the stamp costs a consumer nothing,
and it travels with the torques in one message (a stamped companion topic would need
pairing of its own). The sim takes a lock-step command only as the reply to its sample, and
the recorder logs each command at its own sample's time.
"""

from __future__ import annotations

from array import array
import math
from typing import Iterable, Sequence

from builtin_interfaces.msg import Time
from geometry_msgs.msg import WrenchStamped
from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

from ..cdr import CdrError, CommandRecord, decode_command, label_stamp, STAMP_LABEL, WrenchRecord
from ..core.safety.input_guard import RejectedInput

__all__ = ['InputError', 'decode_raw', 'stamp_to_ns', 'ns_to_stamp', 'joint_state_to_arrays',
           'wrench_to_force_xy', 'make_joint_state', 'make_wrench', 'make_effort_command',
           'effort_command_to_tau', 'command_stamp', 'command_stamp_from_cdr', 'make_clock',
           'InternalsMessage', 'internals_to_columns', 'SampleMessages',
           'EffortCommand',
           'STAMP_LABEL']


class InputError(RejectedInput):
    """A message that must not reach the law: its text says why."""


def decode_raw(data: bytes, decode, msg_type):
    """
    Return a raw subscription's message: ``decode``'s record (see ``cdr``), else rclpy's.

    The nodes take their inputs as CDR bytes (rclpy building a message object cost more
    than the law does); what the struct decoder cannot read goes the generic way. Raises
    InputError for bytes neither reads.
    """
    try:
        return decode(data)
    except CdrError:
        pass
    try:
        return deserialize_message(data, msg_type)
    except Exception as exc:  # noqa: BLE001 - whatever the generic decoder raises
        raise InputError(f'undecodable {msg_type.__name__} ({len(data)} bytes): {exc}'
                         ) from None


def stamp_to_ns(stamp: Time) -> int:
    """builtin_interfaces/Time -> integer nanoseconds."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def ns_to_stamp(ns: int) -> Time:
    """Integer nanoseconds -> builtin_interfaces/Time."""
    return Time(sec=int(ns // 1_000_000_000), nanosec=int(ns % 1_000_000_000))


def _finite(values: Iterable[float], what: str) -> None:
    for i, v in enumerate(values):
        if not math.isfinite(v):
            raise InputError(f'{what}[{i}] = {v!r} is not finite')


def joint_state_to_arrays(msg: JointState, joints: Sequence[str]
                          ) -> tuple[tuple[float, float], tuple[float, float]]:
    """
    Positions and velocities of ``joints`` from a JointState, in that order.

    The order is taken from ``msg.name``, never assumed, and joints that are not in
    ``joints`` (a gripper's fingers, other axes of a joint_state_broadcaster) are ignored.
    Raises InputError for a missing joint (named), repeated names, arrays whose lengths
    differ from ``name``, or a non-finite value of a configured joint.
    """
    names = msg.name
    if len(names) == 2 and names[0] == joints[0] and names[1] == joints[1] \
            and len(msg.position) == 2 and len(msg.velocity) == 2:  # the usual message
        p, v = msg.position, msg.velocity
        q, qd = (float(p[0]), float(p[1])), (float(v[0]), float(v[1]))
        _finite(q, 'position')
        _finite(qd, 'velocity')
        return q, qd
    names = list(names)
    n = len(names)
    if len(msg.position) != n or len(msg.velocity) != n:
        raise InputError(f'JointState arrays do not match its {n} names: position has '
                         f'{len(msg.position)}, velocity {len(msg.velocity)}')
    if len(set(names)) != n:
        raise InputError(f'JointState names repeat: {names}')
    try:
        idx = [names.index(j) for j in joints]
    except ValueError:
        missing = [j for j in joints if j not in names]
        raise InputError(f'JointState lacks joint(s) {missing} of {list(joints)}') from None
    q = (float(msg.position[idx[0]]), float(msg.position[idx[1]]))
    qd = (float(msg.velocity[idx[0]]), float(msg.velocity[idx[1]]))
    _finite(q, 'position')
    _finite(qd, 'velocity')
    return q, qd


def wrench_to_force_xy(msg: WrenchStamped) -> tuple[float, float]:
    """
    Force (x, y) [N] the end effector exerts on the surface, base frame.

    The SCARA is planar: the z force and the torques are not used. Raises InputError for a
    non-finite force. ``msg`` is a WrenchStamped or its ``cdr.WrenchRecord``.
    """
    if type(msg) is WrenchRecord:
        x, y, z = msg.force
    else:
        f = msg.wrench.force
        x, y, z = f.x, f.y, f.z
    _finite((x, y, z), 'wrench.force')
    return float(x), float(y)


def make_joint_state(joints: Sequence[str], q: Sequence[float], qd: Sequence[float],
                     effort: Sequence[float], stamp_ns: int) -> JointState:
    """Build a JointState of the SCARA with one stamp."""
    msg = JointState()
    msg.header.stamp = ns_to_stamp(stamp_ns)
    msg.name = list(joints)
    msg.position = [float(v) for v in q]
    msg.velocity = [float(v) for v in qd]
    msg.effort = [float(v) for v in effort]
    return msg


def make_wrench(force_xy: Sequence[float], frame_id: str, stamp_ns: int) -> WrenchStamped:
    """Build the contact force as a WrenchStamped in ``frame_id`` (planar: no z, torque)."""
    msg = WrenchStamped()
    msg.header.stamp = ns_to_stamp(stamp_ns)
    msg.header.frame_id = frame_id
    msg.wrench.force.x = float(force_xy[0])
    msg.wrench.force.y = float(force_xy[1])
    return msg


def make_effort_command(tau: Sequence[float], stamp_ns: int | None = None
                        ) -> Float64MultiArray:
    """
    Joint torques [N m] as the ros2_control effort controller's command.

    With ``stamp_ns``, the stamp of the sample the command answers goes into the layout
    (see the module docstring).
    """
    msg = Float64MultiArray()
    msg.data = [float(v) for v in tau]
    if stamp_ns is not None:
        n = len(msg.data)
        msg.layout.dim = [MultiArrayDimension(label=f'{STAMP_LABEL}{int(stamp_ns)}', size=n,
                                              stride=n)]
    return msg


def effort_command_to_tau(msg: Float64MultiArray | CommandRecord, n: int = 2
                          ) -> tuple[float, ...]:
    """Joint torques from an effort command; InputError for a wrong length or non-finite."""
    data = msg.data
    if len(data) != n:
        raise InputError(f'effort command has {len(data)} values, expected {n}')
    _finite(data, 'effort command')
    return tuple(float(v) for v in data)


def _parse_stamp(label: str) -> int | None:
    return label_stamp(label)


def command_stamp(msg: Float64MultiArray | CommandRecord) -> int | None:
    """Return the sample stamp [ns] an effort command carries, or None if unstamped."""
    if type(msg) is CommandRecord:
        return _parse_stamp(msg.labels[0]) if msg.labels else None
    dims = msg.layout.dim
    return _parse_stamp(dims[0].label) if len(dims) else None


def command_stamp_from_cdr(data: bytes) -> int | None:
    """:func:`command_stamp` read from a Float64MultiArray's CDR bytes (None if unreadable)."""
    try:
        return command_stamp(decode_command(data))
    except CdrError:
        return None


def make_clock(stamp_ns: int) -> Clock:
    """/clock message for simulated time."""
    return Clock(clock=ns_to_stamp(stamp_ns))


class EffortCommand:
    """
    The controller's command message, allocated once and refilled each sample.

    The same message :func:`make_effort_command` builds, without constructing a message and
    its layout on the critical path.
    """

    def __init__(self, n: int = 2) -> None:
        self.msg = make_effort_command((0.0,) * n, 0)
        self._dim = self.msg.layout.dim[0]

    def fill(self, tau: Sequence[float], stamp_ns: int | None) -> Float64MultiArray:
        """Set the torques [N m] and the sample stamp; returns the (reused) message."""
        self.msg.data = array('d', tau)
        self._dim.label = '' if stamp_ns is None else f'{STAMP_LABEL}{int(stamp_ns)}'
        return self.msg


class SampleMessages:
    """
    A sim's three messages of a sample, allocated once and refilled: no per-sample allocation.

    /joint_states of the robot's joints, the force sensor's wrench (force and moment, in its
    own frame ``frame_id``), /clock.
    """

    def __init__(self, joints: Sequence[str], frame_id: str) -> None:
        n = len(joints)
        self.joint_state = make_joint_state(joints, (0.0,) * n, (0.0,) * n, (0.0,) * n, 0)
        self.wrench = make_wrench((0.0, 0.0), frame_id, 0)
        self.clock = make_clock(0)

    def fill(self, q: Sequence[float], qd: Sequence[float], effort: Sequence[float],
             force: Sequence[float], torque: Sequence[float], stamp_ns: int) -> None:
        """Set every message to the sample's values and stamp."""
        sec, nsec = int(stamp_ns // 1_000_000_000), int(stamp_ns % 1_000_000_000)
        js = self.joint_state
        js.header.stamp.sec, js.header.stamp.nanosec = sec, nsec
        js.position = array('d', q)  # an array('d') is taken as it is, not checked per value
        js.velocity = array('d', qd)
        js.effort = array('d', effort)
        w = self.wrench
        w.header.stamp.sec, w.header.stamp.nanosec = sec, nsec
        f, m = w.wrench.force, w.wrench.torque
        f.x, f.y, f.z = float(force[0]), float(force[1]), float(force[2])
        m.x, m.y, m.z = float(torque[0]), float(torque[1]), float(torque[2])
        self.clock.clock.sec, self.clock.clock.nanosec = sec, nsec


class InternalsMessage:
    """
    The law's internals as a self-describing message on ``/arc_controller/internals``.

    A sensor_msgs/JointState whose ``name[i]`` is the name of an internal (the fields of
    :class:`~arc_force_control.core.law.scara_setup.ArcDiagnostics`: r_pr, f_nr, e_f, z2_f,
    theta_hat,
    ...) and ``position[i]`` its value in SI units, stamped with the sample's time; velocity
    and effort are empty. A standard type every ROS tool and bag reader decodes, with the
    names carried in each message, so no reader needs this package's source.
    """

    def __init__(self, names: Sequence[str], frame_id: str = '') -> None:
        self.names = list(names)
        self.msg = JointState()
        self.msg.name = self.names
        self.msg.header.frame_id = frame_id

    def fill(self, values: Sequence[float], stamp_ns: int) -> JointState:
        """Set the values and stamp; returns the (reused) message."""
        stamp = self.msg.header.stamp
        stamp.sec, stamp.nanosec = int(stamp_ns // 1_000_000_000), int(stamp_ns % 1_000_000_000)
        self.msg.position = array('d', values)
        return self.msg


def internals_to_columns(messages: Sequence[JointState]) -> dict[str, list[float]]:
    """Columns {name: values} plus 't' [s] from a sequence of internals messages."""
    if not messages:
        return {}
    names = list(messages[0].name)
    cols: dict[str, list[float]] = {n: [] for n in names}
    cols['t'] = []
    for m in messages:
        if list(m.name) != names:
            raise InputError('internals messages changed their names mid-run')
        cols['t'].append(stamp_to_ns(m.header.stamp) * 1e-9)
        for n, v in zip(names, m.position):
            cols[n].append(v)
    return cols
