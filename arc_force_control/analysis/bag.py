"""
Read a run's MCAP bag back into arrays: the ``mcap`` reader with the ``mcap_ros2`` decoder.

A complete bag is read through its summary; a bag cut short (a killed recorder) has none and
is read record by record up to its last complete chunk, and says so (``Bag.truncated``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
import json
from pathlib import Path

from mcap.exceptions import McapError
from mcap.reader import make_reader, NonSeekingReader
from mcap_ros2.decoder import DecoderFactory
import numpy as np

from ..cdr import decode_command, decode_joint_state, JointStateDecoder, JointStateRecord
from ..core.plant.scara_simulate import log_columns

__all__ = ['Bag', 'read_bag', 'run_columns', 'BagError', 'decode_joint_state',
           'JointStateDecoder', 'JointStateRecord']

INTERNALS = '/arc_controller/internals'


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


def run_columns(bag: Bag) -> dict:
    """
    Log columns of a run from its bag: the controller's internals, as a Log from simulate().

    The internals carry every internal of the law by name (r_pr, f_nr, e_p, ...); with
    :func:`~arc_force_control.core.plant.scara_simulate.log_columns` the errors against the desired
    trajectories are added, so run_metrics() works on a bag as on an offline run. The plant's
    joint states come along as q1, q2, qd1, qd2 where their stamps match.
    """
    msgs = bag.messages.get(INTERNALS, [])
    if not msgs:
        raise BagError(f'{bag.path}: no messages on {INTERNALS}')
    names = list(msgs[0][1].name)
    data = np.array([list(m.position) for _, m in msgs], dtype=float)
    t_ns = np.array([m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec
                     for _, m in msgs], dtype=np.int64)
    cols = log_columns({n: data[:, i] for i, n in enumerate(names)})
    # the law's own time (from the task's start) where the bag has it, else the stamps
    cols['t'] = cols['task_time'] if 'task_time' in cols else t_ns * 1e-9
    js = {m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec: m
          for _, m in bag.messages.get('/joint_states', [])}
    if js and all(int(t) in js for t in t_ns):
        for i, key in enumerate(('q1', 'q2')):
            cols[key] = np.array([js[int(t)].position[i] for t in t_ns])
            cols['qd' + key[1]] = np.array([js[int(t)].velocity[i] for t in t_ns])
    return cols


def parameters(bag: Bag, node: str) -> dict:
    """Return the recorded parameter values of ``node`` from the run metadata (JSON decoded)."""
    prefix = node + '.'
    return {k[len(prefix):]: json.loads(v) for k, v in bag.run.items() if k.startswith(prefix)}
