"""
What tells the robots apart in the analysis, as data: one table per kind of robot.

One code path serves every robot; what differs between Section IV's SCARA and the arms (the
UR5e and the Panda share a table) is held here: the scenarios, the laws a study and a sweep
compare (label -> controller mode, whether it runs its tuned gains), the tracking errors the
metrics score and their names (the paper's e_p and e_f; the path, orientation and force
errors from an arm's truth), what else a run is scored by, and what of a bag it is read from.
"""

from __future__ import annotations

from collections import namedtuple
from dataclasses import dataclass
import math
from typing import Mapping

from ..core.config.params import TRUTH_TOPIC

__all__ = ['Signal', 'Estimate', 'Robot', 'ROBOTS', 'SCARA', 'ARM', 'robot', 'LABELS',
           'FINAL_SPAN', 'SCARA_ESTIMATES', 'OLD_TRUTH_TOPIC', 'OLD_SIM_NODES']

#: The truth's topic and the sim's node names in bags recorded before one sim node served
#: every robot: such bags are still read.
OLD_TRUTH_TOPIC, OLD_SIM_NODES = '/arm_sim/truth', ('scara_sim', 'arm_sim')

#: Seconds at the end of a run over which the final errors are taken (8-10 s of 10 s).
FINAL_SPAN = 2.0
#: Each law label's name in tables and legends.
LABELS = {'arc': 'ARC', 'drc': 'DRC', 'ac': 'AC', 'arc_tuned': 'ARC, tuned', 'hybrid': 'hybrid',
          'admittance': 'admittance'}

#: A tracking error: ``rms_<key>_<window>``, ``max_...``, of ``column`` times ``scale``, and
#: how a run's summary names it: its label, and its unit (the metric times ``shown``).
Signal = namedtuple('Signal', 'key column scale label unit shown', defaults=(1.0,))
#: A reported estimate: ``final_<key>``, the last finite value of ``column`` (or its inverse).
Estimate = namedtuple('Estimate', 'key column inverse', defaults=(False,))


@dataclass(frozen=True)
class Robot:
    """
    One kind of robot as the analysis sees it.

    ``study_laws``, ``sweep_laws``: label -> (mode, tuned gains), in table order. ``kinds``:
    what is taken of each error over each window; ``extras``: the metric groups scored
    besides the errors, the contact, the inputs' peaks (columns ``<inputs>1``, ...) and the
    estimates (:func:`~.metrics.run_metrics`). ``flag``: the type a yes/no metric is written
    as (the SCARA's metrics are all floats). ``topics``: what a run is scored from in its
    bag; ``in_file_order``: read them as written (keyed by stamp). ``final_share``: the final
    window is the last FINAL_SPAN s, at most this share of the run. ``force_axes``: the
    components of the force sensor's bias. ``sweep_spec``: the default spec (config/sweeps/).
    """

    family: str
    scenarios: tuple
    study_laws: Mapping[str, tuple]
    sweep_laws: Mapping[str, tuple]
    errors: tuple
    windows: tuple
    kinds: tuple
    extras: frozenset
    inputs: str
    estimates: tuple
    flag: type
    topics: tuple
    in_file_order: bool
    final_share: float
    force_axes: int
    sweep_spec: str


#: The paper's eight estimates: theta = 1/k_e, beta, mu, vartheta = k_e beta.
SCARA_ESTIMATES = ('theta_hat', 'beta_hat1', 'beta_hat2', 'beta_hat3', 'mu_hat',
                   'vartheta_hat1', 'vartheta_hat2', 'vartheta_hat3')

SCARA = Robot(
    family='scara', scenarios=('s1', 's2'),
    study_laws={m: (m, False) for m in ('arc', 'drc', 'ac')},
    # ARC, DRC, AC and the baselines on their tuned gains; arc_paper: ARC on Section IV's
    sweep_laws={'arc': ('arc', True), 'arc_paper': ('arc', False), 'drc': ('drc', True),
                'ac': ('ac', True), 'hybrid': ('hybrid', True),
                'admittance': ('admittance', True)},
    errors=(Signal('e_p', 'e_p', 1.0, 'e_p = r_p - r_pd', 'mm', 1e3),
            Signal('e_f', 'e_f', 1.0, 'e_f = f_n - f_nd', 'N')), windows=('all', 'final', 'first'),
    kinds=('rms', 'max', 'iae'), extras=frozenset({'law_samples', 'chatter', 'ranges'}),
    inputs='u_r', estimates=tuple(Estimate(n, n) for n in SCARA_ESTIMATES), flag=float,
    topics=('/arc_controller/internals', '/joint_states'), in_file_order=False,
    final_share=math.inf, force_axes=2, sweep_spec='default.yaml')

#: The arm study's laws: ARC, DRC and AC on the reference gains, beside them ARC and the two
#: baselines on the gains the one tuning procedure chose for each.
ARM_LAWS = {'arc': ('arc', False), 'drc': ('drc', False), 'ac': ('ac', False),
            'arc_tuned': ('arc', True), 'hybrid': ('hybrid', True),
            'admittance': ('admittance', True)}

ARM = Robot(
    family='arm', scenarios=('a1', 'a2'), study_laws=ARM_LAWS, sweep_laws=ARM_LAWS,
    errors=(Signal('path_mm', 'path_error', 1e3, 'path error (plane)', 'mm'),
            Signal('orientation_deg', 'orientation_error', 180.0 / math.pi, 'orientation error',
                   'deg'),
            Signal('e_f', 'e_f', 1.0, 'e_f = f_n - f_nd', 'N')),
    windows=('all', 'final'), kinds=('rms', 'max'), extras=frozenset({'status'}),
    inputs='tau',
    # the first adapted parameter is the payload's mass when the payload is what is unknown
    estimates=(Estimate('theta_hat', 'theta_hat'), Estimate('k_e_hat', 'theta_hat', True),
               Estimate('mu_hat', 'mu_hat'), Estimate('mass_hat', 'beta_hat1')),
    flag=bool,
    topics=('/arc_controller/internals', TRUTH_TOPIC, OLD_TRUTH_TOPIC,
            '/effort_controller/commands', '/diagnostics'),
    in_file_order=True, final_share=0.5, force_axes=3, sweep_spec='arm.yaml')

#: Every robot the package runs, by name.
ROBOTS = {'scara': SCARA, 'ur5e': ARM, 'panda': ARM}


def robot(name: str) -> Robot:
    """Return the table of the robot ``name``; ValueError for a robot the package lacks."""
    try:
        return ROBOTS[name]
    except KeyError:
        raise ValueError(f'robot {name!r} is not one of {", ".join(ROBOTS)}') from None
