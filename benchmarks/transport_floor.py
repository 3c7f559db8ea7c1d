"""
The lock-step transport's own cost: the run's message pattern with no law and no plant.

Two processes. ``plant`` publishes a JointState, a WrenchStamped and a Clock per sample (one
stamp) and waits for a Float64MultiArray reply before the next sample; ``answer`` replies
once it holds a joint state and a wrench of the same stamp, with the sample's stamp in its
layout as the controller's commands carry it. EventsExecutor driven by ``spin_once``,
reliable QoS: what the real nodes do, minus everything else. ``answer`` stands in for the
controller: ``bench_ros.py`` runs ``sim_node`` against it for the sim's share of the
overhead.

    python benchmarks/transport_floor.py plant SAMPLES [JOINTS [READERS]]   # 'floor: ... s'
    python benchmarks/transport_floor.py answer
    python benchmarks/transport_floor.py late   # prints 'matched at EPOCH' (the late joiner)
    python benchmarks/transport_floor.py listen [all|none]   # one more reader of the topics

``JOINTS`` (default 2, the SCARA) sizes the joint state and the reply as an arm's nodes do
(6 for the UR5e, 7 for the Panda); ``READERS`` (default 1) is how many readers of the
joint states and the wrench to wait for. ``late`` is the start-up floor: started while ``answer``
already runs, it subscribes to the answers and publishes a joint state, and prints the
wall-clock time when both directions are matched: what a node that joins a running graph
waits for before its first sample. ``listen all`` takes every message of the four topics as
bytes (``raw=True``) and keeps nothing, as a recorder's subscriptions do before any writing;
``plant`` then waits for it to be matched too (READERS 2); ``listen none`` takes only the
commands (the other arm of the pair).

Run both with ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST and one private ROS_DOMAIN_ID;
bench_ros.py starts them.
"""

from array import array
import struct
import sys
import time

from geometry_msgs.msg import WrenchStamped
import rclpy
from rclpy.experimental import EventsExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
LATEST = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE)


def _stamp_of(data: bytes) -> tuple[int, int]:
    """(sec, nanosec) of a stamped message's CDR bytes: the header leads, after 4 bytes."""
    return struct.unpack_from('<iI', data, 4)


def plant(samples: int, joints: int = 2, readers: int = 1) -> None:
    """
    Publish a sample of ``joints`` joints, wait for its reply, repeat; print the wall time.

    The messages are filled the cheapest way rclpy allows (``array('d')`` fields, which the
    generated setters take without a per-value check, as the sim does). A sample whose reply
    has not come within 50 ms is published again, and only the reply stamped with the
    current sample counts, so a reply lost to a late match costs time, not the run.
    """
    node = rclpy.create_node('floor_plant')
    pub_js = node.create_publisher(JointState, 'joint_states', QOS)
    pub_w = node.create_publisher(WrenchStamped, 'ft_sensor/wrench', QOS)
    pub_c = node.create_publisher(Clock, '/clock', QOS)
    got = []
    sub = node.create_subscription(Float64MultiArray, 'effort_controller/commands',
                                   got.append, LATEST, raw=True)
    executor = EventsExecutor()
    executor.add_node(node)
    js, w, clock = JointState(), WrenchStamped(), Clock()
    js.name = [f'joint{i + 1}' for i in range(joints)]
    w.header.frame_id = 'base_link'   # the sim's and the controller's default frame
    start_q = [-0.6873491930542706, 1.9584236108728583] if joints == 2 else [0.0] * joints
    while min(pub_js.get_subscription_count(), pub_w.get_subscription_count()) < readers \
            or sub.get_publisher_count() == 0:
        executor.spin_once(timeout_sec=0.02)
    start, publish, resent = time.perf_counter(), 0.0, 0
    for k in range(samples):
        ns = k * 2_000_000
        sec, nsec = ns // 1_000_000_000, ns % 1_000_000_000
        js.header.stamp.sec = w.header.stamp.sec = clock.clock.sec = sec
        js.header.stamp.nanosec = w.header.stamp.nanosec = clock.clock.nanosec = nsec
        js.position = array('d', start_q)
        js.velocity = array('d', bytes(8 * joints))
        js.effort = array('d', bytes(8 * joints))
        w.wrench.force.x, w.wrench.force.y = 1.9134171618254488, -4.619397662556434
        label = f'stamp_ns={ns}'.encode()
        got.clear()
        t0 = time.perf_counter()
        pub_w.publish(w)
        pub_js.publish(js)
        pub_c.publish(clock)
        publish += time.perf_counter() - t0
        resend = time.monotonic() + 0.05
        while not any(label in reply for reply in got):
            executor.spin_once(timeout_sec=0.05)
            if time.monotonic() > resend:
                resent += 1
                pub_w.publish(w)
                pub_js.publish(js)
                resend = time.monotonic() + 0.05
    wall = time.perf_counter() - start
    print(f'floor: {samples} samples in {wall:.4f} s; publish {publish / samples * 1e6:.0f} us, '
          f'other {(wall - publish) / samples * 1e6:.0f} us per sample; {resent} resent',
          flush=True)


def answer() -> None:
    """
    Reply to each sample once both of its inputs are in (zero effort, stamped), until killed.

    The inputs come as bytes (``raw=True``, as the controller takes them) and only their
    stamps are read; the reply carries the sample's stamp in its layout as the controller's
    commands do, so that sim_node takes it for its reply.
    """
    node = rclpy.create_node('floor_answer')
    pub = node.create_publisher(Float64MultiArray, 'effort_controller/commands', QOS)
    state = {'js': None, 'w': None, 'n': 2}
    reply = Float64MultiArray()
    dim = MultiArrayDimension(label='', size=2, stride=2)
    reply.layout.dim = [dim]
    zeros = {}

    def on(key):
        def callback(data):
            state[key] = _stamp_of(data)
            if key == 'js':   # the joint count: the name sequence's length follows the header
                frame_len = struct.unpack_from('<I', data, 12)[0]
                at = 16 + frame_len + (-(16 + frame_len)) % 4
                state['n'] = struct.unpack_from('<I', data, at)[0]
            if state['js'] == state['w']:
                sec, nsec = state['js']
                n = state['n']
                reply.data = zeros.get(n) or zeros.setdefault(n, array('d', bytes(8 * n)))
                dim.label = f'stamp_ns={sec * 1_000_000_000 + nsec}'
                pub.publish(reply)
        return callback
    node.create_subscription(JointState, 'joint_states', on('js'), LATEST, raw=True)
    node.create_subscription(WrenchStamped, 'ft_sensor/wrench', on('w'), LATEST, raw=True)
    executor = EventsExecutor()
    executor.add_node(node)
    while rclpy.ok():
        executor.spin_once(timeout_sec=0.1)


def listen(topics: str = 'all') -> None:
    """
    Take messages of the lock-step topics as bytes, until killed.

    ``all``: every topic, as a recorder's subscriptions do; ``none``: only the commands, the
    one topic the run's monitor also reads, so the two arms of a pair differ only in the
    readers of the sample's messages.
    """
    node = rclpy.create_node('floor_listen')
    chosen = ((JointState, 'joint_states'), (WrenchStamped, 'ft_sensor/wrench'),
              (Clock, '/clock'), (Float64MultiArray, 'effort_controller/commands'))
    if topics != 'all':
        chosen = chosen[3:]
    for cls, topic in chosen:
        node.create_subscription(cls, topic, lambda data: None, QOS, raw=True)
    executor = EventsExecutor()
    executor.add_node(node)
    while rclpy.ok():
        executor.spin_once(timeout_sec=0.1)


def late() -> None:
    """Join the running ``answer``: print when both directions are matched (epoch seconds)."""
    node = rclpy.create_node('floor_late')
    pub_js = node.create_publisher(JointState, 'joint_states', QOS)
    sub = node.create_subscription(Float64MultiArray, 'effort_controller/commands',
                                   lambda m: None, LATEST)
    executor = EventsExecutor()
    executor.add_node(node)
    while pub_js.get_subscription_count() == 0 or sub.get_publisher_count() == 0:
        executor.spin_once(timeout_sec=0.005)
    print(f'matched at {time.time():.6f}', flush=True)


def main() -> None:
    """Run the role named on the command line."""
    rclpy.init()
    try:
        if sys.argv[1] == 'plant':
            args = [int(a) for a in sys.argv[2:5]]
            plant(*args)
        elif sys.argv[1] == 'late':
            late()
        elif sys.argv[1] == 'listen':
            listen(*sys.argv[2:3])
        else:
            answer()
    except KeyboardInterrupt:
        pass
    finally:
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
