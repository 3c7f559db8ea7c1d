"""
The tuning procedure of :mod:`~arc_force_control.analysis.tuning`, on the general arms.

The same budget and objective as on the SCARA: each law's incumbent (the package's hand
choice in ``config/arms/law.yaml``), :data:`~arc_force_control.analysis.tuning.GLOBAL`
points of the same seeded Latin hypercube over the law's ranges (:data:`ARM_SPACES`), then
:data:`~arc_force_control.analysis.tuning.LOCAL` points around the best. A candidate runs
the profile :data:`ARM_PROFILE`, the SCARA's sensing profile on the arm's scenarios: a1 and
a2 (:data:`ARM_DURATION` s each) under force delays of 0, 1 and 2 samples and command delays
of 0 and 1 sample, each with 1 N of force noise and a 1 N bias on each axis: twelve cases. A
case passes when the plant never lost contact, no torque saturated and the law never fell
back on its safe command; the chosen candidate
fails the fewest cases, then has the least worst ``RMS path [mm] + RMS orientation [deg] +
RMS e_f [N]`` over the run.

Tuned are ARC (its gains are DRC's and AC's too: those are ARC's configurations, as in
Section IV) and the two baselines; each result goes to ``config/arms/tuned/<robot>_<law>.yaml``,
which :func:`~arc_force_control.core.arm_params.load_arm_config` reads after the package's
files.
"""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor
import json
import math
from pathlib import Path
from typing import Sequence

import numpy as np

from .metrics import run_metrics
from .tuning import candidates, choose, format_gain, GLOBAL, LOCAL, Range, refine, SEED
from ..core.arm_params import arm_config_dir, CONTROLLER_NODE
from ..core.params import node_key

__all__ = ['ARM_SPACES', 'ARM_INCUMBENTS', 'ARM_PROFILE', 'ARM_DURATION', 'TUNED_LAWS',
           'arm_gains', 'run_candidate', 'tune_arm', 'write_arm_gains', 'arm_tuning_markdown',
           'arm_score', 'profile_sensor', 'tuned_path']

ARM_DURATION = 4.0
NOISE, BIAS = 1.0, 1.0   # [N] of the profile's force sensor
#: (scenario, force delay, command delay), as the SCARA's profile
ARM_PROFILE = tuple((s, fd, cd) for s in ('a1', 'a2') for cd in (0, 1) for fd in (0, 1, 2))
TUNED_LAWS = ('arc', 'hybrid', 'admittance')

_OMEGA = Range(5.0, 200.0, 'a critically damped loop, k_p = omega^2, k_d = 2 omega [rad/s]: '
               'omega T from 0.01 to 0.4 at T = 2 ms; the path moves at 1 rad/s')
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
#: The incumbents: config/arms/law.yaml's values as points of each space.
ARM_INCUMBENTS = {
    'arc': {'d1': 10.0, 'd2': 0.01, 'omega_z': 40.0, 'omega_rs': 100.0,
            'compensator_omega': 30.0, 'phi_z': 1500.0},
    'hybrid': {'motion_omega': 20.0, 'hybrid_force_kp': 1.0, 'hybrid_force_ki': 40.0,
               'hybrid_normal_damping': 60.0},
    'admittance': {'admittance_omega': 50.0, 'admittance_mass': 1.0,
                   'admittance_damping': 100.0},
}


def arm_gains(values: dict) -> dict:
    """Return the law parameters a candidate stands for (the omegas resolved), 6 digits."""
    out = {}
    for k, v in values.items():
        if k == 'compensator_omega':
            out['c_p'], out['d_p'] = v * v, 2.0 * v
        elif k == 'motion_omega':
            out['motion_kp'], out['motion_kd'] = v * v, 2.0 * v
        elif k == 'admittance_omega':
            out['admittance_kp'], out['admittance_kd'] = v * v, 2.0 * v
        else:
            out[k] = v
    return {k: float(f'{v:.6g}') for k, v in out.items()}


def arm_score(m: dict) -> float:
    """Return RMS path [mm] + RMS orientation [deg] + RMS e_f [N] over the whole run."""
    return m['rms_path_mm_all'] + m['rms_orientation_deg_all'] + m['rms_e_f_all']


def profile_sensor(j: int) -> dict:
    """Return the sensor parameters of the profile's case ``j``."""
    _, fd, cd = ARM_PROFILE[j]
    return {'force_delay_samples': fd, 'command_delay_samples': cd, 'force_noise': NOISE,
            'force_bias': [BIAS] * 3, 'seed': 101 + j}


def run_candidate(job: tuple) -> dict:
    """Run one (robot, law, candidate index, values, profile case j, duration): its row."""
    robot, law, index, values, j, duration = job
    from ..core.arm_simulate import simulate_arm
    scenario = ARM_PROFILE[j][0]
    row = {'candidate': index, 'case': j, 'scenario': scenario, **values}
    try:
        # the online certificate is off: the score does not use it, and it costs a kinematics
        # pass a sample (the torques, and so the score, are the same with it)
        log = simulate_arm(robot, scenario, law, duration,
                           overrides={**arm_gains(values), 'certificate_window': 0.0},
                           tuned=False, sensor=profile_sensor(j))
        m = run_metrics(log.columns, robot=robot)
        row.update(failed=not m['contact_kept'] or m['faults'] > 0 or m['stop_samples'] > 0,
                   saturated=m['saturated'],
                   score=arm_score(m))
    except (FloatingPointError, np.linalg.LinAlgError, ZeroDivisionError) as exc:
        row.update(failed=True, saturated=0, score=math.inf, error=str(exc)[:200])
    return row


def _summarize(rows: Sequence[dict]) -> list[dict]:
    out: dict[int, list] = {}
    for r in rows:
        out.setdefault(int(r['candidate']), []).append(r)
    summary = []
    for i, rs in sorted(out.items()):
        passed = sum(1 for r in rs if not r['failed'] and r['saturated'] == 0)
        scores = [r['score'] for r in rs]
        summary.append({'candidate': i, 'cases': len(rs), 'passed': passed,
                        'worst': max(scores), 'median': float(np.median(scores)),
                        'rows': rs})
    return summary


def tune_arm(robot: str, law: str, out: str | Path, workers: int = 2,
             sizes: tuple[int, int] = (GLOBAL, LOCAL), duration: float = ARM_DURATION,
             progress=None) -> tuple[dict, list[dict], list[dict]]:
    """
    Tune ``law`` on ``robot`` (resumable: rows kept in ``out``/arm_<robot>_<law>.jsonl).

    Returns (the chosen candidate's summary, every summary, the candidates).
    """
    space = ARM_SPACES[law]
    key = 10 + 3 * ('ur5e', 'panda').index(robot) + TUNED_LAWS.index(law)
    path = Path(out) / f'arm_{robot}_{law}.jsonl'
    path.parent.mkdir(parents=True, exist_ok=True)
    done = {}

    def key_of(values: dict, j: int) -> tuple:
        return (json.dumps(values, sort_keys=True), j, duration)
    if path.is_file():
        for line in path.read_text().splitlines():
            r = json.loads(line)
            done[(json.dumps(r['values'], sort_keys=True), r['case'], r['duration'])] = r['row']

    def run(cands: list[dict]) -> list[dict]:
        jobs = [(robot, law, i, c, j, duration) for i, c in enumerate(cands)
                for j in range(len(ARM_PROFILE))]
        todo = [job for job in jobs if key_of(job[3], job[4]) not in done]
        with ProcessPoolExecutor(max_workers=workers) as pool, path.open('a') as f:
            for job, row in zip(todo, pool.map(run_candidate, todo)):
                done[key_of(job[3], job[4])] = row
                f.write(json.dumps({'values': job[3], 'case': job[4], 'duration': duration,
                                    'row': row}) + '\n')
                f.flush()
                if progress is not None:
                    progress(f'{robot} {law} candidate {job[2]} case {job[4]}: score '
                             f'{row["score"]:.3f}')
        rows = []
        for i, c in enumerate(cands):
            for j in range(len(ARM_PROFILE)):
                rows.append({**done[key_of(c, j)], 'candidate': i})
        return _summarize(rows)
    cands = candidates(law, sizes[0], SEED, space, ARM_INCUMBENTS[law], key)
    first = choose(run(cands))
    cands += refine(law, cands[first['candidate']], sizes[1], SEED, space, key)
    summary = run(cands)
    return choose(summary), summary, cands


def tuned_path(robot: str, law: str) -> Path:
    """Return config/arms/tuned/<robot>_<law>.yaml."""
    return arm_config_dir() / 'tuned' / f'{robot}_{law}.yaml'


def write_arm_gains(robot: str, law: str, values: dict, path: str | Path | None = None
                    ) -> Path:
    """Write the chosen gains as a parameter file of the controller node."""
    import yaml
    path = Path(path) if path is not None else tuned_path(robot, law)
    path.parent.mkdir(parents=True, exist_ok=True)
    header = (f'# {law} on the {robot}: chosen by `make arm-tune` (analysis/arm_tuning.py): '
              'incumbent, Latin hypercube,\n# local search over a1 and a2 under the sensing '
              'profile; objective: fewest failed cases,\n# then the least worst score.\n')
    body = yaml.safe_dump({node_key(CONTROLLER_NODE): {
        'ros__parameters': arm_gains(values)}}, sort_keys=False)
    path.write_text(header + body)
    return path


def arm_tuning_markdown(results: dict) -> str:
    """Return the report: per (robot, law) the chosen gains and the incumbent's result."""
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
        worst = max(best['rows'], key=lambda row: row['score'])
        _, fd, cd = ARM_PROFILE[worst['case']]
        lines += ['', f'Chosen: median score {best["median"]:.2f}, worst {best["worst"]:.2f} '
                  f'({worst["scenario"]}, force delay {fd}, command delay {cd}).']
    return '\n'.join(lines)
