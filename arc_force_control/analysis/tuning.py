"""
Fair tuning of the classic baselines: a documented grid search on the nominal S1 case.

Every baseline gets the same torque limits, sample rate, safety layer, filtered references
and (57) start as ARC, whose gains stay the paper's. Each baseline's gains come from a grid
over its own parameters on Section IV's S1 (10 s, exact sensors); the score is the combined
RMS error ``rms e_p [mm] + rms e_f [N]`` over the whole run, and a grid point qualifies only
if the run keeps contact, never saturates a torque or sends the safe command, and does not
chatter (RMS of u_r above 50 Hz under 2 % of its peak, the threshold the claims use). The
best qualifying point is frozen into ``config/controller.yaml``.

The motion loop's two gains are searched as one natural frequency, critically damped:
k_p = omega^2, k_d = 2 omega (the ``motion_omega`` axis).
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

from .sweep import run_sweep, spec_from_dict

__all__ = ['GRIDS', 'tuning_spec', 'tune', 'score', 'qualifies', 'tuning_markdown',
           'CHATTER_LIMIT', 'reference_case', 'gains_of', 'frozen_gains']

CHATTER_LIMIT = 0.02
#: Grid points within this fraction of the best score tie; see :func:`choose`.
TIE = 0.02

#: The grids searched, per baseline: parameter -> values.
GRIDS = {
    'hybrid': {
        'motion_omega': [300.0, 500.0, 700.0, 1000.0],
        'hybrid_force_kp': [40.0, 80.0, 160.0, 320.0],
        'hybrid_force_ki': [200.0, 800.0, 3200.0],
        'hybrid_normal_damping': [200.0, 400.0, 800.0],
    },
    # the admittance drives the same inner motion loop: hybrid's tuned motion_kp, motion_kd
    'admittance': {
        'admittance_mass': [0.125, 0.25, 0.5, 1.0, 2.0, 4.0],
        'admittance_damping': [0.5, 1.0, 2.0, 5.0, 10.0, 20.0],
    },
}


def reference_case(controller: str = 'arc', duration: float = 10.0) -> dict:
    """Return the tuning case itself (nominal S1, exact sensors) for ``controller``."""
    case = {'index': 0, 'controller': controller, 'scenario': 's1', 'duration': duration,
            'values': {}, 'overrides': {}}
    from .sweep import case_id
    return {**case, 'case_id': case_id(case)}


def tuning_spec(mode: str, grid: dict | None = None, duration: float = 10.0,
                fixed: dict | None = None):
    """Return the sweep that tunes ``mode``: its grid on S1, exact sensors, 10 s."""
    return spec_from_dict({'name': f'tune-{mode}', 'scenario': 's1', 'duration': duration,
                           'controllers': [mode], 'design': 'grid', 'fixed': fixed or {},
                           'axes': {k: list(v) for k, v in (grid or GRIDS[mode]).items()}},
                          f'tuning grid of {mode}')


def qualifies(row: dict) -> bool:
    """Contact kept, no saturation, no safe command, no chattering."""
    return (not row['failed'] and row['saturated'] == 0 and row['output_faults'] == 0
            and row['chatter'] < CHATTER_LIMIT)


def score(row: dict) -> float:
    """Return the combined RMS error: rms e_p in mm plus rms e_f in N."""
    return 1e3 * row['rms_e_p'] + row['rms_e_f']


def tune(mode: str, out: str | Path, workers: int | None = None, grid: dict | None = None,
         duration: float = 10.0, progress: bool = True, fixed: dict | None = None
         ) -> tuple[dict | None, list[dict]]:
    """
    Run the grid of ``mode`` (resumable, in ``out``); return (the chosen row, all rows).

    ``fixed``: parameters held for the whole grid (the admittance's inner motion loop).
    """
    spec = tuning_spec(mode, grid, duration, fixed)
    rows = run_sweep(spec, Path(out) / f'tune_{mode}.csv', workers=workers, progress=progress)
    return choose(rows), rows


def choose(rows: list[dict]) -> dict | None:
    """
    Return the qualifying row of least chattering among those within TIE of the best.

    On the exact nominal case the score reaches a floor (the filtered references' own
    transient against f_nd, r_pd) that ever higher gains only approach: past that point a
    grid point buys nothing here and costs robustness, so the tie goes to the smoothest input.
    """
    ok = [r for r in rows if qualifies(r)]
    if not ok:
        return None
    best = min(score(r) for r in ok)
    return min((r for r in ok if score(r) <= best * (1.0 + TIE)), key=lambda r: r['chatter'])


def gains_of(row: dict, mode: str, grid: dict | None = None) -> dict:
    """Return the controller parameters a tuning row stands for (motion_omega expanded)."""
    out = {}
    for name in (grid or GRIDS[mode]):
        if name == 'motion_omega':
            w = float(row[name])
            out['motion_kp'], out['motion_kd'] = w * w, 2.0 * w
        else:
            out[name] = float(row[name])
    return out


def tuning_markdown(results: dict, arc_row: dict | None = None,
                    grids: dict | None = None, fixed: dict | None = None) -> str:
    """Write the tuning report: the method, each grid, the chosen gains, the runners-up."""
    grids = grids or GRIDS
    lines = ['Each baseline is tuned by a grid search on the nominal S1 case (10 s, exact '
             'sensors, the same torque limits, safety layer and references as ARC). Score: '
             'RMS e_p [mm] + RMS e_f [N] over the run; a point qualifies only with contact '
             f'kept, no saturation, no safe command and chattering under {CHATTER_LIMIT:.0%}. '
             f'Points within {TIE:.0%} of the best score tie, and the tie goes to the least '
             'chattering input: on this exact case the score has a floor that ever higher '
             'gains only approach. '
             "ARC keeps the paper's gains. Regenerate with `make tune`.", '']
    if arc_row is not None:
        lines += [f'ARC on the same case: RMS e_p {1e3 * arc_row["rms_e_p"]:.2f} mm, RMS e_f '
                  f'{arc_row["rms_e_f"]:.2f} N, score {score(arc_row):.2f}.', '']
    for mode, (best, rows) in results.items():
        grid = grids[mode]
        ok = sorted((r for r in rows if qualifies(r)), key=score)
        ties = [r for r in ok if score(r) <= score(ok[0]) * (1.0 + TIE)] if ok else []
        lines += [f'### {mode}', '',
                  'Grid: ' + '; '.join(f'`{k}` {", ".join(f"{v:g}" for v in vals)}'
                                       for k, vals in grid.items())
                  + f' ({len(rows)} points, {len(ok)} qualify).'
                  + (' Held: ' + ', '.join(f'`{k}: {v:g}`' for k, v in fixed[mode].items())
                     + ' (the inner motion loop of the hybrid law).'
                     if fixed and mode in fixed else ''), '']
        if best is None:
            lines += ['No grid point qualifies.', '']
            continue
        chosen = gains_of(best, mode, grid)
        lines += ['Chosen: ' + ', '.join(f'`{k}: {v:g}`' for k, v in chosen.items())
                  + f' - RMS e_p {1e3 * best["rms_e_p"]:.2f} mm, RMS e_f '
                  f'{best["rms_e_f"]:.2f} N, score {score(best):.2f}, chatter '
                  f'{best["chatter"]:.3f} ({len(ties)} points tie).', '',
                  '| ' + ' | '.join(grid) + ' | RMS e_p [mm] | RMS e_f [N] | score | chatter |',
                  '| ' + ' | '.join('---' for _ in grid) + ' | --- | --- | --- | --- |']
        shown = ok[:5] + [r for r in sorted(ties, key=lambda r: r['chatter'])[:3]
                          if r not in ok[:5]]
        for r in shown:
            lines.append('| ' + ' | '.join(f'{r[k]:g}' for k in grid)
                         + f' | {1e3 * r["rms_e_p"]:.2f} | {r["rms_e_f"]:.2f} | '
                         f'{score(r):.2f} | {r["chatter"]:.3f} |')
        lines.append('')
    return '\n'.join(lines).rstrip() + '\n'


def frozen_gains(path: str | Path, modes: Sequence[str] = tuple(GRIDS)) -> dict:
    """Read the chosen gains back from a tuning report (``Chosen: `name: value`, ...``)."""
    import re
    text = Path(path).read_text()
    out = {}
    for mode in modes:
        section = text.split(f'### {mode}', 1)[1].split('###', 1)[0]
        chosen = re.search(r'^Chosen: (.*)$', section, re.M)
        if chosen:
            for name, value in re.findall(r'`(\w+): ([-\d.e+]+)`', chosen.group(1)):
                out[name] = float(value)
    return out
