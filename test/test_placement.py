"""Where the processes of a run go: the placement rules and the pinning of every thread."""

import os
import subprocess
import sys

from arc_force_control.ros.bringup import placement, RunSpec
import pytest

CPUS = sorted(os.sched_getaffinity(0))


def test_the_default_is_the_scheduler_s():
    assert RunSpec().pin is False
    assert all(placement(RunSpec(), i) is None for i in range(3))
    assert placement(RunSpec(record='x.mcap')) is None


def test_a_pinned_lock_step_run_goes_on_one_cpu_and_runs_side_by_side_spread():
    assert placement(RunSpec(pin=True)) == (CPUS[0],) * 3
    spread = [placement(RunSpec(pin=True), i)[0] for i in range(len(CPUS))]
    assert sorted(spread) == CPUS  # as many runs as CPUs: one each
    assert placement(RunSpec(pin=True), len(CPUS)) == placement(RunSpec(pin=True), 0)


def test_a_recorder_gets_the_next_cpu():
    for i in range(len(CPUS)):
        sim, ctl, monitor = placement(RunSpec(record='x.mcap', pin=True), i)
        assert sim == ctl == CPUS[i] and monitor == CPUS[(i + 1) % len(CPUS)]


def test_real_time_stays_unpinned_and_explicit_cpus_are_the_placement():
    assert placement(RunSpec(realtime=True, pin=True)) is None  # both nodes busy at once
    assert placement(RunSpec(realtime=True, cpus=(1, 0, 1))) == (1, 0, 1)
    assert placement(RunSpec(cpus=(0, 1, 0)), index=5) == (0, 1, 0)
    assert placement(RunSpec(pin=False, cpus=(0, 0, 1))) == (0, 0, 1)


PROBE = """
import os, threading, time
from arc_force_control.ros.runtime import set_cpu_affinity
stop = threading.Event()
worker = threading.Thread(target=stop.wait)  # a thread started before the call
worker.start()
before = os.sched_getaffinity(0)
print(set_cpu_affinity({cpu}))
masks = [sorted(os.sched_getaffinity(int(t))) for t in os.listdir('/proc/self/task')]
late = []
t = threading.Thread(target=lambda: late.append(sorted(os.sched_getaffinity(0))))
t.start(); t.join()
print((masks, late, sorted(before)))
stop.set()
"""


def _probe(cpu: int) -> list[str]:
    out = subprocess.run([sys.executable, '-c', PROBE.format(cpu=cpu)], capture_output=True,
                         text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    return out.stdout.strip().splitlines()


@pytest.mark.parametrize('cpu', CPUS[-1:])
def test_every_thread_goes_to_the_cpu_and_later_threads_follow(cpu):
    text, masks = _probe(cpu)
    assert text.startswith(f'pinned to CPU {cpu} (')
    masks, late, _ = eval(masks)
    assert len(masks) >= 2 and all(m == [cpu] for m in masks) and late == [[cpu]]


def test_a_cpu_the_process_cannot_use_is_refused_and_nothing_moves():
    text, masks = _probe(4095)
    assert text.startswith('CPU affinity 4095 refused (') and text.endswith('not pinned')
    masks, late, before = eval(masks)
    assert all(m == before for m in masks) and late == [before]
    assert _probe(-1)[0] == 'CPU affinity left as it is'
