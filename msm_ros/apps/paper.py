# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""``msm_paper``: the paper's six numerical examples (Figs 1–12), as figures and a table.

Materassi & Morrison §3: I = (10, 5, 1), 2kC' = ±0.1, three L(0) each. Each case runs continuous
(eq. MPdotL in the 3-stage Gauss–Legendre method, the reference) and through the DDS graph in
lockstep (``msm_graph``, with or without the energy-conserving hold); ``--cases design`` adds
the designed Casimirs of :data:`DESIGN_CASES` (:mod:`msm_ros.law.casimir`). The table and what
it shows: docs/physics.md (§1 and §7).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from msm_ros.law.casimir import (
    Casimir,
    PolynomialCasimir,
    TanhCasimir,
    casimir_parameters,
    selected_sets,
)
from msm_ros.law.convergence import alignment_angles, casimir_deficit, fit_decay, settling_time
from msm_ros.law.metriplectic import MetriplecticLaw
from msm_ros.law.stability import polhode_decay_rate
from msm_ros.physics.integrators import GaussLegendre
from msm_ros.physics.rigid_body import InertiaTensor, axis_label
from msm_ros.typing import Array

__all__ = ['Case', 'CASES', 'DESIGN_CASES', 'PAPER_INERTIA', 'run_continuous', 'case_metrics',
           'graph_params', 'run_graph', 'main']


PAPER_INERTIA = (10.0, 5.0, 1.0)
_INITIAL = ((1.0, 0.1, 0.1), (0.1, 1.0, 0.1), (0.1, 0.1, 1.0))


@dataclass(frozen=True)
class Case:
    """One numerical example.

    Figure numbers, gain 2kC' (s) and L(0) (N·m·s); a non-constant ``casimir`` replaces the constant
    gain (:data:`DESIGN_CASES`).
    """

    figures: tuple[int, int]
    gain: float
    initial: tuple[float, float, float]
    casimir: Casimir | None = None

    @property
    def name(self) -> str:
        """The case's file stem: figure, law and L(0)."""
        sign = '+' if self.gain > 0 else '-'
        law = f'gain{sign}' if self.casimir is None else f'casimir_{self.casimir.form}'
        return f'fig{self.figures[0]:02d}_{law}_L0_' + '_'.join(f'{v:g}' for v in self.initial)

    def law(self, inertia: InertiaTensor) -> MetriplecticLaw:
        """The controller's law for the true ``inertia``."""
        return MetriplecticLaw(inertia, self.gain, casimir=self.casimir)


CASES = tuple(Case((2 * i + 1, 2 * i + 2), gain, initial)
              for i, (gain, initial) in enumerate((g, start) for g in (0.1, -0.1)
                                                  for start in _INITIAL))


#: A designed Casimir per form: 2kC' falls through zero at L_ref = 0.6 N·m·s, inside the
#: reachable [0.335, 1.058] N·m·s of L(0) = (1, .1, .1) (H = 0.056 J); figures 13–16.
DESIGN_CASES = (Case((13, 14), 1.0, _INITIAL[0], TanhCasimir(1.0, 0.6, 0.1)),
                Case((15, 16), 0.0, _INITIAL[0], PolynomialCasimir((8.0 * 0.36, -8.0))))


def run_continuous(initial: Array, law: MetriplecticLaw, duration: float, *,
                   step: float = 0.1, method: GaussLegendre = GaussLegendre(3)
                   ) -> tuple[Array, Array]:
    """Sample times (s) and L (N·m·s) of eq. MPdotL from L(0) = ``initial``, one per ``step``."""
    field = law.field
    count = int(round(duration / step))
    momenta = np.empty((count + 1, 3))
    momenta[0] = initial
    for k in range(count):
        momenta[k + 1] = method.step(field, momenta[k], step).y
    return step * np.arange(count + 1), momenta


def case_metrics(times: Array, momenta: Array, law: MetriplecticLaw) -> dict:
    """The table row of one run: final state, alignment times, decay rates, H drift."""
    inertia, target = law.inertia, law.target
    energies = inertia.hamiltonian(momenta)
    if target is None:
        return _polhode_metrics(times, momenta, law)
    target_norm = law.target_momentum_norm(energies[0])
    angles = np.degrees(alignment_angles(momenta, inertia, target.index))
    norm = float(np.linalg.norm(momenta[-1]))
    fit = fit_decay(times, casimir_deficit(momenta, inertia, target.index))
    return {
        'final_L': momenta[-1].tolist(),
        'norm_L': norm,
        'target_norm': target_norm,
        'norm_relative_error': norm / target_norm - 1.0,
        'target_axis': target.name,
        'target_role': target.role,
        'target_moment': target.moment,
        'final_alignment_deg': float(angles[-1]),
        'time_to_1deg': settling_time(times, angles, 1.0),
        'time_to_0.1deg': settling_time(times, angles, 0.1),
        'fitted_rate': None if fit is None else fit.rate,
        'predicted_rate': law.decay_rate(target_norm),
        'max_relative_energy_drift': float(np.max(np.abs(energies / energies[0] - 1.0))),
    }


def _polhode(law: MetriplecticLaw, energy: float) -> float:
    """|L| of the attracting polhode of ``law``'s Casimir at energy H (J), N·m·s."""
    chosen = [s for s in selected_sets(law.form, energy, law.inertia.principal_moments)
              if s.kind == 'polhode' and s.stability == 'attracting']
    if len(chosen) != 1:
        raise ValueError(f'the {law.form.form} Casimir selects {len(chosen)} attracting '
                         f'polhodes at H = {energy} J; a design case needs one')
    return chosen[0].momentum_norm


def _polhode_metrics(times: Array, momenta: Array, law: MetriplecticLaw) -> dict:
    """:func:`case_metrics` of a Casimir that selects a polhode (module docstring)."""
    inertia = law.inertia
    energies = inertia.hamiltonian(momenta)
    target_norm = _polhode(law, float(energies[0]))
    norm_sq = np.einsum('ij,ij->i', momenta, momenta)
    fit = fit_decay(times, norm_sq / target_norm ** 2 - 1.0)
    norm = float(np.sqrt(norm_sq[-1]))
    return {
        'final_L': momenta[-1].tolist(), 'norm_L': norm, 'target_norm': target_norm,
        'norm_relative_error': norm / target_norm - 1.0,
        'target_axis': None, 'target_role': None, 'target_moment': None,
        'final_alignment_deg': None, 'time_to_1deg': None, 'time_to_0.1deg': None,
        'fitted_rate': None if fit is None else fit.rate,
        'predicted_rate': polhode_decay_rate(law, momenta[-1]),
        'max_relative_energy_drift': float(np.max(np.abs(energies / energies[0] - 1.0))),
    }


def graph_params(case: Case, duration: float, control_period: float, dt: float,
                 energy_conserving_hold: bool = False, model: str = 'reduced') -> str:
    """A params file (YAML text) for ``msm_graph`` running ``case``."""
    casimir = ''.join(f'    {name}: {json.dumps(value)}\n' for name, value in
                      casimir_parameters(case.law(InertiaTensor.from_values(PAPER_INERTIA))
                                         .form).items() if name != 'gain')
    return f"""/**:
  ros__parameters:
    inertia: {list(PAPER_INERTIA)}
/simulator:
  ros__parameters:
    initial_angular_momentum: {list(case.initial)}
    mode: lockstep
    lockstep_timeout: 30.0
    model: {model}
    dt: {dt}
    control_period: {control_period}
    duration: {duration}
/msm_controller:
  ros__parameters:
    gain: {case.gain}
    energy_conserving_hold: {str(energy_conserving_hold).lower()}
    hold_period: {control_period}
    hold_step: {dt}
{casimir}"""


def run_graph(params: str, workdir: Path, name: str, timeout: float = 3600.0) -> dict:
    """Run ``msm_graph --params-file … --summary-json …`` and return its JSON summary."""
    params_file, summary_file = workdir / f'{name}.yaml', workdir / f'{name}.json'
    params_file.write_text(params)
    executable = Path(sys.executable).parent / 'msm_graph'
    command = [str(executable) if executable.exists() else 'msm_graph',
               '--params-file', str(params_file), '--summary-json', str(summary_file)]
    result = subprocess.run(command, capture_output=True, text=True, timeout=timeout,
                            env=os.environ.copy())
    if result.returncode != 0 or not summary_file.exists():
        raise RuntimeError(f'{" ".join(command)} failed ({result.returncode}):\n'
                           f'{result.stdout[-2000:]}\n{result.stderr[-2000:]}')
    return json.loads(summary_file.read_text())


def _plot(case: Case, times: Array, momenta: Array, inertia: InertiaTensor,
          output: Path) -> list[str]:
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    law = f"2kC' = {case.gain:+g}" if case.casimir is None else f'{case.casimir}'
    title = f'{law}, L(0) = {case.initial}'

    names = [f'figure{case.figures[0]:02d}.png', f'figure{case.figures[1]:02d}.png']
    fig, ax = plt.subplots(figsize=(6, 4))
    for i in range(3):  # the paper's σ is diagonal: body axis i is a principal axis
        axis = inertia.principal_axis(int(np.argmax(np.abs(inertia.principal_axes[i]))))
        ax.plot(times, momenta[:, i], label=f'L{"xyz"[i]}, along {axis.label}')
    ax.set(xlabel='t [s]', ylabel='L [N·m·s]', title=title)
    ax.legend()
    fig.tight_layout()
    fig.savefig(output / names[0], dpi=120)
    plt.close(fig)
    fig = plt.figure(figsize=(5, 5))
    ax = fig.add_subplot(projection='3d')
    ax.plot(*momenta.T, lw=0.8)
    ax.scatter(*momenta[0], color='green', label='L(0)')
    ax.scatter(*momenta[-1], color='red', label='L(end)')
    ax.set(xlabel='Lx', ylabel='Ly', zlabel='Lz', title='phase portrait, ' + title)
    ax.legend()
    fig.tight_layout()
    fig.savefig(output / names[1], dpi=120)
    plt.close(fig)
    return names


def _fmt(value: float | None, spec: str) -> str:
    return '—' if value is None else format(value, spec)


def _table(rows: list[dict]) -> str:
    lines = [('| fig | 2kC\' | L(0) | way | final L | \\|L\\| / √(2H₀I) − 1 | target | '
              't(1°) s | t(0.1°) s | fitted r 1/s | predicted r 1/s | H drift |'),
             '|' + '---|' * 12]
    for row in rows:
        for way in ('continuous', 'graph', 'graph_energy_conserving'):
            m = row.get(way)
            if m is None:
                continue
            lines.append(
                f"| {row['figures']} | {row.get('casimir') or format(row['gain'], '+g')} | "
                f"{tuple(row['initial'])} | {way} | "
                '(' + ', '.join(f'{v:.6f}' for v in m['final_L']) + ') | '
                f"{m['norm_relative_error']:+.2e} | "
                f"{_target(m)} | "
                f"{_fmt(m.get('time_to_1deg'), '.1f')} | {_fmt(m.get('time_to_0.1deg'), '.1f')} | "
                f"{_fmt(m.get('fitted_rate'), '.5f')} | {_fmt(m.get('predicted_rate'), '.5f')} | "
                f"{m['max_relative_energy_drift']:.1e} |")
    return '\n'.join(lines) + '\n'


def _target(m: dict) -> str:
    if m['target_axis'] is None:
        return f"polhode \\|L\\| = {m['target_norm']:g} N·m·s"
    return axis_label(m['target_axis'], m['target_role'], m['target_moment'])


def _graph_metrics(summary: dict, law: MetriplecticLaw) -> dict:
    """Table row from ``msm_graph``'s JSON summary; |L| against √(2H₀·I_target) as above."""
    target = law.target_momentum_norm(summary['initial_energy'])
    if target is None:
        target = _polhode(law, summary['initial_energy'])
    return {
        'final_L': summary['angular_momentum'],
        'norm_L': summary['momentum_norm'],
        'target_norm': target,
        'norm_relative_error': summary['momentum_norm'] / target - 1.0,
        'target_axis': summary['target_axis'],
        'target_role': summary['target_role'],
        'target_moment': summary['target_moment'],
        'final_alignment_deg': summary['alignment_deg'],
        'max_relative_energy_drift': abs(summary['relative_energy_drift']),
        'missed_replies': summary.get('missed_replies'),
    }


def main(argv: list[str] | None = None) -> int:
    """Run ``msm_paper``; returns the exit status."""
    parser = argparse.ArgumentParser(prog='msm_paper', description=__doc__.split('\n')[0])
    parser.add_argument('--output-dir', type=Path, required=True)
    parser.add_argument('--duration', type=float, default=1500.0, help='sim time per case, s')
    parser.add_argument('--step', type=float, default=0.1,
                        help='continuous run: Gauss–Legendre step and sample period, s')
    parser.add_argument('--graph', choices=('none', 'plain', 'both'), default='both',
                        help='DDS graph runs: none, plain hold, or plain and energy-conserving')
    parser.add_argument('--control-period', type=float, default=0.1)
    parser.add_argument('--dt', type=float, default=0.1)
    parser.add_argument('--cases', choices=('paper', 'design', 'all'), default='paper',
                        help="the paper's six cases, the designed Casimirs (DESIGN_CASES: "
                        'a chosen polhode), or both')
    options = parser.parse_args(argv)
    output = options.output_dir
    output.mkdir(parents=True, exist_ok=True)
    inertia = InertiaTensor.from_values(PAPER_INERTIA)
    rows = []
    with tempfile.TemporaryDirectory() as scratch:
        cases = {'paper': CASES, 'design': DESIGN_CASES, 'all': CASES + DESIGN_CASES}
        for case in cases[options.cases]:
            law = case.law(inertia)
            times, momenta = run_continuous(np.array(case.initial), law, options.duration,
                                            step=options.step)
            row = {'figures': f'{case.figures[0]}–{case.figures[1]}', 'gain': case.gain,
                   'initial': case.initial,
                   'casimir': None if case.casimir is None else repr(case.casimir),
                   'continuous': case_metrics(times, momenta, law),
                   'figure_files': _plot(case, times, momenta, inertia, output)}
            holds = {'none': (), 'plain': (False,), 'both': (False, True)}[options.graph]
            for conserving in holds:
                summary = run_graph(graph_params(case, options.duration, options.control_period,
                                                 options.dt, conserving),
                                    Path(scratch), case.name)
                row['graph_energy_conserving' if conserving else 'graph'] = \
                    _graph_metrics(summary, law)
            rows.append(row)
            print(f'{case.name}: done', flush=True)
    (output / 'table.json').write_text(json.dumps(rows, indent=2))
    (output / 'table.md').write_text(_table(rows))
    print(_table(rows))
    return 0


if __name__ == '__main__':
    sys.exit(main())
