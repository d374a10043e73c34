# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""``msm_analyze BAG``: summary JSON, time-series CSV and the paper's plots of a recording.

σ and the gain come from ``--inertia``/``--gain`` or a ROS params file; ``--replay`` checks the
controller's own pipeline against the recorded torques bit for bit
(:mod:`msm_ros.analysis.replay`); ``IN --recover OUT`` rewrites a damaged MCAP file
(:mod:`msm_ros.bag.recover`). Exit status: 0 done (also for a damaged file or a replay with
mismatches, which the summary names), 2 bad input. Usage and outputs:
docs/recording-analysis.md.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import yaml

from msm_ros.analysis.metrics import (
    REALTIME_GAP_SAMPLES,
    TimeSeries,
    analyze,
    command_gaps,
    time_series,
    utilisation,
)
from msm_ros.analysis.replay import controller_parameter_names, recorded_parameters, replay
from msm_ros.bag.cdr import IMU_TYPE, MAGNETIC_FIELD_TYPE, VECTOR3_STAMPED_TYPE
from msm_ros.bag.errors import BagError, MissingTopicError
from msm_ros.config import default_params_file
from msm_ros.controller.parameters import check_controller, controller_casimir, controller_specs
from msm_ros.errors import MsmError
from msm_ros.law.metriplectic import MetriplecticLaw
from msm_ros.physics.rigid_body import InertiaTensor, axis_label
from msm_ros.servo.spec import parse_parameters
from msm_ros.units import NS_PER_S

__all__ = ['main', 'parameters_from_file', 'controller_parameters_from_file']


def _sections(path: Path) -> list[tuple[str, dict]]:
    """(node name, ros__parameters) of a ROS params file.

    The controller's section first, then the wildcard ``/**``, then any other node's.
    """
    try:
        document = yaml.safe_load(path.read_text()) or {}
    except (OSError, yaml.YAMLError) as err:
        raise BagError(f'cannot read params file {path}: {err}') from err
    sections = sorted(document.items(), key=lambda item: (
        item[0].strip('/') != 'msm_controller', item[0] != '/**'))
    return [(name, (section or {}).get('ros__parameters', {})) for name, section in sections]


def _first(sections: list[tuple[str, dict]], names: list[str]) -> dict:
    found: dict = {}
    for _, params in sections:
        for name in names:
            if name in params and name not in found:
                found[name] = params[name]
    return found


def parameters_from_file(path: Path) -> dict:
    """``inertia`` and ``gain`` from a ROS params file.

    The controller's section first, then the wildcard ``/**`` and any other node's section.
    """
    return _first(_sections(path), ['inertia', 'gain'])


def controller_parameters_from_file(path: Path) -> dict:
    """The controller's parameters in a ROS params file: its section, then ``/**``."""
    sections = [(name, params) for name, params in _sections(path)
                if name.strip('/') == 'msm_controller' or name == '/**']
    return _first(sections, controller_parameter_names())


def _assignment(text: str) -> tuple[str, object]:
    name, sep, value = text.partition('=')
    if not sep or not name:
        raise argparse.ArgumentTypeError(f'expected NAME=VALUE, got {text!r}')
    return name, yaml.safe_load(value)


class _ProgressBar:
    """A one-line bar on stderr, shown only for work that takes a while (a big bag, a movie).

    ``unit`` is (what, divisor, name): reading bag bytes in MiB by default.
    """

    def __init__(self, enabled: bool | None, threshold: int = 32 << 20,
                 unit: tuple[str, int, str] = ('reading bag', 2 ** 20, ' MiB')) -> None:
        self._enabled, self._threshold, self._unit = enabled, threshold, unit

    def __call__(self, done: int, total: int) -> None:
        if self._enabled is False or (self._enabled is None and total < self._threshold):
            return
        filled = int(30 * done / max(total, 1))
        what, divisor, name = self._unit
        sys.stderr.write(f'\r{what} [{"#" * filled}{"." * (30 - filled)}] '
                         f'{done / divisor:.1f}/{total / divisor:.1f}{name}')
        if done >= total:
            sys.stderr.write('\n')
        sys.stderr.flush()


def _parse(argv: list[str]) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog='msm_analyze', description=__doc__.split('\n')[0])
    parser.add_argument('bag', type=Path, help='.mcap or .db3 file or bag directory')
    parser.add_argument('--output', '-o', type=Path, default=None,
                        help='folder for summary.json, timeseries.csv and plots '
                        '(default: <bag>_analysis next to the bag)')
    parser.add_argument('--params-file', type=Path, default=None,
                        help='ROS params file with inertia and gain (default: installed '
                        'config/msm.yaml)')
    parser.add_argument('--inertia', type=float, nargs='+', default=None,
                        help='σ, kg·m²: 3 principal moments or 9 entries')
    parser.add_argument('--gain', type=float, default=None, help="the paper's 2kC', s")
    parser.add_argument('--imu-topic', default='/imu')
    parser.add_argument('--wrench-topic', default='/wrench')
    parser.add_argument('--dipole-topic', default='/magnetorquer/dipole',
                        help='magnetorquer runs: the dipole (plotted with --field-topic)')
    parser.add_argument('--field-topic', default='/imu/mag')
    parser.add_argument('--bdot-gain', type=float, default=1e7,
                        help='magnetorquer runs: B-dot gain k, A·m²·s/T, of the comparison '
                        'run (m = −k dB/dt from the same start, simulator defaults); 0 = none')
    parser.add_argument('--joints-topic', default='/joint_commands',
                        help='allocator runs: the commands per joint (sensor_msgs/JointState)')
    parser.add_argument('--wheels-topic', default='/joint_states',
                        help='reaction-wheel runs: speeds and applied torques per wheel '
                        '(sensor_msgs/JointState; wheels.png)')
    parser.add_argument('--actuator-limits', type=float, nargs='+', default=None,
                        help='bounds on |command| for the utilisation (default: '
                        'actuator_limits of the params file, if any)')
    parser.add_argument('--mode', choices=('lockstep', 'realtime'), default=None,
                        help="the simulator's mode, for the command gaps: realtime counts "
                        f'only runs of {REALTIME_GAP_SAMPLES} or more samples without a '
                        "wrench (default: the params file's mode, else lockstep)")
    parser.add_argument('--tolerance-deg', type=float, default=1.0,
                        help='alignment below which the target axis counts as reached')
    parser.add_argument('--replay', action='store_true',
                        help='compare the torque law on the recorded IMU with the recorded '
                        'torque bit for bit, matched by stamp, through the controller\'s '
                        'pipeline with its parameters (params file < bag < flags)')
    parser.add_argument('--param', type=_assignment, action='append', default=[],
                        metavar='NAME=VALUE', help='a controller parameter for --replay '
                        '(YAML value), over the params file and the bag')
    parser.add_argument('--no-plots', action='store_true')
    parser.add_argument('--no-animation', action='store_true',
                        help='skip the animation of the body (animation.gif, or .mp4 with '
                        'ffmpeg) and its still scene.png; the plots stay')
    parser.add_argument('--animation-frames', type=int, default=None,
                        help='frames of the animation, evenly over the run (default: '
                        'msm_ros.analysis.animation.FRAMES, 60 frames of 320 px at 15/s)')
    parser.add_argument('--no-csv', action='store_true',
                        help='skip timeseries.csv (about 250 bytes and 10 µs per sample)')
    parser.add_argument('--recover', type=Path, default=None, metavar='OUT',
                        help='instead of analysing: rewrite the MCAP file BAG (truncated or '
                        'damaged) into OUT, indexed, with every complete message')
    progress = parser.add_mutually_exclusive_group()
    progress.add_argument('--progress', dest='progress', action='store_true', default=None)
    progress.add_argument('--no-progress', dest='progress', action='store_false')
    return parser.parse_args(argv)


def run(options: argparse.Namespace) -> dict:
    """Analyse ``options.bag``; returns the summary that was written."""
    params_file = options.params_file or default_params_file()
    params = parameters_from_file(params_file)
    inertia = InertiaTensor.from_values(options.inertia or params.get('inertia', []))
    gain = options.gain if options.gain is not None else params.get('gain')
    if gain is None:
        raise BagError('no gain: give --gain or a params file that sets it')
    gain = float(gain)
    started = time.monotonic()
    bag, imu, wrench = _read(options)
    law = _law(inertia, gain, params_file, bag.paths, dict(options.param))
    series = time_series(imu, wrench, inertia, casimir=law.form)
    result = analyze(series, law, tolerance_deg=options.tolerance_deg)
    summary = {'bag': [str(p) for p in bag.paths], 'complete': not bag.damage,
               'damage': bag.damage, 'inertia': inertia.matrix.tolist(), 'gain': gain,
               'casimir': repr(law.form),
               **result.as_dict(),
               'command_gaps': None if wrench is None else command_gaps(
                   imu.stamp_ns, wrench.stamp_ns,
                   min_samples=_gap_samples(options.mode, params_file)).as_dict()}
    if options.replay:
        summary['replay'] = _replay(options, bag, imu, wrench, params_file)
    motors, limits, magnetorquer = _actuators(bag, options, params_file, summary)
    wheels = wheel_figures(bag, options, summary)
    bdot = None
    if magnetorquer is not None and options.bdot_gain > 0.0 and series.time.size > 1:
        bdot = _bdot(series, options.bdot_gain, summary['magnetorquer'])
    folder = options.output or options.bag.with_name(options.bag.stem + '_analysis')
    outputs = _write(folder, summary, series, options)
    if not options.no_plots:
        outputs += _plot(folder, series, law, motors, limits, magnetorquer, bdot, wheels)
        if not options.no_animation:
            outputs += _animate(folder, series, imu, law, options)
    summary['outputs'] = [str(p) for p in outputs]
    summary['seconds'] = time.monotonic() - started
    return summary


def _read(options: argparse.Namespace):
    """The bag of ``options`` with its IMU and wrench series (None: an IMU-only bag)."""
    from msm_ros.bag.reader import read_bag
    bag = read_bag(options.bag, topics=[options.imu_topic, options.wrench_topic,
                                        options.dipole_topic, options.field_topic,
                                        options.joints_topic, options.wheels_topic],
                   progress=_ProgressBar(options.progress))
    for damage in bag.damage:
        print(f'msm_analyze: warning: {damage}; analysing what was read', file=sys.stderr)
    imu = bag.imu(options.imu_topic, option='--imu-topic')
    try:
        wrench = bag.wrench(options.wrench_topic, option='--wrench-topic')
    except MissingTopicError:
        if options.replay:
            raise
        wrench = None  # an IMU-only bag: no torque, no power
    return bag, imu, wrench


def _replay(options: argparse.Namespace, bag, imu, wrench, params_file: Path) -> dict:
    """The controller replayed over the bag's samples against its recorded replies."""
    flags = {**({'inertia': options.inertia} if options.inertia else {}),
             **({'gain': options.gain} if options.gain is not None else {}),
             **dict(options.param)}
    field = _optional(lambda: bag.vectors(options.field_topic, MAGNETIC_FIELD_TYPE,
                                          option='--field-topic'))
    return replay(
        imu, wrench, parameters=controller_parameters_from_file(params_file),
        records=recorded_parameters(bag.paths), overrides=flags,
        imu_log_time_ns=bag.topic(options.imu_topic, IMU_TYPE).log_time_ns,
        magnetic_field=field, field_log_time_ns=None if field is None else bag.topic(
            options.field_topic, MAGNETIC_FIELD_TYPE).log_time_ns,
        dipole=_optional(lambda: bag.vectors(options.dipole_topic, VECTOR3_STAMPED_TYPE,
                                             option='--dipole-topic'))).as_dict()


def _bdot(series: TimeSeries, gain: float, summary: dict) -> tuple[np.ndarray, np.ndarray]:
    """B-dot from the run's start (:func:`bdot_run`); its figures go into ``summary``."""
    bdot = bdot_run(series.inertia, series.angular_momentum[0].tolist(),
                    period=float(np.median(np.diff(series.time))),
                    duration=float(series.time[-1]), gain=gain)
    summary['bdot'] = {
        'gain': gain, 'final_relative_energy_change': float(bdot[1][-1]),
        'msm_final_relative_energy_change': float(series.relative_energy_drift[-1])}
    return bdot


def _write(folder: Path, summary: dict, series: TimeSeries,
           options: argparse.Namespace) -> list[Path]:
    """summary.json and, unless ``--no-csv``, timeseries.csv into ``folder``."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / 'summary.json').write_text(json.dumps(summary, indent=2))
    outputs = [folder / 'summary.json']
    if not options.no_csv:
        columns = series.columns()
        np.savetxt(folder / 'timeseries.csv', np.column_stack(list(columns.values())),
                   delimiter=',', header=','.join(columns), comments='', fmt='%.17g')
        outputs.append(folder / 'timeseries.csv')
    return outputs


def _plot(folder: Path, series: TimeSeries, law: MetriplecticLaw, motors, limits,
          magnetorquer, bdot, wheels) -> list[Path]:
    """The paper's plots and, for the runs in the bag, the actuators' and B-dot's."""
    from msm_ros.analysis.plots import (
        plot_all,
        plot_bdot_comparison,
        plot_magnetorquer,
        plot_motors,
        plot_wheels,
    )
    from msm_ros.analysis.polhode import plot_polhodes
    outputs = [*plot_all(series, folder, law.target),
               plot_polhodes(series, folder / 'polhodes.png')]
    if motors is not None:
        outputs.append(plot_motors(series.start_stamp, motors, folder / 'motors.png', limits))
    if wheels is not None:
        outputs.append(plot_wheels(series.start_stamp, wheels, folder / 'wheels.png'))
    if magnetorquer is not None:
        outputs.append(plot_magnetorquer(series.start_stamp, *magnetorquer,
                                         folder / 'magnetorquer.png'))
    if bdot is not None:
        outputs.append(plot_bdot_comparison(series, *bdot, folder / 'bdot.png'))
    return outputs


def _animate(folder: Path, series: TimeSeries, imu, law: MetriplecticLaw,
             options: argparse.Namespace) -> list[Path]:
    """The body with its arrows over the run (GIF or MP4) and its last scene (PNG)."""
    from msm_ros.analysis.animation import (
        FRAMES,
        Recording,
        animate,
        animation_suffix,
        render_still,
    )
    recording = Recording(series.time, imu.orientation[_samples(imu.stamp_ns)],
                          series.angular_momentum, series.torque, series.inertia, law.target)
    movie = animate(recording, folder / f'animation{animation_suffix()}',
                    frames=options.animation_frames or FRAMES, progress=_ProgressBar(
                        options.progress, threshold=30, unit=('rendering animation', 1, '')))
    return [movie, render_still(recording, folder / 'scene.png')]


def _law(inertia: InertiaTensor, gain: float, params_file: Path, paths: Sequence[Path],
         flags: Mapping[str, object]) -> MetriplecticLaw:
    """The controller's law.

    σ and the gain as given, its Casimir form (``casimir*``) from the params file, overridden by the
    run's first parameter record in the bag (its start-up values), overridden by ``--param``.
    """
    raw = dict(controller_parameters_from_file(params_file))
    records = recorded_parameters(paths)
    if records:
        raw.update(records[0].values)
    known = set(controller_parameter_names())
    raw = {k: v for k, v in {**raw, **flags, 'gain': gain}.items() if k in known}
    raw.pop('inertia', None)  # σ as given; the Casimir check only needs its size
    values = parse_parameters(controller_specs(), {**raw, 'inertia': inertia.matrix.ravel()
                                                   .tolist()}, check=check_controller)
    return MetriplecticLaw(inertia, gain, casimir=controller_casimir(values))


def _gap_samples(mode: str | None, params_file: Path) -> int:
    """The shortest run of samples without a wrench that is a command gap.

    By the simulator's ``mode`` (``--mode``, else the params file's, else lockstep).
    """
    mode = mode or _first(_sections(params_file), ['mode']).get('mode', 'lockstep')
    return REALTIME_GAP_SAMPLES if mode == 'realtime' else 1


def _samples(stamp_ns: np.ndarray) -> np.ndarray:
    """The index of each stamp's first message: a re-send (same stamp) is one sample."""
    return np.unique(stamp_ns, return_index=True)[1]


def _actuators(bag, options: argparse.Namespace, params_file: Path, summary: dict):
    """The allocator's commands and the magnetorquer's dipole and field of the bag.

    The allocator's commands (with the actuator limits, if known) and the magnetorquer's dipole and
    field, each None when the bag has no such run; their figures go into ``summary``.
    """
    motors = _optional(lambda: bag.joints(options.joints_topic, option='--joints-topic'))
    limits = options.actuator_limits or _first(_sections(params_file),
                                               ['actuator_limits']).get('actuator_limits')
    if motors is not None:
        peak = None if limits is None else utilisation(motors, limits)
        first = _samples(motors.stamp_ns)
        summary['motors'] = {
            'joints': list(motors.names), 'samples': first.size,
            'peak_command': np.max(np.abs(motors.effort), axis=0, initial=0.0).tolist(),
            'actuator_limits': limits,
            'peak_utilisation': None if peak is None else float(np.max(peak, initial=0.0)),
            'saturated_samples': None if peak is None
            else int(np.count_nonzero(peak[first] >= 1.0 - 1e-9))}
    magnetorquer = _optional(lambda: (
        bag.vectors(options.dipole_topic, VECTOR3_STAMPED_TYPE, option='--dipole-topic'),
        bag.vectors(options.field_topic, MAGNETIC_FIELD_TYPE, option='--field-topic')))
    if magnetorquer is not None:
        dipole, field = magnetorquer
        norms = np.linalg.norm(field.vector, axis=1)
        summary['magnetorquer'] = {
            'dipole_samples': _samples(dipole.stamp_ns).size,
            'peak_dipole_component': float(np.max(np.abs(dipole.vector), initial=0.0)),
            'field_norm_range_T': [float(norms.min()), float(norms.max())] if norms.size
            else None}
    return motors, limits, magnetorquer


def wheel_figures(bag, options: argparse.Namespace, summary: dict):
    """The wheels' ``joint_states`` (None when the bag has none with speeds).

    Their peaks go into ``summary['wheels']``: |Ω| (rad/s), |u| (N·m), |uΩ| (W) per wheel.
    """
    states = _optional(lambda: bag.joints(options.wheels_topic, option='--wheels-topic'))
    if states is None or not np.all(np.isfinite(states.velocity)):
        return None
    power = np.abs(states.velocity * states.effort)
    summary['wheels'] = {
        'joints': list(states.names), 'samples': _samples(states.stamp_ns).size,
        'peak_speed': np.max(np.abs(states.velocity), axis=0, initial=0.0).tolist(),
        'peak_torque': np.max(np.abs(states.effort), axis=0, initial=0.0).tolist(),
        'peak_power': np.max(power, axis=0, initial=0.0).tolist()}
    return states


def bdot_run(inertia: InertiaTensor, momentum: Sequence[float], *, period: float,
             duration: float, gain: float) -> tuple[np.ndarray, np.ndarray]:
    """Time (s) and H/H₀ − 1 of B-dot detumbling from L(0) = ``momentum``.

    B-dot is m = −k dB/dt (:class:`~msm_ros.servo.magnetorquer.BDot`); ``momentum`` in N·m·s,
    body frame, attitude identity at t = 0, in the simulator's default field. For comparison
    with a magnetorquer MSM run: B-dot dissipates H, the MSM keeps it.
    """
    from msm_ros.servo.magnetorquer import BDot
    from msm_ros.servo.spec import parse_parameters
    from msm_ros.simulator.core import SimulatorCore
    from msm_ros.simulator.parameters import simulator_specs
    body = SimulatorCore(parse_parameters(simulator_specs(), {
        'inertia': inertia.matrix.ravel().tolist(), 'initial_angular_momentum': list(momentum),
        'actuation': 'magnetorquer', 'control_period': period, 'dt': period,
        'duration': duration}), lockstep=True)
    law = BDot(gain)
    energy = [float(inertia.hamiltonian(body.plant.momentum))]
    while not body.done:
        field = body.measure_field() or (0.0, 0.0, 0.0)
        command = law.command(field, body.sim_ns / NS_PER_S)
        torque, _ = body.take_dipole('body', command.dipole.tolist())
        body.step(torque or (0.0, 0.0, 0.0))
        energy.append(float(inertia.hamiltonian(body.plant.momentum)))
    values = np.array(energy)
    return np.arange(values.size) * period, values / values[0] - 1.0


def _optional(read):
    """``read()``, or None when the bag does not have the topic (a mode not run)."""
    try:
        return read()
    except MissingTopicError:
        return None


def _report(summary: dict) -> str:
    """The summary as msm_analyze prints it."""
    lines = (_report_run(summary) + _report_replay(summary) + _report_actuators(summary)
             + ['wrote ' + ', '.join(summary['outputs'])])
    return '\n'.join(lines)


def _report_run(summary: dict) -> list[str]:
    """The run: samples, final L, alignment, Casimir, free energy, drift, command gaps."""
    lines = [f"{summary['samples']} IMU samples over {summary['final_time']:.3f} s from "
             f"stamp {summary['start_stamp']:.3f} s" + ('' if summary['complete'] else
                                                 ' (damaged file: partial)'),
             'final L = [{:.9f}, {:.9f}, {:.9f}] N·m·s'.format(
                 *summary['final_angular_momentum'])]
    if summary['target_axis'] is not None:
        def fmt(value, unit=' s', missing='never'):
            return missing if value is None else f'{value:.4g}{unit}'
        target = axis_label(summary['target_axis'], summary['target_role'],
                            summary['target_moment'])
        lines += [
            (f"target {target}: alignment {summary['alignment_deg']:.4g} deg, "
             f"{'reached' if summary['target_reached'] else 'NOT reached'} "
             f"(tolerance {summary['tolerance_deg']:g} deg)"),
            (f"within 1 deg from {fmt(summary['convergence_time_1deg'])}, "
             f"within 0.1 deg from {fmt(summary['convergence_time_0p1deg'])}"),
            (f"gap decay rate {fmt(summary['measured_gap_decay_rate'], ' 1/s', 'n/a')} "
             f"measured vs {fmt(summary['predicted_gap_decay_rate'], ' 1/s', 'n/a')} "
             'linear prediction')]
    if summary['selected_momentum_norm'] is not None:
        lines.append(f"{summary['casimir_form']} Casimir: attracting polhode |L| = "
                     f"{summary['selected_momentum_norm']:.9g} N·m·s, final |L| off by "
                     f"{summary['selected_momentum_error']:.3e} (relative)")
    lines.append(f"free energy F = H + ζC: {summary['initial_free_energy']:.6g} → "
                 f"{summary['final_free_energy']:.6g} J (largest rise "
                 f"{summary['free_energy_rise']:.3e} J)")
    lines.append(f"energy drift {summary['energy_drift_rate']:+.3e} J/s "
                 f"({summary['relative_energy_drift_rate']:+.3e} /s relative)")
    gaps = summary['command_gaps']
    if gaps is not None:
        lines.append(f"command gaps: {gaps['count']} ({gaps['samples']} samples stepped "
                     f"without a wrench), total {gaps['total_s']:.4g} s, longest "
                     f"{gaps['longest_s']:.4g} s" + ''.join(
                         f"; {start:.4g}–{end:.4g} s" for start, end in gaps['intervals'][:3])
                     + ('; …' if gaps['count'] > 3 else '')
                     + (f"; the recording lost IMU samples in {gaps['holes']} place(s), a gap "
                        'ends at each' if gaps['holes'] else ''))
    return lines


def _report_replay(summary: dict) -> list[str]:
    """The replay's figures, if it ran."""
    lines: list[str] = []
    if 'replay' in summary:
        r = summary['replay']
        lines.append(f"replay: {r['matched']} samples, {r['mismatches']} mismatches, |Δτ| max "
                     f"{r['max_abs_difference']:.3e} N·m, RMS {r['rms_difference']:.3e} N·m "
                     f"({r['parameter_records']} parameter records in the bag)")
        if r['first_mismatch'] is not None:
            m = r['first_mismatch']
            lines.append(f"replay: first mismatch at stamp {m['stamp_ns']} ns: recorded "
                         f"{m['recorded']} N·m, replayed {m['replayed']} N·m")
        if r['dipole'] is not None:
            d = r['dipole']
            lines.append(f"replay: {d['matched']} dipoles ({r['field_samples']} field samples "
                         f"fed), {d['mismatches']} mismatches, |Δm| max "
                         f"{d['max_abs_difference']:.3e} A·m²")
    return lines


def _report_actuators(summary: dict) -> list[str]:
    """The allocator's and the magnetorquer's figures, for the runs in the bag."""
    lines: list[str] = []
    if 'motors' in summary:
        m = summary['motors']
        saturated = ('' if m['saturated_samples'] is None else
                     f", peak utilisation {m['peak_utilisation']:.4g}, "
                     f"{m['saturated_samples']} saturated")
        lines.append(f"motors: {m['samples']} commands to {', '.join(m['joints'])}{saturated}")
    if 'magnetorquer' in summary:
        m = summary['magnetorquer']
        lines.append(f"magnetorquer: {m['dipole_samples']} dipoles, peak component "
                     f"{m['peak_dipole_component']:.4g} A·m²")
        if 'bdot' in m:
            b = m['bdot']
            lines.append(f"B-dot from the same start (k = {b['gain']:g}): H changed by "
                         f"{100 * b['final_relative_energy_change']:+.3g} %, the MSM's by "
                         f"{100 * b['msm_final_relative_energy_change']:+.3g} %")
    return lines


def main(argv: list[str] | None = None) -> int:
    """Run ``msm_analyze``; returns the exit status."""
    options = _parse(sys.argv[1:] if argv is None else argv)
    try:
        if options.recover is not None:
            from msm_ros.bag.recover import recover
            print(recover(options.bag, options.recover).report())
            return 0
        summary = run(options)
    except (MsmError, ValueError, OSError) as err:
        print(f'msm_analyze: error: {err}', file=sys.stderr)
        return 2
    print(_report(summary))
    return 0


if __name__ == '__main__':
    sys.exit(main())
