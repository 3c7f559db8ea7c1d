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
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from pathlib import Path
from typing import Sequence

import numpy as np
import yaml

from .laws import tuned_file
from .sweep import _resolve, case_id, RESULT_COLUMNS, run_cases
from ..core.config.params import CONTROLLER_NODE, node_key

__all__ = ['SPACES', 'PROFILE', 'BUDGET', 'GLOBAL', 'LOCAL', 'INCUMBENTS', 'Range',
           'candidates', 'refine', 'profile_cases', 'evaluate', 'choose', 'tune',
           'tuning_markdown', 'write_gains', 'score', 'format_gain']


@dataclass(frozen=True)
class Range:
    """A searched gain's range [lo, hi] (log or linear) and why it is that range."""

    lo: float
    hi: float
    why: str
    scale: str = 'log'

    def sample(self, u: float) -> float:
        """Map u in [0, 1) to the range."""
        if self.scale == 'log':
            return math.exp(math.log(self.lo) + u * (math.log(self.hi) - math.log(self.lo)))
        return self.lo + u * (self.hi - self.lo)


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

#: Candidates per law besides its incumbent: a Latin hypercube over the ranges, then as many
#: again as LOCAL around the best of it (a box of LOCAL_SPAN of each range on either side).
GLOBAL, LOCAL = 16, 8
BUDGET = GLOBAL + LOCAL
LOCAL_SPAN = 0.15
SEED = 2026
DURATION = 4.0
NOISE, BIAS = 1.0, 1.0   # [N] of the profile's force sensor
#: The sensing profile every candidate runs: (scenario, force delay, command delay).
PROFILE = tuple((s, fd, cd) for s in ('s1', 's2') for cd in (0, 1) for fd in (0, 1, 2))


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


def incumbent(mode: str) -> dict:
    """Return the law's incumbent gains as values of its space (see INCUMBENTS)."""
    both = {**INCUMBENTS['paper'], **INCUMBENTS['exact_sensor']}
    return {k: both[k] for k in SPACES[mode]}


def candidates(mode: str, budget: int = GLOBAL, seed: int = SEED,
               space: dict | None = None, first: dict | None = None,
               key: int | None = None) -> list[dict]:
    """
    Return the incumbent and ``budget`` Latin-hypercube points over the law's space.

    ``space``, ``first`` and ``key`` (the random stream's index) default to the SCARA's
    :data:`SPACES`, :func:`incumbent` and the law's place in SPACES; the arms pass theirs.
    """
    space = SPACES[mode] if space is None else space
    rng = np.random.default_rng([seed, list(SPACES).index(mode) if key is None else key])
    u = {k: (rng.permutation(budget) + rng.random(budget)) / budget for k in space}
    drawn = [{k: float(f'{r.sample(float(u[k][i])):.4g}') for k, r in space.items()}
             for i in range(budget)]
    return [incumbent(mode) if first is None else dict(first)] + drawn


def refine(mode: str, best: dict, budget: int = LOCAL, seed: int = SEED,
           space: dict | None = None, key: int | None = None) -> list[dict]:
    """
    Return ``budget`` Latin-hypercube points in a box around ``best``, inside the ranges.

    The box spans LOCAL_SPAN of each range (in its own scale) on either side of the best,
    shifted inward where it would leave the range. ``space`` and ``key`` as in
    :func:`candidates`.
    """
    space = SPACES[mode] if space is None else space
    rng = np.random.default_rng([seed, list(SPACES).index(mode) if key is None else key, 1])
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


def profile_cases(mode: str, cands: Sequence[dict], duration: float = DURATION) -> list[dict]:
    """Return every candidate's profile cases, in order (candidate-major)."""
    cases = []
    for i, cand in enumerate(cands):
        for j, (scenario, fd, cd) in enumerate(PROFILE):
            sensing = {'force_delay_samples': fd, 'command_delay_samples': cd,
                       'force_noise': NOISE, 'force_bias': [BIAS, BIAS], 'seed': 101 + j}
            overrides = {**gains(mode, cand), **_resolve(sensing, scenario)}
            case = {'index': len(cases), 'controller': mode, 'mode': mode,
                    'scenario': scenario, 'duration': duration, 'overrides': overrides,
                    'values': {'candidate': i, **cand, 'force_delay_samples': fd,
                               'command_delay_samples': cd}}
            case['case_id'] = case_id(case)
            cases.append(case)
    return cases


def passes(row: dict) -> bool:
    """Tell whether a profile case passes: no plant-truth failure, no saturated sample."""
    return not row['failed'] and row['saturated'] == 0


def score(row: dict) -> float:
    """Return the combined RMS error: rms e_p in mm plus rms e_f in N."""
    return 1e3 * row['rms_e_p'] + row['rms_e_f']


def evaluate(rows: Sequence[dict]) -> list[dict]:
    """Summarize the rows per candidate: passed, worst and median score, in candidate order."""
    out = {}
    for r in rows:
        out.setdefault(int(r['candidate']), []).append(r)
    summary = []
    for i, rs in sorted(out.items()):
        scores = [score(r) for r in rs]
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
         sizes: tuple[int, int] = (GLOBAL, LOCAL), duration: float = DURATION
         ) -> tuple[dict, list[dict], list[dict]]:
    """
    Tune ``mode`` (resumable: the cases go to ``out``/tune_<mode>.csv).

    ``sizes``: the Latin hypercube's candidates and the local search's. Returns (the chosen
    candidate's summary, every summary, the candidates).
    """
    columns = ['candidate', *SPACES[mode], 'force_delay_samples', 'command_delay_samples']
    path = Path(out) / f'tune_{mode}.csv'

    def run(cands):
        rows = run_cases(profile_cases(mode, cands, duration), path,
                         columns + list(RESULT_COLUMNS), f'tune {mode}', workers=workers,
                         progress=progress)
        return evaluate(rows)
    cands = candidates(mode, sizes[0])
    first = choose(run(cands))
    cands += refine(mode, cands[first['candidate']], sizes[1])
    summary = run(cands)
    return choose(summary), summary, cands


def gains(mode: str, values: dict) -> dict:
    """Return the ``--set`` parameters a candidate stands for (conveniences resolved)."""
    resolved = _resolve({k: values[k] for k in SPACES[mode]}, 's1')
    return {k: _round(v) for k, v in resolved.items()}


def _round(v):
    """Six significant digits: what the parameter file holds is what the tuning ran."""
    if isinstance(v, (list, tuple)):
        return [_round(x) for x in v]
    return float(f'{v:.6g}')


def write_gains(mode: str, values: dict, path: str | Path | None = None) -> Path:
    """Write the chosen gains of ``mode`` as the controller node's parameter file."""
    path = Path(path) if path else tuned_file(mode)
    path.parent.mkdir(parents=True, exist_ok=True)
    params = {'mode': mode, **gains(mode, values)}
    head = (f"# The {mode} law's gains chosen by `arc-force-control tune` (docs/tuning.md):\n"
            '# the robust objective over the sensing profile (force delay 0-2 samples, command\n'
            '# delay 0-1, 1 N noise and bias). A ROS parameter file of the controller node.\n')
    body = ''.join(f'    {k}: {yaml.safe_dump(v, default_flow_style=True).strip()}\n'
                   .replace('\n...', '') for k, v in params.items())
    path.write_text(f'{head}{node_key(CONTROLLER_NODE)}:\n  ros__parameters:\n{body}')
    return path


def _condition(row: dict) -> int:
    """Return the place of a profile case's condition in PROFILE."""
    return PROFILE.index((row['scenario'], int(row['force_delay_samples']),
                          int(row['command_delay_samples'])))


def _fmt(v: float) -> str:
    return f'{v:.4g}'


def tuning_markdown(results: dict) -> str:
    """
    Write the tuning report: the procedure, and per law its ranges, choice and runners-up.

    ``results``: mode -> (chosen summary, all summaries, candidates), as :func:`tune` returns.
    """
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
