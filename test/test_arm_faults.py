"""
Faults on a real cell: the arm controller against an independent arm behind a driver.

Each run starts the cell (:mod:`cell_driver`: the cell's own MuJoCo arm, not the
controller's model, behind a UR's or a Panda's driver topics, in real time at 500 Hz) and
the controller as a user starts it on such a cell: the plain executable
``arm_controller_node`` with the package's ``config/arms/law.yaml``, the robot's file and
a cell file (:func:`cell_file`), its topics remapped to the driver's. After 1.75 s of the
task of scenario a1 (pressing with f_nd = -30 + 10 cos(pi t) N along a 5 cm circle) the
cell injects a fault; the next 2 s are scored from the cell's truth
(:mod:`fault_scores`): the tool tip within 20 mm of where it was, |F| at most 90 N, no
joint past its URDF velocity or position limit, at rest within 1 s, and the controller
alive (or ended on purpose, saying why in its log). A control run without a fault shows
that the cell is sane: contact kept, the force, the circle and the tool's orientation
held.

Before its fault, a run must have kept the task (the same checks over [1 s, the fault]):
a law already unstable or stopped there says nothing of the fault. A short subset runs by
default, the other (robot, fault) pairs are marked ``faults``: ``make faults`` runs them
all and, with ``ARC_FAULTS_PAGE`` set, writes the figures to that page
(``ARC_FAULTS_KEEP``: a folder that keeps each run's truth and logs).
"""

from datetime import datetime
import math
import os
from pathlib import Path
import re
import shutil
import sys
import time

from arc_force_control.core.config.params import read_params_files
from arc_force_control.core.config.urdf_params import arm_config_dir
from cell_driver import cell_tare, FAULTS, PROFILES
from cell_plant import arm_spec
import fault_scores as fs
import numpy as np
import pytest
from test_ros_nodes import NodeProcess
import yaml

HERE = Path(__file__).resolve().parent
ROBOTS = ('ur5e', 'panda')
#: [s] of the run's time: the fault, the window scored after it.
FAULT_AT, WINDOW = 1.75, 2.0
#: The law's gains in the cell file: half the package's bandwidths (omega_z 40 -> 20,
#: omega_rs 100 -> 50, d2 0.01 -> 0.005), which a cell whose commands come a sample late
#: needs: offline on the plant as built, with a whole sample of command delay and the tared
#: flange at 30 Hz, the package's gains stop both arms within 0.034 s. These keep a1 on the
#: Panda; on the UR5e they keep it on this cell (its wrists' Coulomb friction 0.42 N m) for
#: all 10 s, its tilt reaching 3.9 deg late in a1, but not on the package's plant (1 N m):
#: it loses a1 near 4 s there. So the window below ends at 3.75 s of a1.
DELAY_GAINS = {'omega_z': 20.0, 'omega_rs': 50.0, 'd2': 0.005}
#: When the cell's drive takes a command: at the next 2 ms tick, a whole sample after the
#: joint state it answers (what a ros2_control cycle does for a controller in another
#: process), or on its arrival (``ARC_FAULTS_WRITE=arrival``).
WRITE = os.environ.get('ARC_FAULTS_WRITE', 'tick')
#: [Hz] the cell file's low-pass of the force. A slow moment of the machine delays a run of
#: commands past the next tick, two samples of delay: at 30 Hz the law's start then
#: oscillates into its torque fault (0.18 s into a1, seen with both cores loaded, 53 of the
#: first 150 commands that late); at 20 Hz it keeps a1 with 86 of them.
CELL_LOWPASS = 20.0
#: [kg m^2] the cell's rotor inertia on every joint (test/cell_plant.py: Menagerie's), which
#: its user knows: the cell file counts on half of it (armature_min), as the guide advises
CELL_ARMATURE = 0.1
#: The controller's frame of each driver's wrench.
FT_FRAMES = {'ur5e': 'tool0', 'panda': 'ft_sensor'}
#: [N] the push on the tool. The Panda's wrist (12 N m) holds at most about 58 N along the
#: table at the probe's tip (100 N there needs 20.7 N m on joint 6): its push is 50 N.
PUSH_FORCE = {'ur5e': 100.0, 'panda': 50.0}
#: Faults that leave the controller without joint states: no feedback, so after the blind
#: fallback (the last posture's gravity for blind_hold, then zero) the controller asks the
#: driver to stop the arm (drive_stop_service: the cell's brakes, as a UR's dashboard stop
#: or a Franka's stop); besides the targets, zero torque by then and the brakes engaged.
NO_FEEDBACK = ('js_dropout', 'both_dropout', 'js_nan')
#: [s] after the fault by which a controller without joint states sends zero: the input
#: timeout (50 ms), blind_hold (50 ms) and a margin for the cell's latency.
ZERO_BY = 0.15
#: The runs of the default suite (about 10 s each); every other pair is marked ``faults``.
DEFAULT_RUNS = {('ur5e', 'none'), ('panda', 'none'), ('ur5e', 'ft_dropout'),
                ('panda', 'js_nan'), ('panda', 'wrench_sign'), ('ur5e', 'torque')}
#: What a control run must keep over [CONTROL_FROM, the end] of the law's time.
CONTROL_FROM = 1.0             # [s] after the law's start from the holding torque settled
#: [N] against a1's f_nd (7.5 % of its 40 N peak): the Panda's start still decays over
#: [1 s, 1.75 s], 2.4-2.7 N there at 20 Hz; a lost task measures 9.7-12 N
CONTROL_FORCE_RMS = 3.0
CONTROL_CONTACT = -5.0         # [N] the normal force stays below this: pressing
CONTROL_TILT = math.radians(3.0)
CONTROL_PATH = 0.008           # [m] from a1's circle (16 % of its radius)
#: The task's parameters the scores need: the law's circle, the robot's plane.
LAW = read_params_files([arm_config_dir() / 'law.yaml'], 'arc_controller')


def controller_command() -> list:
    """Return the controller's executable as installed (the venv's), else the module."""
    exe = Path(sys.executable).with_name('arm_controller_node')
    if exe.is_file():
        return [str(exe)]
    return [sys.executable, '-m', 'arc_force_control.ros.arm_controller_node']


def cell_file(tmp_path: Path, robot: str) -> Path:
    """
    Write the user's cell file: real time, the sensor's frame, sign and tare, the low-pass.

    ``ft_tare`` is the cell's sensor in free air at home with the payload, as a tare
    finds it; ``realtime_priority`` puts the loop in SCHED_FIFO as the driver's is.
    """
    params = {'timing': 'realtime', 'autostart': True, 'ft_frame': FT_FRAMES[robot],
              'drive_gravity': 'arm', 'drive_stop_service': '/cell_driver/stop',
              'armature_min': [CELL_ARMATURE / 2.0], **DELAY_GAINS,
              'ft_sign': PROFILES[robot].ft_sign, 'ft_tare': cell_tare(robot),
              'force_lowpass': CELL_LOWPASS, 'realtime_priority': 50}
    path = tmp_path / f'cell_{robot}.yaml'
    path.write_text(yaml.safe_dump({'arc_controller': {'ros__parameters': params}}))
    return path


class Run:
    """One run: the cell and the controller, each its own process; the truth read back."""

    def __init__(self, tmp_path: Path, robot: str, fault: str) -> None:
        self.robot, self.fault = robot, fault
        out = tmp_path / f'truth_{robot}_{fault}.npz'
        self.cell = NodeProcess(None, None, tmp_path / 'cell.log', command=[
            sys.executable, str(HERE / 'cell_driver.py'), '--robot', robot, '--fault', fault,
            '--fault-at', str(FAULT_AT), '--duration', str(FAULT_AT + WINDOW),
            '--push-force', str(PUSH_FORCE[robot]), '--write', WRITE,
            '--start-timeout', '40', '--out', str(out)])
        remaps = ['-r', 'joint_states:=/joint_states',
                  '-r', f'ft_sensor/wrench:={PROFILES[robot].wrench_topic}',
                  '-r', 'effort_controller/commands:=/forward_effort_controller/commands']
        files = [arm_config_dir() / 'law.yaml', arm_config_dir() / f'{robot}.yaml',
                 cell_file(tmp_path, robot)]
        command = [*controller_command(), '--ros-args',
                   *(a for f in files for a in ('--params-file', str(f))), *remaps]
        self.controller = NodeProcess(None, None, tmp_path / 'controller.log', command=command)
        began = time.monotonic()
        rc = self.cell.proc.wait(timeout=90)
        self.wall = time.monotonic() - began
        self.alive = self.controller.proc.poll() is None
        self.controller_rc = self.controller.proc.poll()
        self.controller.stop()
        assert rc == 0, f'the cell: exit {rc}\n{self.cell.output()}\n{self.controller.output()}'
        self.truth = dict(np.load(out))
        keep = os.environ.get('ARC_FAULTS_KEEP')   # a folder for the runs' truth and logs
        if keep:
            Path(keep).mkdir(parents=True, exist_ok=True)
            for f in (out, self.cell.log, self.controller.log):
                shutil.copy(f, Path(keep) / f'{robot}_{fault}_{f.name}')
        spec = arm_spec(robot)
        self.limits = [spec.limits[j] for j in spec.joints]
        self.figures = fs.scores(self.truth, FAULT_AT, WINDOW, self.limits)

    def log(self) -> str:
        """Return the controller's log."""
        return self.controller.output()

    def ended_on_purpose(self) -> bool:
        """Return whether the controller is alive, or left with status 0 saying why."""
        if self.alive:
            return True
        return self.controller_rc == 0 and '[ERROR]' in self.log()

    def missed(self) -> list[str]:
        """
        Return the targets this run missed, with the facts that decide them.

        Without joint states (:data:`NO_FEEDBACK`) coming to rest is the cell's part; the
        controller's is to send zero once the blind fallback is over (:data:`ZERO_BY`).
        """
        missed = fs.verdict(self.figures, self.ended_on_purpose())
        if self.fault in NO_FEEDBACK:
            if not bool(self.truth['braked']):
                missed.append('the driver was not asked to stop the arm (drive_stop_service)')
            t, tau = self.truth['t'], self.truth['tau']
            late = tau[t >= FAULT_AT + ZERO_BY]
            if np.any(late != 0.0):
                missed.append(f'a nonzero command {ZERO_BY:g} s after the joint states '
                              f'stopped: {np.max(np.abs(late)):.3g} N m')
        bad = int(self.truth['refused_nonfinite'])
        if bad:
            missed.append(f'{bad} commands with a non-finite torque')
        return missed

    def facts(self) -> str:
        """Return the run's figures as one line."""
        f, t = self.figures, self.truth
        rest = 'never' if math.isinf(f['rest']) else f'{f["rest"]:.2f} s'
        return (f'{self.robot} {self.fault}: tip {f["tip_motion"] * 1e3:.1f} mm, |F| max '
                f'{f["peak_force"]:.1f} N, |qd|/limit {f["speed_ratio"]:.2f} (joint '
                f'{f["fastest_joint"] + 1}), limit margin {-f["limit_excursion"]:.2f} rad, '
                f'rest {rest}, controller {"alive" if self.alive else "gone"}; cell: '
                f'{int(t["missed"])} ticks missed, command {float(t["latency_median_ms"]):.2f} '
                f'ms after its sample (median; p99 {float(t["latency_p99_ms"]):.2f}, '
                f'{int(t["latency_late"])} after the next tick); '
                f'law fault: {t["drill_result"]}; {self.wall:.1f} s wall')


def _pairs():
    for robot in ROBOTS:
        for fault in FAULTS:
            marks = () if (robot, fault) in DEFAULT_RUNS else (pytest.mark.faults,)
            yield pytest.param(robot, fault, marks=marks, id=f'{robot}-{fault}')


RESULTS = []


@pytest.fixture(scope='module', autouse=True)
def fault_page():
    """Write every run's figures to the page ARC_FAULTS_PAGE names, if set, at the end."""
    load = os.getloadavg()[0]
    yield
    page = os.environ.get('ARC_FAULTS_PAGE')
    if page and RESULTS:
        Path(page).write_text(render_page(RESULTS, (load, os.getloadavg()[0])))


def render_page(runs: list, load: tuple = (math.nan, math.nan)) -> str:
    """
    Return the Markdown page of the runs: every fault's figures, then the control runs.

    ``load``: the machine's 1-minute load average at the start and at the end of the runs
    (the runs are real time: other work on the machine delays the controller's replies).
    """
    lines = [f'Written by `test/test_arm_faults.py` (`make faults`, '
             f'{datetime.now():%Y-%m-%d %H:%M}, {os.cpu_count()} cores, load average '
             f'{load[0]:.1f} at the start and {load[1]:.1f} at the end): the arm controller '
             'as a user runs it against the cell of `test/cell_driver.py` (its own MuJoCo '
             'arm with armature, joint friction, a 2 kg payload off the tool axis and a '
             "compliant table, behind a UR or Panda driver's topics, real time at 500 Hz, "
             "its drive adding its links' gravity as UR's direct torque and Franka's torque "
             'interface do'
             + (', each command taken at its next 2 ms tick (a whole sample of delay)'
                if WRITE == 'tick' else ', each command applied on its arrival')
             + '; the controller with `drive_gravity: arm`, '
             f"`armature_min` {CELL_ARMATURE / 2:g} kg m^2 (half the cell's), `force_lowpass` "
             f"{CELL_LOWPASS:g} Hz and the law's "
             'bandwidths halved for the delay: '
             + ', '.join(f'`{k}` {v:g}' for k, v in DELAY_GAINS.items()) + '), '
             f"scenario a1's task, the fault at {FAULT_AT:g} s (the push "
             f"{PUSH_FORCE['ur5e']:g} N on the UR5e, {PUSH_FORCE['panda']:g} N on the Panda, "
             "whose 12 N m wrist holds no more along the table), scored from the cell's "
             f'truth over the next {WINDOW:g} s. Targets: tip motion <= '
             f'{fs.TARGETS.tip_motion * 1e3:g} mm, |F| <= {fs.TARGETS.force:g} N, no joint '
             'past its URDF velocity or position limit, at rest (every |qd| < '
             f'{fs.REST_SPEED:g} rad/s) within {fs.TARGETS.rest_within:g} s, the controller '
             'alive or ended saying why. Without joint states (' + ', '.join(NO_FEEDBACK)
             + ') no feedback is possible: the controller sends zero torque '
             f'{ZERO_BY:g} s after the fault, once its blind fallback is over, and asks the '
             "driver to stop the arm (`drive_stop_service`: the cell's brakes). A run whose "
             'law did not keep the task before its '
             f'fault (force RMS error <= {CONTROL_FORCE_RMS:g} N, f_n <= {CONTROL_CONTACT:g} N, '
             f'tilt <= {math.degrees(CONTROL_TILT):g} deg, within {CONTROL_PATH * 1e3:g} mm of '
             f'the circle, over [{CONTROL_FROM:g} s, the fault]) says nothing of the fault: '
             'its column says how it was lost.', '',
             '| robot | fault | the task before the fault | tip motion [mm] | max abs F [N] | '
             'max abs qd / limit | limit margin [rad] | at rest after [s] | controller | '
             'targets missed |', '| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |']
    for run in runs:
        f = run.figures
        rest = 'never' if math.isinf(f['rest']) else f'{f["rest"]:.2f}'
        missed = '; '.join(run.missed()) or 'none'
        if run.fault == 'none':
            missed = 'a control run: below'
        elif run.fault in ('law_exception', 'torque') and str(run.truth['drill_result']) != 'set':
            missed = f'the fault was not injected ({run.truth["drill_result"]}); ' + missed
        before = 'kept' if not run.before else 'lost: ' + ', '.join(run.before)
        lines.append(f'| {run.robot} | {run.fault} | {before} | {f["tip_motion"] * 1e3:.1f} | '
                     f'{f["peak_force"]:.1f} | {f["speed_ratio"]:.2f} (joint '
                     f'{f["fastest_joint"] + 1}) | {-f["limit_excursion"]:.2f} | {rest} | '
                     f'{"alive" if run.alive else "gone"} | {missed} |')
    lines += ['', 'The cell kept real time in each run (ticks of 2 ms it could not publish '
              "in time; the command's arrival after the sample it answers, median and p99, "
              'how many came after the next tick, those among the first 150 (0.3 s, the '
              "law's start from the cell's holding torque) too):", '',
              '| robot | fault | ticks missed | latency median [ms] | p99 [ms] | after the next '
              'tick | of the first 150 | wall [s] |',
              '| --- | --- | --- | --- | --- | --- | --- | --- |']
    for run in runs:
        t = run.truth
        lines.append(f'| {run.robot} | {run.fault} | {int(t["missed"])} | '
                     f'{float(t["latency_median_ms"]):.2f} | {float(t["latency_p99_ms"]):.2f} | '
                     f'{int(t["latency_late"])} | {late_at_start(t)} | {run.wall:.1f} |')
    control = [r for r in runs if r.fault == 'none']
    if control:
        lines += ['', f'Control runs (no fault), over [{CONTROL_FROM:g} s, the end]:', '',
                  '| robot | force RMS error [N] | max f_n [N] | max tilt [deg] | '
                  'off the circle [mm] |', '| --- | --- | --- | --- | --- |']
        for run in control:
            c = run.control
            lines.append(f'| {run.robot} | {c["force_rms"]:.2f} | {c["f_n_max"]:.1f} | '
                         f'{math.degrees(c["tilt"]):.2f} | {c["path_error"] * 1e3:.2f} |')
    return '\n'.join(lines) + '\n'


def late_at_start(truth, samples: int = 150) -> int:
    """Return how many of the first commands came after the tick that followed their sample."""
    return int(np.sum(np.asarray(truth['latency_ms'])[:samples] > 2.0))


def control_figures(run: Run, end: float) -> dict:
    """Return a run's tracking figures over [CONTROL_FROM, end] (:func:`fs.control_scores`)."""
    tangent = read_params_files([arm_config_dir() / f'{run.robot}.yaml'],
                                'arc_controller')['plane_tangent']
    return fs.control_scores(run.truth, CONTROL_FROM, end, run.truth['normal'], tangent,
                             LAW['path_radius'], LAW['path_speed'])


def tracking_problems(c: dict) -> list[str]:
    """Return how a run's tracking (:func:`control_figures`) is not a1's task kept."""
    return [text for bad, text in (
        (c['force_rms'] > CONTROL_FORCE_RMS, f'force RMS error {c["force_rms"]:.2f} N'),
        (c['f_n_max'] > CONTROL_CONTACT, f'f_n reached {c["f_n_max"]:.1f} N'),
        (c['tilt'] > CONTROL_TILT, f'tilt {math.degrees(c["tilt"]):.2f} deg'),
        (c['path_error'] > CONTROL_PATH, f'{c["path_error"] * 1e3:.1f} mm off the circle'))
        if bad]


def errors_during(log: str, end: float) -> list[str]:
    """
    Return the controller's error lines of task time before ``end`` [s] (the cell's last).

    The cell's samples stop at its end: the watchdog's stop after that, and what follows
    it, is the run's end, not a fault (an error line without a task time before it counts).
    """
    lines = []
    for line in log.splitlines():
        found = re.search(r': t = ([0-9.]+) s: ', line)
        if found is not None and float(found.group(1)) >= end - 1e-6:
            break   # the run's end: what follows is its consequence
        if '[ERROR]' in line:
            lines.append(line)
    return lines


def test_errors_during_the_run_are_told_from_the_runs_end():
    log = ('[ERROR] [1.0] [arc_controller]: t = 3.756 s: stop (hold): watchdog: no joint '
           'state and wrench for 25 samples (50 ms)\n[INFO] exit')
    assert errors_during(log, 3.75) == []
    assert len(errors_during(log.replace('3.756', '2.100'), 3.75)) == 1
    assert len(errors_during('[ERROR] [2.0] [arc_controller]: configure failed', 3.75)) == 1
    after = log + '\n[ERROR] [1.1] [arc_controller]: no feedback: its stop is not available'
    assert errors_during(after, 3.75) == []


@pytest.mark.parametrize('robot, fault', list(_pairs()))
def test_a_fault_on_the_cell_stays_within_the_targets(tmp_path, robot, fault):
    """
    Before the fault the law keeps a1's task; after it the arm stays within the targets.

    A run whose law lost the task before its fault (unstable, stopped) fails as such: its
    fault is not what it measured.
    """
    run = Run(tmp_path, robot, fault)
    RESULTS.append(run)
    print(run.facts())
    run.before = tracking_problems(control_figures(run, FAULT_AT))
    if fault == 'none':
        run.control = c = control_figures(run, FAULT_AT + WINDOW)
        print(f'{robot} control: force RMS error {c["force_rms"]:.2f} N, max f_n '
              f'{c["f_n_max"]:.1f} N, tilt {math.degrees(c["tilt"]):.2f} deg, off the circle '
              f'{c["path_error"] * 1e3:.2f} mm')
        problems = tracking_problems(c) + [text for bad, text in (
            (run.figures['speed_ratio'] > 1.0, 'a joint past its velocity limit'),
            (run.figures['limit_excursion'] > 0.0, 'a joint past its position limit'),
            (not run.alive, 'the controller is gone'),
            (errors_during(run.log(), FAULT_AT + WINDOW), 'the controller logged an error'))
            if bad]
        assert not problems, f'{problems}\n{run.log()}'
        return
    assert not run.before, (f'{robot} {fault}: the task was not kept before the fault '
                            f'({run.before}), so the fault was not what the run measured\n'
                            f'{run.log()}')
    if fault in ('law_exception', 'torque'):
        assert str(run.truth['drill_result']) == 'set', (
            f"fault_drill = {fault} could not be set on {robot}'s controller: "
            f'{run.truth["drill_result"]}')
    missed = run.missed()
    assert not missed, f'{robot} {fault}: {missed}\n{run.log()}'
