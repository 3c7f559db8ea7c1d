"""
One tuning procedure for every law: the same budget, the same robust objective, the same sensors.

Each law (ARC, DRC, AC and the two baselines) searches its own gains over ranges that hold
the physically sensible region (:data:`SPACES`, each range with its reason). The budget is
the same for all: the law's incumbent gains (ARC, DRC, AC: the paper's; the baselines: the
package's previous ones), :data:`GLOBAL` points of a seeded Latin hypercube over its ranges
(log scale), then :data:`LOCAL` points around the best of those (:func:`refine`). Every
candidate runs the whole sensing profile (:data:`PROFILE`): Section IV's S1 and S2 (4 s
each) under force delays of 0, 1 and 2 samples and command delays of 0 and 1 sample, each
with 1 N of force noise and a 1 N bias: twelve cases, scored from the plant's truth as in
the sweep.

The objective is robust, a candidate's worst case: first the number of profile cases it does
not pass (a plant-truth failure, or any saturated sample), then its largest
``rms e_p [mm] + rms e_f [N]`` over the profile. The least of both is chosen and written to
``config/tuned/<mode>.yaml`` (:mod:`~arc_force_control.analysis.laws`). Each baseline has
and searches its own PD loop (``motion_kp``, ``motion_kd``; ``admittance_kp``,
``admittance_kd``), so the nodes' defaults in ``config/controller.yaml`` are both baselines'
tuned gains at once.

The profile is the nominal plant (k_e 4000 N/m, the true robot, mu 0.3) under varied sensing:
the laws that adapt meet other plants better than the fixed-gain ones, and the sweeps, not
the tuning, measure that.

On an arm the procedure is the same, its data the arm's: ARC (whose gains DRC and AC run)
and the two baselines search :data:`ARM_SPACES` from :data:`ARM_INCUMBENTS` (the hand choice
of ``config/arms/law.yaml``) over the same profile on a1 and a2, scored by ``RMS path [mm]
+ RMS orientation [deg] + RMS e_f [N]``; the choice goes to
``config/arms/tuned/<robot>_<law>.yaml``.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from pathlib import Path
from typing import Callable, Sequence

import numpy as np
import yaml

from .laws import tuned_file
from .robots import robot as robot_table
from .sweep import (_resolve, check_parameters, new_case, result_columns, run_cases,
                    scaled)
from ..core.config.params import ConfigError, CONTROLLER_NODE, node_key

__all__ = ['SPACES', 'ARM_SPACES', 'PROFILE', 'ARM_PROFILE', 'BUDGET', 'GLOBAL', 'LOCAL',
           'INCUMBENTS', 'ARM_INCUMBENTS', 'Range', 'candidates', 'refine', 'profile_cases',
           'profile_sensor', 'sensing_profile', 'spaces', 'evaluate', 'choose', 'tune',
           'tuning_markdown', 'write_gains', 'score', 'format_gain',
           'gains', 'tuned_path']


@dataclass(frozen=True)
class Range:
    """A searched gain's range [lo, hi] (log or linear) and why it is that range."""

    lo: float
    hi: float
    why: str
    scale: str = 'log'

    def sample(self, u: float) -> float:
        """Map u in [0, 1) to the range."""
        return scaled(self.lo, self.hi, u, self.scale)


_ARC = {
    'd1': Range(0.5, 50.0, 'D_1 of xi_f = e_f + D_1 I_f (16), the corner of the force '
                'integral [1/s]: 10 in Section IV; from a twelfth of the 1 Hz reference to '
                'well above it'),
    'd2': Range(0.002, 0.05, 'D_2 of u_fa (21) [m/(N s)]: the force loop runs at k_e D_2, 2 '
                '1/s on 1000 N/m at the low end (slower than the reference), 250 1/s on 5000 '
                'N/m at the top (omega T = 0.5, where two samples of delay cost 57 degrees)'),
    'k_z_scale': Range(0.25, 16.0, 'K_z = (200, 400) N s/m of (44) times this: the '
                       'backstepping loop k_z / M_r from about 20 to 4000 1/s'),
    'k_rs_scale': Range(0.25, 16.0, "K_rs = (600, 600) of u_rs times this: the robust term's "
                        'slope inside its boundary layer'),
    'compensator_omega': Range(4.0, 40.0, 'the motion compensator (29) critically damped, '
                               'C_p = omega^2, D_p = 2 omega [rad/s]: 10 in Section IV; the '
                               'reference moves at 2 pi rad/s'),
    'phi_z': Range(300.0, 12000.0, 'phi_z of the boundary layer phi_z / (h_z + 1): thin '
                   'approaches a switching term (chattering), thick a weak one; 1500 in '
                   'Section IV'),
}

#: The baselines' PD motion loop: each baseline searches its own.
_MOTION = Range(20.0, 700.0, 'the PD motion loop critically damped, k_p = omega^2, k_d = 2 '
                'omega [rad/s]: omega T from 0.04 to 1.4 at T = 2 ms (the reference moves at 2 '
                'pi rad/s); near 1 a sample of command delay takes its phase margin')

#: The gains each law searches: name (a ``--set`` parameter or a sweep convenience) -> Range.
SPACES: dict[str, dict[str, Range]] = {
    'arc': dict(_ARC),
    'drc': dict(_ARC),
    # AC has no robust term: K_rs and phi_z do nothing there
    'ac': {k: v for k, v in _ARC.items() if k not in ('k_rs_scale', 'phi_z')},
    'hybrid': {
        'motion_omega': _MOTION,
        'hybrid_force_kp': Range(0.5, 100.0, 'proportional force gain [N/N]: above a few the '
                                 "loop feeds the sensor's noise to the command"),
        'hybrid_force_ki': Range(10.0, 3200.0, 'integral force gain [1/s]: from below the '
                                 'reference frequency to the previous exact-sensor choice'),
        'hybrid_normal_damping': Range(50.0, 1600.0, 'normal velocity damping [1/s]: on a '
                                       'surface of 1000-5000 N/m the arm bounces at about '
                                       '20-70 rad/s, which this must damp'),
    },
    'admittance': {
        'admittance_omega': _MOTION,
        'admittance_mass': Range(0.02, 10.0, 'the virtual mass m_a [kg], from a fiftieth to '
                                 'ten times the previous 1 kg'),
        'admittance_damping': Range(2.0, 1000.0, 'the virtual damping d_a [N s/m]: critical '
                                    'damping on the surface, 2 sqrt(k_e m_a), is 9 N s/m on '
                                    '1000 N/m with 0.02 kg and 450 on 5000 N/m with 10 kg'),
    },
}

_OMEGA = Range(5.0, 200.0, 'a critically damped loop, k_p = omega^2, k_d = 2 omega [rad/s]: '
               'omega T from 0.01 to 0.4 at T = 2 ms; the path moves at 1 rad/s')
#: The gains each law searches on an arm (ARC's are DRC's and AC's too).
ARM_SPACES: dict[str, dict[str, Range]] = {
    'arc': {
        'd1': Range(0.5, 50.0, 'D_1 of (16) [1/s]: from a quarter of the 0.5 Hz force '
                    'reference to far above it'),
        'd2': Range(0.002, 0.05, 'D_2 of (21) [m/(N s)]: the force loop at k_e D_2, 1 to '
                    '250 1/s over the set of k_e'),
        'omega_z': Range(5.0, 200.0, "K_z = omega_z M_r0 [1/s]: the backstepping loop's "
                         'bandwidth on the nominal inertia'),
        'omega_rs': Range(5.0, 300.0, "K_rs = omega_rs M_r0 [1/s]: the robust term's slope "
                          'inside its boundary layer'),
        'compensator_omega': Range(5.0, 60.0, 'the motion compensator (29) critically '
                                   'damped, C_p = omega^2, D_p = 2 omega [rad/s]'),
        'phi_z': Range(300.0, 12000.0, 'phi_z of the boundary layer [N m/s]'),
    },
    'hybrid': {
        'motion_omega': _OMEGA,
        'hybrid_force_kp': Range(0.1, 20.0, 'proportional force gain [N/N]'),
        'hybrid_force_ki': Range(1.0, 1000.0, 'integral force gain [1/s]'),
        'hybrid_normal_damping': Range(5.0, 500.0, 'normal velocity damping [1/s]: the tool '
                                       'bounces on 500-5000 N/m at about 10-50 rad/s'),
    },
    'admittance': {
        'admittance_omega': _OMEGA,
        'admittance_mass': Range(0.05, 10.0, 'the virtual mass m_a [kg]'),
        'admittance_damping': Range(5.0, 1000.0, 'the virtual damping d_a [N s/m]: critical '
                                    'damping 2 sqrt(k_e m_a) is 16 to 450 N s/m'),
    },
}


def spaces(robot: str = 'scara') -> dict[str, dict[str, Range]]:
    """Return the laws ``robot`` tunes and the gains each searches."""
    return _procedure(robot).spaces


#: Candidates per law besides its incumbent: a Latin hypercube over the ranges, then as many
#: again as LOCAL around the best of it (a box of LOCAL_SPAN of each range on either side).
GLOBAL, LOCAL = 16, 8
BUDGET = GLOBAL + LOCAL
LOCAL_SPAN = 0.15
SEED = 2026
DURATION = 4.0
NOISE, BIAS = 1.0, 1.0   # [N] of the profile's force sensor


def sensing_profile(robot: str = 'scara') -> tuple:
    """Return the sensing profile every candidate runs: (scenario, force delay, command delay)."""
    return tuple((s, fd, cd) for s in robot_table(robot).scenarios for cd in (0, 1)
                 for fd in (0, 1, 2))


PROFILE = sensing_profile('scara')
ARM_PROFILE = sensing_profile('ur5e')


#: Each law's incumbent, as values of its space. ARC, DRC, AC: Section IV's gains (D_1 = 10,
#: D_2 = 0.01, K_z = (200, 400), K_rs = (600, 600), C_p = 100, D_p = 20, phi_z = 1500). The
#: baselines: the gains the package chose for them on the exact nominal S1 case before this
#: procedure (a 500 rad/s motion loop).
INCUMBENTS = {
    'paper': {'d1': 10.0, 'd2': 0.01, 'k_z_scale': 1.0, 'k_rs_scale': 1.0,
              'compensator_omega': 10.0, 'phi_z': 1500.0},
    'exact_sensor': {'motion_omega': 500.0, 'hybrid_force_kp': 40.0, 'hybrid_force_ki': 3200.0,
                     'hybrid_normal_damping': 800.0, 'admittance_omega': 500.0,
                     'admittance_mass': 1.0, 'admittance_damping': 5.0},
}


#: An arm's incumbents: config/arms/law.yaml's values as points of each space.
ARM_INCUMBENTS = {
    'arc': {'d1': 10.0, 'd2': 0.01, 'omega_z': 40.0, 'omega_rs': 100.0,
            'compensator_omega': 30.0, 'phi_z': 1500.0},
    'hybrid': {'motion_omega': 20.0, 'hybrid_force_kp': 1.0, 'hybrid_force_ki': 40.0,
               'hybrid_normal_damping': 60.0},
    'admittance': {'admittance_omega': 50.0, 'admittance_mass': 1.0,
                   'admittance_damping': 100.0},
}


def incumbent(mode: str, robot: str = 'scara') -> dict:
    """Return the law's incumbent gains on ``robot`` as values of its space."""
    return dict(_procedure(robot).incumbents[mode])


#: Each robot's first random stream: a law's is this plus its place among the robot's laws.
_STREAMS = {'scara': 0, 'ur5e': 10, 'panda': 13}


def _stream_of(mode: str, robot: str) -> int:
    """Return the index of the law's random stream on ``robot``: each its own."""
    return _STREAMS[robot] + list(spaces(robot)).index(mode)


def candidates(mode: str, budget: int = GLOBAL, seed: int = SEED,
               robot: str = 'scara') -> list[dict]:
    """Return the incumbent and ``budget`` Latin-hypercube points over the law's space."""
    space = spaces(robot)[mode]
    rng = np.random.default_rng([seed, _stream_of(mode, robot)])
    u = {k: (rng.permutation(budget) + rng.random(budget)) / budget for k in space}
    drawn = [{k: float(f'{r.sample(float(u[k][i])):.4g}') for k, r in space.items()}
             for i in range(budget)]
    return [incumbent(mode, robot)] + drawn


def refine(mode: str, best: dict, budget: int = LOCAL, seed: int = SEED,
           robot: str = 'scara') -> list[dict]:
    """
    Return ``budget`` Latin-hypercube points in a box around ``best``, inside the ranges.

    The box spans LOCAL_SPAN of each range (in its own scale) on either side of the best,
    shifted inward where it would leave the range.
    """
    space = spaces(robot)[mode]
    rng = np.random.default_rng([seed, _stream_of(mode, robot), 1])
    u = {k: (rng.permutation(budget) + rng.random(budget)) / budget for k in space}
    out = [{} for _ in range(budget)]
    for k, r in space.items():
        log = r.scale == 'log'
        lo, hi = (math.log(r.lo), math.log(r.hi)) if log else (r.lo, r.hi)
        x = math.log(best[k]) if log else best[k]
        half = LOCAL_SPAN * (hi - lo)
        a = min(max(x - half, lo), hi - 2.0 * half)
        for i in range(budget):
            v = a + 2.0 * half * float(u[k][i])
            out[i][k] = float(f'{math.exp(v) if log else v:.4g}')
    return out


def profile_sensor(j: int, robot: str = 'scara') -> dict:
    """Return the sensor parameters of the profile's case ``j`` on ``robot``."""
    _, fd, cd = sensing_profile(robot)[j]
    return {'force_delay_samples': fd, 'command_delay_samples': cd, 'force_noise': NOISE,
            'force_bias': [BIAS] * robot_table(robot).force_axes, 'seed': 101 + j}


def profile_cases(mode: str, cands: Sequence[dict], duration: float = DURATION,
                  robot: str = 'scara', fixed: dict | None = None) -> list[dict]:
    """
    Return every candidate's profile cases on ``robot``, in order (candidate-major).

    ``fixed``: parameters every case runs with (``tune --set``), beneath the candidate's
    gains and the profile's sensing.
    """
    extra = {**(fixed or {}), **_procedure(robot).overrides}
    cases = []
    for i, cand in enumerate(cands):
        for j, (scenario, fd, cd) in enumerate(sensing_profile(robot)):
            overrides = {**gains(mode, cand, robot), **extra, **profile_sensor(j, robot)}
            values = {'candidate': i, **cand, 'force_delay_samples': fd,
                      'command_delay_samples': cd}
            cases.append(new_case(robot, mode, mode, scenario, duration, values, overrides,
                                  index=len(cases)))
    return cases


def passes(row: dict) -> bool:
    """Tell whether a profile case passes: no plant-truth failure, no saturated sample."""
    return not row['failed'] and row['saturated'] == 0


def score(row: dict, robot: str = 'scara') -> float:
    """
    Return a profile case's combined RMS error over the run.

    On the SCARA rms e_p in mm plus rms e_f in N; on an arm the path [mm], the orientation
    [deg] and the force error [N].
    """
    return sum(scale * row[column]
               for column, scale in _procedure(robot).score)


def evaluate(rows: Sequence[dict], robot: str = 'scara') -> list[dict]:
    """Summarize the rows per candidate: passed, worst and median score, in candidate order."""
    out = {}
    for r in rows:
        out.setdefault(int(r['candidate']), []).append(r)
    summary = []
    for i, rs in sorted(out.items()):
        scores = [score(r, robot) for r in rs]
        finite = [s for s in scores if math.isfinite(s)]
        summary.append({'candidate': i, 'cases': len(rs), 'passed': sum(map(passes, rs)),
                        'worst': max(finite) if len(finite) == len(scores) else math.inf,
                        'median': float(np.median(finite)) if finite else math.inf,
                        'rows': rs})
    return summary


def choose(summary: Sequence[dict]) -> dict:
    """Return the candidate that fails the fewest profile cases, then has the least worst."""
    return min(summary, key=lambda s: (s['cases'] - s['passed'], s['worst'], s['candidate']))


def tune(mode: str, out: str | Path, workers: int | None = None, progress: bool = True,
         sizes: tuple[int, int] = (GLOBAL, LOCAL), duration: float = DURATION,
         robot: str = 'scara', fixed: dict | None = None
         ) -> tuple[dict, list[dict], list[dict]]:
    """
    Tune ``mode`` on ``robot`` (resumable: its cases go to ``out``).

    The cases are kept in ``out``/tune_<mode>.csv, on an arm ``out``/tune_<robot>_<mode>.csv.

    ``sizes``: the Latin hypercube's candidates and the local search's. ``fixed``: parameters
    every case runs with (``tune --set``; ConfigError for one the procedure sets itself: a
    tuned gain, the sensing profile's, or not a parameter). Returns (the chosen candidate's
    summary, every summary, the candidates).
    """
    space = spaces(robot)[mode]
    fixed = dict(fixed or {})
    tuned = {*space, *gains(mode, {k: r.lo for k, r in space.items()}, robot)}
    profile = {k for j in range(len(sensing_profile(robot))) for k in profile_sensor(j, robot)}
    owned = sorted(set(fixed) & (tuned | profile | set(_procedure(robot).overrides)))
    if owned:
        raise ConfigError(f'tune --set {", ".join(owned)}: the tuning procedure sets it (a '
                          'tuned gain, or the sensing profile every law is tuned on)')
    check_parameters(fixed, 'tune --set', robot)
    columns = ['candidate', *space, 'force_delay_samples', 'command_delay_samples']
    path = Path(out) / _procedure(robot).cases_file.format(mode=mode, robot=robot)

    def run(cands):
        rows = run_cases(profile_cases(mode, cands, duration, robot, fixed), path,
                         columns + list(result_columns(robot)), f'tune {robot} {mode}',
                         workers=workers, progress=progress)
        return evaluate(rows, robot)
    cands = candidates(mode, sizes[0], robot=robot)
    first = choose(run(cands))
    cands += refine(mode, cands[first['candidate']], sizes[1], robot=robot)
    summary = run(cands)
    return choose(summary), summary, cands


def gains(mode: str, values: dict, robot: str = 'scara') -> dict:
    """Return the ``--set`` parameters a candidate stands for (conveniences resolved)."""
    resolved = _resolve({k: values[k] for k in spaces(robot)[mode]}, 's1')
    return {k: _round(v) for k, v in resolved.items()}


def _round(v):
    """Six significant digits: what the parameter file holds is what the tuning ran."""
    if isinstance(v, (list, tuple)):
        return [_round(x) for x in v]
    return float(f'{v:.6g}')


def tuned_path(mode: str, robot: str = 'scara') -> Path:
    """Return the parameter file of the gains tuned for ``mode`` on ``robot``."""
    return _procedure(robot).gains_file(mode, robot)


def _arm_gains_file(mode: str, robot: str) -> Path:
    """Return config/arms/tuned/<robot>_<mode>.yaml."""
    from ..core.config.urdf_params import arm_config_dir
    return arm_config_dir() / 'tuned' / f'{robot}_{mode}.yaml'


def write_gains(mode: str, values: dict, path: str | Path | None = None,
                robot: str = 'scara') -> Path:
    """Write the chosen gains of ``mode`` on ``robot`` as the controller node's parameter file."""
    path = Path(path) if path else tuned_path(mode, robot)
    path.parent.mkdir(parents=True, exist_ok=True)
    procedure = _procedure(robot)
    params = {**({'mode': mode} if procedure.names_mode else {}), **gains(mode, values, robot)}
    body = ''.join(f'    {k}: {yaml.safe_dump(v, default_flow_style=True).strip()}\n'
                   .replace('\n...', '') for k, v in params.items())
    path.write_text(f'{procedure.header.format(mode=mode, robot=robot)}'
                    f'{node_key(CONTROLLER_NODE)}:\n  ros__parameters:\n{body}')
    return path


def _condition(row: dict, robot: str = 'scara') -> int:
    """Return the place of a profile case's condition in the robot's sensing profile."""
    return sensing_profile(robot).index((row['scenario'], int(row['force_delay_samples']),
                                         int(row['command_delay_samples'])))


def _fmt(v: float) -> str:
    return f'{v:.4g}'


def tuning_markdown(results: dict) -> str:
    """
    Return the tuning report of one kind of robot.

    ``results``: (robot, law) -> (chosen summary, all summaries, candidates), as :func:`tune`
    returns.
    """
    families = {robot_table(robot).family for robot, _ in results}
    if len(families) != 1:
        raise ValueError('a tuning report is of the SCARA or of the arms, not both')
    return _MARKDOWN[families.pop()](results)


def _section_iv_tuning_markdown(results: dict) -> str:
    """Return the SCARA's report: the procedure, per law its ranges, choice and runners-up."""
    results = {law: result for (_, law), result in results.items()}
    profile = ', '.join(sorted({s for s, _, _ in PROFILE}))
    lines = [
        'Every law is tuned by one procedure with one budget: its incumbent gains (ARC, DRC, '
        "AC: the paper's; the baselines: the previous exact-sensor choice), "
        f'{GLOBAL} Latin-hypercube points over its ranges (log scale, seed {SEED}), then '
        f'{LOCAL} more in a box around the best of those ({LOCAL_SPAN:.0%} of each range on '
        f'either side): {BUDGET + 1} candidates each. Every candidate runs the sensing '
        'profile: '
        f'{profile.upper()} ({DURATION:g} s) x force delay 0, 1, 2 samples x command delay '
        f'0, 1 sample, with {NOISE:g} N of force noise and a {BIAS:g} N bias '
        f'({len(PROFILE)} cases). A case passes when the plant never lost contact, no '
        'stop or safe command came and no torque saturated. The choice is robust: the '
        'fewest cases not passed, then the least worst RMS e_p [mm] + RMS e_f [N] over the '
        "profile. Each baseline searches its own motion loop. The profile's plant is the "
        'nominal one (k_e 4000 N/m, the true robot, mu 0.3): how each law meets other '
        'plants is for the sweeps to measure, not tuned for. '
        'Regenerate with `make tune`, which also writes `config/tuned/<law>.yaml`; '
        "`arc_paper` in the sweeps is ARC with the paper's gains.", '',
        '## Summary', '',
        f'Of the {len(PROFILE)} profile cases, how many each law passes with the gains chosen '
        "and with its incumbent (the paper's for ARC, DRC and AC), and the worst score.", '',
        '| law | chosen: passed | worst score | incumbent: passed | worst score |',
        '| --- | --- | --- | --- | --- |']
    for mode, (best, summary, _) in results.items():
        inc = summary[0]
        lines.append(f'| {mode} | {best["passed"]} of {best["cases"]} | {best["worst"]:.2f} | '
                     f'{inc["passed"]} of {inc["cases"]} | {inc["worst"]:.2f} |')
    lines.append('')
    for mode, (best, summary, cands) in results.items():
        space = SPACES[mode]
        lines += [f'## {mode}', '', '| gain | range | why |', '| --- | --- | --- |']
        lines += [f'| `{k}` | {_fmt(r.lo)} - {_fmt(r.hi)} | {r.why} |' for k, r in space.items()]
        lines.append('')
        chosen = gains(mode, cands[best['candidate']])
        inc = summary[0]
        few = inc['passed'] <= inc['cases'] // 2   # name the fewer: the passed or the rest
        named = '; '.join(f'{r["scenario"].upper()}, force delay '
                          f'{int(r["force_delay_samples"])}, command delay '
                          f'{int(r["command_delay_samples"])}'
                          for r in sorted(inc['rows'], key=_condition) if passes(r) == few)
        passed = ('those at ' if few else 'all but ') + named
        lines += [f'Chosen (candidate {best["candidate"]}): '
                  + ', '.join(f'`{k}: {format_gain(v)}`' for k, v in chosen.items())
                  + f' - passes {best["passed"]} of {best["cases"]} profile cases, worst '
                  f'score {best["worst"]:.2f}, median {best["median"]:.2f}.', '',
                  f'The incumbent (candidate 0) passes {inc["passed"]} of {inc["cases"]}'
                  + (f' ({passed})' if 0 < inc['passed'] < inc['cases'] else '')
                  + f', worst {inc["worst"]:.2f}, median {inc["median"]:.2f}.', '',
                  '| candidate | ' + ' | '.join(space) + ' | passed | worst | median |',
                  '| --- | ' + ' | '.join('---' for _ in space) + ' | --- | --- | --- |']
        ranked = sorted(summary, key=lambda s: (s['cases'] - s['passed'], s['worst']))
        shown = ranked[:5] + ([inc] if inc not in ranked[:5] else [])
        for s in shown:
            c = cands[s['candidate']]
            lines.append(f'| {s["candidate"]} | ' + ' | '.join(_fmt(c[k]) for k in space)
                         + f' | {s["passed"]}/{s["cases"]} | {s["worst"]:.2f} | '
                         f'{s["median"]:.2f} |')
        lines.append('')
    return '\n'.join(lines).rstrip() + '\n'


def format_gain(v) -> str:
    """Format a gain (a number or a list of them) to 4 significant digits."""
    if isinstance(v, (list, tuple)):
        return '[' + ', '.join(_fmt(x) for x in v) + ']'
    return _fmt(v)


def _arm_tuning_markdown(results: dict) -> str:
    """Return the arms' report: per (robot, law) the chosen gains, the incumbent's result."""
    lines = ['## Summary', '',
             '| robot | law | chosen: passed, worst score | incumbent: passed, worst score |',
             '| --- | --- | --- | --- |']
    for (robot, law), (best, summary, cands) in sorted(results.items()):
        inc = summary[0]
        lines.append(f'| {robot} | {law} | {best["passed"]}/{best["cases"]}, '
                     f'{best["worst"]:.2f} | {inc["passed"]}/{inc["cases"]}, '
                     f'{inc["worst"]:.2f} |')
    for (robot, law), (best, summary, cands) in sorted(results.items()):
        chosen = cands[best['candidate']]
        lines += ['', f'## {robot} {law}', '',
                  f'Candidate {best["candidate"]} of {len(cands)} '
                  f'({"the incumbent" if best["candidate"] == 0 else "searched"}).', '',
                  '| gain | range | incumbent | chosen |', '| --- | --- | --- | --- |']
        for k, r in ARM_SPACES[law].items():
            lines.append(f'| {k} | {format_gain(r.lo)}-{format_gain(r.hi)} | '
                         f'{format_gain(cands[0][k])} | {format_gain(chosen[k])} |')
        worst = max(best['rows'], key=lambda row: score(row, robot))
        lines += ['', f'Chosen: median score {best["median"]:.2f}, worst {best["worst"]:.2f} '
                  f'({worst["scenario"]}, force delay {int(worst["force_delay_samples"])}, '
                  f'command delay {int(worst["command_delay_samples"])}).']
    return '\n'.join(lines) + '\n'


#: Each kind of robot's tuning report.
_MARKDOWN = {'scara': _section_iv_tuning_markdown, 'arm': _arm_tuning_markdown}


@dataclass(frozen=True)
class _Procedure:
    """What the one tuning procedure takes from each kind of robot."""

    spaces: dict                         # the laws it tunes and the gains each searches
    incumbents: dict                     # each law's incumbent, as values of its space
    score: tuple                         # (column of a profile case's row, scale)
    overrides: dict                      # what every profile case runs with besides
    cases_file: str                      # where the cases go, under the tuning's folder
    gains_file: Callable[[str, str], Path]   # (law, robot) -> the file the choice goes to
    header: str                          # of that parameter file
    names_mode: bool                     # whether that file names the law's mode


def _procedure(robot: str) -> _Procedure:
    return _PROCEDURES[robot_table(robot).family]


_PROCEDURES = {
    'scara': _Procedure(
        spaces=SPACES, incumbents={mode: {k: {**INCUMBENTS['paper'],
                                              **INCUMBENTS['exact_sensor']}[k] for k in space}
                                   for mode, space in SPACES.items()},
        score=(('rms_e_p', 1e3), ('rms_e_f', 1.0)), overrides={},
        cases_file='tune_{mode}.csv', gains_file=lambda mode, robot: tuned_file(mode),
        header="# The {mode} law's gains chosen by `arc-force-control tune` (docs/tuning.md):\n"
               '# the robust objective over the sensing profile (force delay 0-2 samples, '
               'command\n# delay 0-1, 1 N noise and bias). A ROS parameter file of the '
               'controller node.\n', names_mode=True),
    # the online certificate is off: the score does not use it, and it costs a kinematics
    # pass a sample (the torques, and so the score, are the same with it)
    'arm': _Procedure(
        spaces=ARM_SPACES, incumbents=ARM_INCUMBENTS,
        score=(('rms_path_mm', 1.0), ('rms_orientation_deg', 1.0), ('rms_e_f', 1.0)),
        overrides={'certificate_window': 0.0},
        cases_file='tune_{robot}_{mode}.csv', gains_file=_arm_gains_file,
        header='# {mode} on the {robot}: chosen by `make arm-tune` (analysis/tuning.py): '
               'incumbent, Latin hypercube,\n# local search over a1 and a2 under the sensing '
               'profile; objective: fewest failed cases,\n# then the least worst score.\n',
        names_mode=False),
}
