"""
Read a run's MCAP bag back into arrays: the ``mcap`` reader with the ``mcap_ros2`` decoder.

A complete bag is read through its summary; a bag cut short (a killed recorder) has none and
is read record by record up to its last complete chunk, and says so (``Bag.truncated``).
:func:`run_columns` turns a run's bag into the offline loop's columns, on any robot, so the
metrics and figures work on a bag as on an offline run. The SCARA's bag holds the law's
internals by name, to which the errors against the desired trajectories are added, and the
joint states. An arm's holds the internals, the stamped commands, the sim's
``/arc_sim/truth`` and, in its metadata, the URDF and both nodes' parameters: joined by
sample stamp (a retransmission counts once) into the columns of
:func:`~arc_force_control.core.plant.mujoco_simulate.simulate_arm`, the orientation error from the
URDF's kinematics at the true joints, and a sample the law did not compute carrying the last
computed values, as the offline log does.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import json
import math
from pathlib import Path

from mcap.exceptions import McapError
from mcap.reader import make_reader, NonSeekingReader
from mcap_ros2.decoder import DecoderFactory
import numpy as np

from .robots import OLD_SIM_NODES, OLD_TRUTH_TOPIC, robot as robot_table
from ..cdr import (decode_command, decode_joint_state, JointStateDecoder, JointStateRecord,
                   record_stamp)
from ..core.config.params import SIM_NODE, TRUTH_TOPIC
from ..core.plant.scara_simulate import log_columns

__all__ = ['Bag', 'read_bag', 'run_columns', 'BagError', 'decode_joint_state',
           'JointStateDecoder', 'JointStateRecord', 'robot_of', 'run_meta', 'arm_truth',
           'stop_reason', 'parameters', 'TRUTH_TOPIC', 'sim_node_of', 'sim_parameters']

INTERNALS = '/arc_controller/internals'
COMMANDS = '/effort_controller/commands'


class BagError(ValueError):
    """A file that is not a readable run bag; the text says why."""


@dataclass
class Bag:
    """Decoded messages per topic, the metadata records, and how the file ended."""

    path: str
    messages: dict = field(default_factory=dict)   # topic -> [(log_time_ns, decoded)]
    schemas: dict = field(default_factory=dict)    # topic -> (name, encoding, text)
    channels: dict = field(default_factory=dict)   # topic -> (message_encoding, metadata)
    metadata: dict = field(default_factory=dict)   # record name -> {key: value}
    profile: str = ''
    truncated: bool = False
    error: str = ''

    def count(self, topic: str) -> int:
        """Return the number of messages on ``topic``."""
        return len(self.messages.get(topic, []))

    @property
    def run(self) -> dict:
        """Return the run's metadata record (scenario, controller, parameters)."""
        return self.metadata.get('arc_force_control', {})


#: Types read without the generic decoder: a factory of decoders, one per channel.
FAST_DECODERS = {'sensor_msgs/msg/JointState': JointStateDecoder,
                 'std_msgs/msg/Float64MultiArray': lambda: decode_command}


def _collect(bag: Bag, reader, topics=None, in_file_order: bool = False) -> None:
    # In file order for a truncated bag: log-time order buffers every message first, so the
    # truncation error would come before any message does.
    decoders = {}
    for schema, channel, message in reader.iter_messages(
            topics=topics, log_time_order=not in_file_order):
        topic = channel.topic
        if topic not in bag.schemas:
            bag.schemas[topic] = (schema.name, schema.encoding, schema.data.decode())
            bag.channels[topic] = (channel.message_encoding, dict(channel.metadata))
        decode = decoders.get(channel.id)
        if decode is None:
            fast = FAST_DECODERS.get(schema.name)
            decode = fast() if fast else DecoderFactory().decoder_for(
                channel.message_encoding, schema)
            decoders[channel.id] = decode
        bag.messages.setdefault(topic, []).append((message.log_time, decode(message.data)))


def read_bag(path: str | Path, topics=None, in_file_order: bool = False) -> Bag:
    """
    Read the messages (of ``topics``, default all) and the metadata records of an MCAP bag.

    ``in_file_order``: the messages of each topic as written, not merged by log time (for a
    reader that keys them by stamp: twice as fast). Raises BagError for a file that is not
    MCAP at all.
    """
    path = Path(path)
    bag = Bag(str(path))
    try:
        with open(path, 'rb') as f:
            reader = make_reader(f, decoder_factories=[DecoderFactory()])
            header = reader.get_header()
            bag.profile = header.profile
            try:
                summary = reader.get_summary()
            except (McapError, EOFError, ValueError, OSError):
                summary = None
            if summary is not None:
                _collect(bag, reader, topics, in_file_order)
                for record in reader.iter_metadata():
                    bag.metadata[record.name] = dict(record.metadata)
                return bag
    except FileNotFoundError:
        raise BagError(f'{path}: no such file') from None
    except (McapError, EOFError, ValueError) as exc:
        raise BagError(f'{path}: not an MCAP file ({exc})') from None
    # No summary: the recorder did not finish. Read up to the last complete record.
    bag.truncated = True
    with open(path, 'rb') as f:
        reader = NonSeekingReader(f, decoder_factories=[DecoderFactory()])
        try:
            _collect(bag, reader, topics, in_file_order=True)
        except Exception as exc:  # noqa: BLE001 - any truncation error ends the readable part
            bag.error = f'{type(exc).__name__}: {exc}'
    with open(path, 'rb') as f:
        try:
            for record in NonSeekingReader(f).iter_metadata():
                bag.metadata[record.name] = dict(record.metadata)
        except Exception:  # noqa: BLE001
            pass
    return bag


def robot_of(bag: Bag) -> str:
    """Return the robot a bag's run was made on: the arm its metadata names, else the SCARA."""
    run = bag.run
    return run['robot'] if 'robot' in run and 'urdf' in run else 'scara'


def run_columns(bag: Bag) -> dict:
    """Return a run's log columns from its bag (module docstring); BagError if it lacks them."""
    return _COLUMNS[robot_table(robot_of(bag)).family](bag)


def run_meta(bag: Bag) -> dict:
    """Return the run's robot, scenario, law and duration [s] from the bag's metadata."""
    run = bag.run
    return {'robot': robot_of(bag), 'scenario': run.get('scenario', Path(bag.path).stem),
            'controller': run.get('controller', '?'),
            'duration': float(json.loads(run['duration'])) if 'duration' in run else math.nan}


def _stamp(message) -> int:
    """Return a message's header stamp in ns."""
    return message.header.stamp.sec * 1_000_000_000 + message.header.stamp.nanosec


def _named(messages) -> dict:
    """Return {name: column} of JointState-like messages that carry values by name."""
    names = list(messages[0].name)
    data = np.array([list(m.position) for m in messages], dtype=float)
    return {n: data[:, i] for i, n in enumerate(names)}


def _scara_columns(bag: Bag) -> dict:
    """Return the SCARA's columns: the internals as simulate() logs them, the joint states."""
    msgs = [m for _, m in bag.messages.get(INTERNALS, [])]
    if not msgs:
        raise BagError(f'{bag.path}: no messages on {INTERNALS}')
    t_ns = np.array([_stamp(m) for m in msgs], dtype=np.int64)
    cols = log_columns(_named(msgs))
    # the law's own time (from the task's start) where the bag has it, else the stamps
    cols['t'] = cols['task_time'] if 'task_time' in cols else t_ns * 1e-9
    js = {_stamp(m): m for _, m in bag.messages.get('/joint_states', [])}
    if js and all(int(t) in js for t in t_ns):
        for i, key in enumerate(('q1', 'q2')):
            cols[key] = np.array([js[int(t)].position[i] for t in t_ns])
            cols['qd' + key[1]] = np.array([js[int(t)].velocity[i] for t in t_ns])
    return cols


def _by_stamp(messages, stamp=_stamp) -> dict:
    """{stamp ns: message}, the first of each stamp (a retransmission repeats it)."""
    out = {}
    for _, m in messages:
        out.setdefault(stamp(m), m)
    out.pop(None, None)   # an unstamped command
    return out


def _arm_config(bag: Bag):
    from ..core.config.urdf_params import ArmConfig
    from ..core.config.params import specs
    values = parameters(bag, 'arc_controller')
    return ArmConfig.from_params({k: v for k, v in values.items() if k in specs(ArmConfig)})


def arm_truth(bag: Bag) -> dict:
    """Return the arm plant's true k_e, mu and payload mass of the run (the sim's parameters)."""
    sim = sim_parameters(bag)
    return {'k_e': float(sim['k_e']), 'mu': float(sim['mu']),
            'mass': float(sim['payload_mass'])}


def _ffill(x: np.ndarray) -> np.ndarray:
    """Carry the last finite value over NaNs (the law's values over samples it skipped)."""
    x = np.array(x, dtype=float)
    for i in range(1, len(x)):
        if math.isnan(x[i]):
            x[i] = x[i - 1]
    return x


def _arm_columns(bag: Bag) -> dict:
    """Return an arm's columns: internals, truth and commands joined by stamp."""
    from ..core.models.urdf_model import ArmModel
    from ..core.models.task_coordinates import Plane, rotation_log
    internals = _by_stamp(bag.messages.get(INTERNALS, []))
    truth = _by_stamp(bag.messages.get(TRUTH_TOPIC) or bag.messages.get(OLD_TRUTH_TOPIC, []))
    if not internals:
        raise BagError(f'{bag.path}: no messages on {INTERNALS}')
    if not truth:
        raise BagError(f"{bag.path}: no messages on {TRUTH_TOPIC} (the plant's truth)")
    commands = _by_stamp(bag.messages.get(COMMANDS, []), record_stamp)
    stamps = sorted(s for s in internals if s in truth and s in commands)
    if not stamps:
        raise BagError(f'{bag.path}: no sample has internals, truth and a command')
    law = _named([internals[s] for s in stamps])
    true = _named([truth[s] for s in stamps])
    tau = np.array([list(commands[s].data) for s in stamps], dtype=float)
    arm = _arm_config(bag)
    model = ArmModel.from_urdf(bag.run['urdf'], arm.tool_frame, arm.joint_names)
    n = model.n
    p_home, r0 = model.forward(np.array(arm.home, dtype=float))
    plane = Plane.make(arm.plane_normal, p_home, arm.plane_tangent)
    q = np.column_stack([true[f'q{i + 1}'] for i in range(n)])
    tip = np.column_stack([true[f'tip{i}'] for i in (1, 2, 3)])
    uv = np.array([plane.tangential(p) for p in tip])
    angle = np.array([np.linalg.norm(rotation_log(r0.T @ model.forward(qk)[1])) for qk in q])
    status = law['status']
    cols = {'t': (np.array(stamps, dtype=np.int64) - stamps[0]) * 1e-9}
    for i in range(n):
        cols[f'q{i + 1}'] = q[:, i]
        cols[f'qd{i + 1}'] = true[f'qd{i + 1}']
        cols[f'tau{i + 1}'] = tau[:, i]
    cols.update({'f_n': true['f_n'], 'phi_e': true['phi_e'],
                 'tip1': tip[:, 0], 'tip2': tip[:, 1], 'tip3': tip[:, 2],
                 'path1': uv[:, 0], 'path2': uv[:, 1], 'orientation_error': angle})
    if 'certificate_exceeded' in law:
        cols['certificate_exceeded'] = np.nan_to_num(law['certificate_exceeded'])
        cols['V_bound'] = law['V_bound']
    for key in ('f_nd', 'f_nr', 'theta_hat', 'mu_hat', 'V', 'h_z', 'f_n', 'r_pd1', 'r_pd2'):
        out = 'f_n_measured' if key == 'f_n' else {'r_pd1': 'path_d1',
                                                   'r_pd2': 'path_d2'}.get(key, key)
        cols[out] = _ffill(law[key])
    i = 1
    while f'beta_hat{i}' in law:
        cols[f'beta_hat{i}'] = _ffill(law[f'beta_hat{i}'])
        i += 1
    if 'phase' in law:
        cols['phase'] = law['phase']
    cols['saturated'] = (status == 1.0).astype(float)
    cols['fault'] = (status == 2.0).astype(float)
    cols['stop'] = (status == 3.0).astype(float)
    cols['e_f'] = cols['f_n'] - cols['f_nd']
    cols['path_error'] = np.hypot(cols['path1'] - cols['path_d1'],
                                  cols['path2'] - cols['path_d2'])
    return cols


#: How a run's columns come out of its bag, per kind of robot.
_COLUMNS = {'scara': _scara_columns, 'arm': _arm_columns}


def stop_reason(bag: Bag) -> str:
    """Return the controller's reason for a latched stop from /diagnostics, '' if none."""
    for _, arr in bag.messages.get('/diagnostics', []):
        for status in arr.status:
            if ': stop (' in status.message:
                return status.message
    return ''


def parameters(bag: Bag, node: str) -> dict:
    """Return the recorded parameter values of ``node`` from the run metadata (JSON decoded)."""
    prefix = node + '.'
    return {k[len(prefix):]: json.loads(v) for k, v in bag.run.items() if k.startswith(prefix)}


def sim_node_of(run_meta) -> str:
    """Return the sim's node name in a run's metadata: arc_sim, or a name it had before."""
    for name in (SIM_NODE, *OLD_SIM_NODES):
        if any(k.startswith(name + '.') for k in run_meta):
            return name
    return SIM_NODE


def sim_parameters(bag: Bag) -> dict:
    """Return the recorded parameter values of the bag's sim node (whatever its name then)."""
    return parameters(bag, sim_node_of(bag.run))
