"""
References from topics: the desired normal force and the desired position along the surface.

* ``~/reference/force``, geometry_msgs/WrenchStamped in the frame ``surface`` (x along the
  outer normal, y along the surface, Eq. 69): ``wrench.force.x`` is the desired normal force
  f_nd [N], negative while pushing.
* ``~/reference/motion``, trajectory_msgs/JointTrajectory with the one joint name ``r_p`` and
  one point: ``positions[0]`` is the desired r_pd [m].

Without either, the configured trajectories of Section IV apply. A new reference is taken at
the next sample through the law's filters (bumpless, rate-limited); one that would leave
contact or the workspace is refused with the reason and the last valid one kept (see
:mod:`arc_force_control.core.law.references`).
"""

from __future__ import annotations

from geometry_msgs.msg import WrenchStamped
from rclpy.qos import QoSProfile, ReliabilityPolicy
from trajectory_msgs.msg import JointTrajectory

from ..core.law.references import ReferenceRefused

__all__ = ['ReferenceInput', 'REFERENCE_FRAME', 'MOTION_JOINT']

REFERENCE_FRAME = 'surface'
MOTION_JOINT = 'r_p'


class ReferenceInput:
    """The controller's reference subscriptions and the targets waiting for the next sample."""

    def __init__(self, node) -> None:
        self.node = node
        self.pending: dict[str, float] = {}
        self.taken = 0
        self.refused = 0

    def subscriptions(self) -> list:
        """Create the two subscriptions on the node (reliable, keep-last 1)."""
        qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE)
        return [self.node.create_subscription(WrenchStamped, '~/reference/force',
                                              self._on_force, qos),
                self.node.create_subscription(JointTrajectory, '~/reference/motion',
                                              self._on_motion, qos)]

    def _refuse(self, text: str) -> None:
        self.refused += 1
        self.node.get_logger().warning(f'reference refused: {text}')
        self.node._status(1, f'reference refused: {text}; the last valid one is kept')

    def _on_force(self, msg: WrenchStamped) -> None:
        if msg.header.frame_id != REFERENCE_FRAME:
            self._refuse(f"force reference in frame '{msg.header.frame_id}', not "
                         f"'{REFERENCE_FRAME}'")
            return
        self.pending['force'] = float(msg.wrench.force.x)

    def _on_motion(self, msg: JointTrajectory) -> None:
        if list(msg.joint_names) != [MOTION_JOINT] or not msg.points \
                or len(msg.points[0].positions) != 1:
            self._refuse(f"motion reference must name the one joint '{MOTION_JOINT}' and give "
                         'one point with one position')
            return
        self.pending['motion'] = float(msg.points[0].positions[0])

    def apply(self, t: float) -> None:
        """Hand the waiting targets to the law at task time t [s]."""
        if not self.pending or self.node.guarded is None:
            return
        pending, self.pending = self.pending, {}
        for kind, target in pending.items():
            try:
                done = self.node.guarded.set_reference(kind, target, t)
            except ReferenceRefused as exc:
                self._refuse(str(exc))
                continue
            if done.endswith('already followed'):
                continue  # the same target published again: nothing to say
            self.taken += 1
            self.node.get_logger().info(done)
            self.node._status(0, done)
