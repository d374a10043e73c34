# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""``make bench``: every benchmark as a subprocess, medians of repeated runs, one table.

Each figure is computed inside one run against a baseline measured in the same run (the
machine is shared and noisy), like for like: a lockstep loop against the raw ping-pong of
the same process layout, the controller's CPU against the raw rclpy echo spun the same
way. The table shows the median over the repeats and the spread (min–max); it is printed
and written into docs/performance.md between ``<!-- bench:begin -->`` and
``<!-- bench:end -->`` (the rest of that page is prose). Nothing here is a test: targets
are reported ("met": yes / no), not asserted.

    python benchmarks/run_all.py [--repeats 3] [--quick] [--only pingpong latency] [--no-page]
                                 [--save results.json] [--load results.json]

Before each benchmark a line gives its place and the time left (``[4/18] latency: … ETA 12
min``), from the seconds per run saved with the results (``durations``) or :data:`EXPECTED_S`.
``--quick`` runs each benchmark that has a target row once, with its :data:`QUICK` arguments.
``--only`` alone prints a partial table and leaves the page as it is; with ``--load`` the
benchmarks named by ``--only`` run again and replace their rows in the saved results, the
rest of the table stays as saved, and the caption says which rows come from which run.
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path

HERE = Path(__file__).resolve().parent
#: The page that holds the current table, between the two markers (the rest is prose).
PAGE = HERE.parent / 'docs' / 'performance.md'
BEGIN, END = '<!-- bench:begin -->', '<!-- bench:end -->'
#: The results ``make bench`` saves; their ``durations`` give the next run's ETA.
SAVED = HERE / 'results.json'

Extract = Callable[[dict], float | None]


def run(script: str, *args: str) -> dict | None:
    """Run ``script`` and return its last JSON result line (``RESULT {...}`` or ``{...}``)."""
    proc = subprocess.run([sys.executable, str(HERE / script), *args], capture_output=True,
                          text=True, timeout=900, cwd=HERE)
    for line in reversed(proc.stdout.splitlines()):
        text = line.removeprefix('RESULT ').strip()
        if text.startswith('{'):
            try:
                return json.loads(text)
            except json.JSONDecodeError:
                continue
    print(f'  {script}: no result (exit {proc.returncode}): {proc.stderr.strip()[-300:]}',
          flush=True)
    return None


def row(metric: str, key: str, unit: str, value: Extract, baseline: Extract | None = None,
        ratio: Extract | None = None, target: str = '',
        meets: Callable[[float], bool] | None = None, *,
        why: Callable[[list[dict]], str] | None = None,
        absent: Callable[[dict], str | None] | None = None) -> dict:
    """One line of the table; ``why`` explains, from the same runs, a target not met;
    ``absent`` says why a result has no figure for the row (a peer not installed)."""
    return {'metric': metric, 'key': key, 'unit': unit, 'value': value, 'baseline': baseline,
            'ratio': ratio, 'target': target, 'meets': meets, 'why': why, 'absent': absent}


def _median(runs: list[dict], extract: Extract) -> float | None:
    return _stat([_safe(extract, r) for r in runs])[0]


def _why_lockstep(loop: str, raw: str, wire_raw: str) -> Callable[[list[dict]], str]:
    """Where a lockstep loop's time goes beyond its raw ping-pong, from the CPU per exchange
    (both sides, which the load does not skew) of the same runs. The nodes run on bytes
    (msm_ros.nodes.wire), so what the loop costs above the ping-pong on bytes is the nodes'
    own work; what the raw ping-pong costs above that one is its message objects."""
    def why(runs: list[dict]) -> str:
        step, trip, wire_trip = (
            _median(runs, _field(k, f)) for k, f in (
                (loop, 'cpu_us_per_step'), (raw, 'cpu_us_per_trip'),
                (wire_raw, 'cpu_us_per_trip')))
        if None in (step, trip):
            return 'not measured'
        text = (f'each step costs {_fmt(step)} µs of CPU (both sides) against {_fmt(trip)} µs '
                f'per raw round trip, {_fmt(step - trip)} µs more')
        if wire_trip is not None:
            text += (f'. The nodes exchange bytes (msm_ros.nodes.wire), and the ping-pong on '
                     f'bytes costs {_fmt(wire_trip)} µs: the nodes\' own work per step (plant '
                     f'step, sample guard, torque law, codec, lockstep bookkeeping) ≈ '
                     f'{_fmt(step - wire_trip)} µs, against the ≈ {_fmt(trip - wire_trip)} µs '
                     'that the raw ping-pong spends on its Imu / WrenchStamped objects')
        return text
    return why


def _why_cpu(rate: float) -> Callable[[list[dict]], str]:
    def why(runs: list[dict]) -> str:
        ctl, raw = _median(runs, _percent(rate, 'controller')), _median(runs, _percent(rate, 'raw'))
        wire = _median(runs, _percent(rate, 'wire_echo'))
        if None in (ctl, raw):
            return 'not measured'
        text = (f'the controller costs {_fmt(ctl - raw)} % of a core more than the raw echo '
                f'spun the same way, {_fmt(1e4 * (ctl - raw) / rate)} µs per sample')
        if wire is not None:
            text += (f'; an echo on bytes costs {_fmt(wire)} %, so the controller\'s own work '
                     f'(decode, sample guard, watchdog, torque law, encode, diagnostics '
                     f'window) is ≈ {_fmt(1e4 * (ctl - wire) / rate)} µs per sample')
        return text
    return why


def _latency(rate: float, target: str, field: str) -> Extract:
    def get(result: dict) -> float | None:
        for r in result['rows']:
            if r['rate_hz'] == rate and r['target'] == target:
                return r[field]
        return None
    return get


def _gl(stages: str) -> Extract:
    return lambda r: (r['gauss_legendre'].get(stages) or {}).get('evaluations')


def _best_ratio(result: dict) -> float | None:
    ratios = [v for v in result['evaluation_ratio'].values() if v is not None]
    return min(ratios) if ratios else None


_LENGTHS = {10_000: '10⁴', 100_000: '10⁵', 1_000_000: '10⁶'}
_TOPICS = (1, 4, 16)


def _scaled(result: dict, figure: str, key: str, at: int, field: str) -> float | None:
    """``field`` of the ``figure`` entry (of scaling.py) whose ``key`` is ``at``."""
    for entry in result[figure]:
        if entry[key] == at:
            return entry[field]
    return None


def _scaled_at(figure: str, key: str, at: int, field: str) -> Extract:
    return lambda r: _scaled(r, figure, key, at, field)


def _rate(variant: str) -> Extract:
    """Round trips/s or steps/s of a pingpong.py variant."""
    def get(result: dict) -> float | None:
        figures = result[variant]
        return figures.get('steps_per_s', figures.get('round_trips_per_s'))
    return get


def _field(key: str, field: str) -> Extract:
    return lambda r: r[key][field]


def _percent(rate: float, target: str) -> Extract:
    return lambda r: 100 * _latency(rate, target, 'cpu_core_fraction')(r)


def _figure(name: str) -> Extract:
    return lambda r: r[name]


_NINE_TENTHS = '≥ 0.9 × raw ping-pong, {}'

def _why_campaign(runs: list[dict]) -> str:
    """A wall rate below target against the CPU rate of the same runs: the machine's load."""
    wall, cpu = (_median(runs, lambda r, k=k: r[k]) for k in (
        'batch_body_steps_per_s', 'batch_body_steps_per_cpu_s'))
    if wall is None or cpu is None:
        return 'not measured'
    load = (f'the same runs give {_fmt(cpu)} body-steps per CPU second: the runner had '
            f'{wall / cpu:.0%} of a core (the load of the shared machine)')
    if cpu >= 1e6:
        return load
    return (load + '; below 10⁶ per CPU second too: the fixed-point iterations of the '
            'plant step are the cost (docs/physics.md, batch core)')


def _peer(engine: str, figure: str) -> Extract:
    """``figure`` of ``engine`` in a peers.py result."""
    return lambda r: r['engines'][engine][figure]


def _peer_ratio(engine: str, baseline: str, figure: str) -> Extract:
    return lambda r: _peer(engine, figure)(r) / _peer(baseline, figure)(r)


def _peer_rows(engine: str, label: str) -> list[dict]:
    """The MSM loop on a peer (peers.py): its rate and accuracy against msm_ros run_case's."""
    def absent(result: dict) -> str | None:
        reason: str | None = result['engines'][engine].get('absent')
        return reason
    return [row(f'the MSM loop on {label}: body-steps/s (baseline: msm_ros run_case)', 'peers',
                'steps/s', _peer(engine, 'body_steps_per_s'), _peer('scalar', 'body_steps_per_s'),
                _peer_ratio(engine, 'scalar', 'body_steps_per_s'), absent=absent),
            *[row(f'  {label}: {what} (baseline: run_case\'s)', 'peers', unit,
                  _peer(engine, figure), _peer('scalar', figure), absent=absent)
              for what, unit, figure in (
                  ('final ‖L‖ error against DOP853, same held torque', 'N·m·s', 'L_error'),
                  ('free-body H drift over the run', 'J', 'free_H_drift'))]]


_PEERS = (('mujoco_0.1', 'MuJoCo RK4, dt 0.1 s'), ('mujoco_0.01', 'MuJoCo RK4, dt 0.01 s'),
          ('basilisk', 'Basilisk RK4, dt 0.1 s'))

ROWS = [
    # like for like: each loop against the raw ping-pong of its own process layout, same run
    row('lockstep steps/s, msm_simulator + msm_controller (2 proc)', 'pingpong', 'steps/s',
        _rate('lockstep_two_process'), _rate('raw_two_process'), _figure('ratio_two_process'),
        _NINE_TENTHS.format('2 proc'), lambda x: x >= 0.9,
        why=_why_lockstep('lockstep_two_process', 'raw_two_process', 'wire_two_process')),
    row('lockstep steps/s, msm_graph (1 proc)', 'pingpong', 'steps/s',
        _rate('lockstep_graph'), _rate('raw_one_process'), _figure('ratio_graph'),
        _NINE_TENTHS.format('1 proc'), lambda x: x >= 0.9,
        why=_why_lockstep('lockstep_graph', 'raw_one_process', 'wire_one_process')),
    row('  msm_graph against the raw ping-pong across 2 proc (not like for like)', 'pingpong',
        'steps/s', _rate('lockstep_graph'), _rate('raw_two_process'),
        _figure('ratio_graph_vs_raw_two_process')),
    row('  CPU per step, both sides, msm_simulator + msm_controller (baseline: raw, 2 proc)',
        'pingpong', 'µs', _field('lockstep_two_process', 'cpu_us_per_step'),
        _field('raw_two_process', 'cpu_us_per_trip')),
    row('  CPU per step, msm_graph (baseline: raw, 1 proc)', 'pingpong', 'µs',
        _field('lockstep_graph', 'cpu_us_per_step'),
        _field('raw_one_process', 'cpu_us_per_trip')),
    # the ping-pong on bytes (msm_ros.nodes.wire, as the nodes exchange), same runs: a
    # stricter, informative baseline, not the targets'
    row('raw ping-pong on bytes (raw=True, serialized publish), 2 proc (baseline: raw '
        'ping-pong)', 'pingpong', 'trips/s', _rate('wire_two_process'), _rate('raw_two_process'),
        _figure('wire_ratio_pingpong_two_process')),
    row('raw ping-pong on bytes, 1 proc (baseline: raw ping-pong)', 'pingpong', 'trips/s',
        _rate('wire_one_process'), _rate('raw_one_process'),
        _figure('wire_ratio_pingpong_one_process')),
    row('  lockstep, 2 proc, against the ping-pong on bytes (stricter)', 'pingpong', 'steps/s',
        _rate('lockstep_two_process'), _rate('wire_two_process'),
        _figure('ratio_two_process_vs_wire')),
    row('  lockstep, msm_graph, against the ping-pong on bytes (stricter)', 'pingpong',
        'steps/s', _rate('lockstep_graph'), _rate('wire_one_process'),
        _figure('ratio_graph_vs_wire')),
    row('  CPU per exchange, ping-pong on bytes, 2 proc (baseline: raw ping-pong)', 'pingpong',
        'µs', _field('wire_two_process', 'cpu_us_per_trip'),
        _field('raw_two_process', 'cpu_us_per_trip')),
    row('  CPU per exchange, ping-pong on bytes, 1 proc (baseline: raw ping-pong)', 'pingpong',
        'µs', _field('wire_one_process', 'cpu_us_per_trip'),
        _field('raw_one_process', 'cpu_us_per_trip')),
    *[row(f'  wire codec: {what} (baseline: rclpy {baseline})', 'wire_codec', 'µs',
          _field(name, 'wire_us'), _field(name, 'rclpy_us'), _field(name, 'ratio'))
      for name, what, baseline in (
          ('decode_imu', 'decode an Imu', 'deserialize_message'),
          ('encode_wrench', 'encode a WrenchStamped', 'serialize_message'),
          ('lockstep_step', 'the 4 conversions of a lockstep step', 'the same 4 ways'))],
    row('raw ping-pong round trips/s, SingleThreadedExecutor (2 proc)', 'pingpong_single',
        'trips/s', _rate('raw_two_process')),
    row('lockstep steps/s, msm_graph, SingleThreadedExecutor (baseline: raw, 1 proc)',
        'pingpong_single', 'steps/s', _rate('lockstep_graph'), _rate('raw_one_process'),
        _figure('ratio_graph')),
    row('controller IMU→wrench latency p99 at 1 kHz', 'latency', 'ms',
        _latency(1000.0, 'controller', 'p99_ms'), _latency(1000.0, 'raw', 'p99_ms'),
        _figure('controller_1000hz_p99_ratio'), '≤ 1.2 × raw echo p99', lambda x: x <= 1.2),
    row('controller latency p50 at 1 kHz', 'latency', 'ms',
        _latency(1000.0, 'controller', 'p50_ms'), _latency(1000.0, 'raw', 'p50_ms')),
    *[row(f'controller CPU at {rate:g} Hz IMU (baseline: raw rclpy echo)', 'latency',
          '% core', _percent(rate, 'controller'), _percent(rate, 'raw'),
          _figure(f'controller_{rate:g}hz_cpu_ratio'),
          '≤ 1.1 × raw echo' if rate == 1000.0 else '',
          (lambda x: x <= 1.1) if rate == 1000.0 else None, why=_why_cpu(rate))
      for rate in (200.0, 1000.0, 2000.0)],
    row('  echo on bytes, CPU at 1000 Hz (baseline: raw rclpy echo)', 'latency', '% core',
        _percent(1000.0, 'wire_echo'), _percent(1000.0, 'raw'),
        _figure('wire_echo_1000hz_cpu_ratio')),
    row('  controller CPU at 1000 Hz against the echo on bytes (stricter)', 'latency',
        '% core', _percent(1000.0, 'controller'), _percent(1000.0, 'wire_echo'),
        lambda r: _percent(1000.0, 'controller')(r) / _percent(1000.0, 'wire_echo')(r)),
    *[row(f'controller latency p99 at {rate:g} Hz', 'latency', 'ms',
          _latency(rate, 'controller', 'p99_ms'), _latency(rate, 'raw', 'p99_ms'),
          _figure(f'controller_{rate:g}hz_p99_ratio')) for rate in (200.0, 2000.0)],
    row('allocation per wrench, 4 wheels: the allocator node\'s core (baseline: the bare '
        'Allocator.allocate)', 'actuation', 'µs', _figure('allocation_us'),
        _figure('allocate_us')),
    row('lockstep steps/s, msm_graph --allocator (baseline: msm_graph, same run)', 'actuation',
        'steps/s', _figure('allocator_steps_per_s'), _figure('lockstep_steps_per_s'),
        _figure('allocator_ratio')),
    row('allocation per wrench, 4 reaction wheels (actuator_type wheels; baseline: the '
        'torque allocator\'s core)', 'actuation', 'µs', _figure('wheel_allocation_us'),
        _figure('allocation_us')),
    row('lockstep steps/s, msm_graph --wheels (baseline: msm_graph, same run)', 'actuation',
        'steps/s', _figure('wheels_steps_per_s'), _figure('lockstep_steps_per_s'),
        _figure('wheels_ratio')),
    row('publisher max rate, Imu (one reliable subscriber)', 'publisher_rate', 'msg/s',
        lambda r: r['published_per_s']),
    row('  received by the subscriber', 'publisher_rate', 'msg/s',
        lambda r: r['received_per_s']),
    row('msm_logger sustained Imu rate, 30 s (baseline: publisher max of the same run)',
        'logger_throughput', 'msg/s', lambda r: r['rate_msgs_per_s'],
        lambda r: r['publisher_max_rate'], lambda r: r['ratio_to_publisher_max'],
        '≥ 0.8 × publisher max', lambda x: x >= 0.8),
    row('  the same rate against the absolute target', 'logger_throughput', 'msg/s',
        lambda r: r['rate_msgs_per_s'], None, None, '≥ 20,000', lambda x: x >= 20_000),
    row('  messages lost at that rate', 'logger_throughput', 'msgs', lambda r: r['lost'],
        None, None, '0', lambda x: x == 0),
    row('decode 10⁶ Imu, vectorized (baseline: mcap_ros2 per message)', 'decode_speed',
        'msg/s', lambda r: r['vectorized_msgs_per_s'], lambda r: r['mcap_ros2_msgs_per_s'],
        lambda r: r['mcap_ros2_msgs_per_s'] / r['vectorized_msgs_per_s'],
        '≤ 0.1 (time ratio)', lambda x: x <= 0.1),
    row('RHS evaluations for 1e-10, best Gauss–Legendre ÷ DOP853', 'integrator', 'ratio',
        _best_ratio, None, None, '≤ 1', lambda x: x <= 1.0),
    row('  GL2 (the simulator default) evaluations for 1e-10', 'integrator', 'evals', _gl('2'),
        lambda r: r['dop853']['evaluations'], lambda r: r['evaluation_ratio']['2']),
    row('  GL6 evaluations for 1e-10', 'integrator', 'evals', _gl('6'),
        lambda r: r['dop853']['evaluations'], lambda r: r['evaluation_ratio']['6']),
    row('|H − H0| after 10⁶ free-body plant steps (GL2, dt 0.1 s)', 'integrator', 'J',
        lambda r: r['energy_audit']['free_energy_error_J'], None, None, '≤ 1e-12',
        lambda x: x <= 1e-12),
    row('|H − H0 − W_servo| after 10⁶ closed-loop plant steps', 'integrator', 'J',
        lambda r: r['energy_audit']['audit_residual_J'], None, None, '≤ 1e-12',
        lambda x: x <= 1e-12),
    row('  closed-loop plant step (advance + torque law)', 'integrator', 'µs',
        lambda r: r['energy_audit']['us_per_step']),
    row('campaign: body-steps/s, batch of 10⁴ (run_batch; wall time)', 'campaign',
        'steps/s', lambda r: r['batch_body_steps_per_s'], None, None, '≥ 10⁶',
        lambda x: x >= 1e6, why=_why_campaign),
    row('  the same per CPU second of the runner (load of the shared machine excluded)',
        'campaign', 'steps/s', lambda r: r['batch_body_steps_per_cpu_s'],
        lambda r: r['scalar_body_steps_per_cpu_s'], lambda r: r['speedup'],
        '≥ 30 × the scalar plant path', lambda x: x >= 30.0),
    row('  peak RSS growth per body of the batch', 'campaign', 'B',
        lambda r: r['memory_bytes_per_body']),
    # the same loop on the simulators users would pick instead (peers.py, extra "peers")
    row('the MSM loop, msm_ros run_batch of 10⁴ bodies: body-steps/s (baseline: run_case, '
        'one body)', 'peers', 'steps/s', _peer('batch', 'body_steps_per_s'),
        _peer('scalar', 'body_steps_per_s'), _peer_ratio('batch', 'scalar', 'body_steps_per_s')),
    *[spec for engine, label in _PEERS for spec in _peer_rows(engine, label)],
    row('  MuJoCo dt 0.01 s, torque rotated once per period: final ‖L‖ error (baseline: '
        'rotated every step)', 'peers', 'N·m·s', _peer('mujoco_0.01_world', 'L_error'),
        _peer('mujoco_0.01', 'L_error'), _peer_ratio('mujoco_0.01_world', 'mujoco_0.01', 'L_error'),
        absent=lambda r: r['engines']['mujoco_0.01_world'].get('absent')),
    row('campaign on a Dask LocalCluster of 2 (baseline: the local pool of 2)', 'campaign_dask',
        's', lambda r: r['dask_local_s'], lambda r: r['pool_s'], lambda r: r['dask_over_pool']),
    row('  results of inline, pool and Dask identical', 'campaign_dask', '',
        lambda r: float(r['identical_results']), None, None, 'bit for bit',
        lambda x: x == 1.0),
    row('field per sample, SGP4 + IGRF-14 orbit table (baseline: the circular dipole)',
        'space_field', 'µs', lambda r: r['table_us'], lambda r: r['dipole_us'], None,
        '≤ 100 µs (a tenth of a 1 kHz period)', lambda x: x <= 100.0),
    row('  one direct IGRF evaluation (ppigrf), what the table saves', 'space_field', 'µs',
        lambda r: r['direct_igrf_us']),
    row('  orbit-table block refill, every 6000 s of sim time', 'space_field', 's',
        lambda r: r['block_refill_s']),
    row('  table accuracy: max ‖B_table − B_direct‖ over 5000 s', 'space_field', 'nT',
        lambda r: r['field_error_nt'], None, None, '≤ 1 nT', lambda x: x <= 1.0),
    row("paper's 6 cases through msm_graph --no-record, end to end", 'paper_cases', 's',
        lambda r: r['total_s'], None, None, '< 60 s', lambda x: x < 60.0),
    row("paper's 6 cases through msm_graph, recorded to MCAP (default)", 'paper_cases_recorded',
        's', lambda r: r['total_s'], None, None, '< 60 s', lambda x: x < 60.0),
    *[row(f'read + decode + analyse a bag of {name} Imu (msm_analyze\'s path)', 'scaling',
          's', _scaled_at('bag_length', 'messages', count, 'total_s'))
      for count, name in _LENGTHS.items()],
    *[row(f'  peak RSS reading {name} Imu', 'scaling', 'MiB',
          _scaled_at('bag_length', 'messages', count, 'peak_rss_mib'))
      for count, name in _LENGTHS.items()],
    row('wrench flood at 10 kHz on a lockstep simulator: its peak RSS (baseline: no flood)',
        'load', 'MiB', lambda r: r['flood']['peak_rss_mib'],
        lambda r: r['flood']['quiet_peak_rss_mib'], lambda r: r['flood']['rss_ratio'],
        '≤ 1.5 × no flood', lambda x: x <= 1.5),
    row('  flood wrenches sent / counted stale by the simulator', 'load', 'msgs',
        lambda r: r['flood']['stale_replies'], lambda r: r['flood']['flood_sent'],
        lambda r: r['flood']['stale_replies'] / r['flood']['flood_sent']),
    row('  replies missed under the flood (each a zero-torque step; 0 = bit-identical run)',
        'load', 'steps', lambda r: r['flood']['missed_replies'], None, None, '0',
        lambda x: x == 0),
    row('  wall time of the flooded run (baseline: no flood)', 'load', 's',
        lambda r: r['flood']['wall_s'], lambda r: r['flood']['quiet_wall_s'],
        lambda r: r['flood']['wall_ratio']),
    row('msm_logger offered 2 tight-loop Imu publishers: offered rate', 'load', 'msg/s',
        lambda r: r['overload']['offered_rate']),
    row('  recorded / sent', 'load', 'msgs', lambda r: r['overload']['recorded'],
        lambda r: r['overload']['sent'],
        lambda r: r['overload']['recorded'] / r['overload']['sent']),
    row('  sent − recorded − dropped reported (the drop report\'s error)', 'load', 'msgs',
        lambda r: r['overload']['sent'] - r['overload']['recorded']
        - r['overload']['dropped_reported'], None, None, '0', lambda x: x == 0),
    row('  damaged file parts', 'load', 'parts', lambda r: len(r['overload']['damage']),
        None, None, '0', lambda x: x == 0),
    row('realtime simulator at 1 kHz, sim/wall factor (baseline: one step per timer tick)',
        'realtime_clock', 'ratio', lambda r: r['deadline']['factor'],
        lambda r: r['timer_ticks']['factor'], None, '1 ± 1e-4',
        lambda x: abs(x - 1.0) <= 1e-4),
    row('  step interval p99 (baseline: one step per timer tick)', 'realtime_clock', 'ms',
        lambda r: r['deadline']['interval']['p99_ms'],
        lambda r: r['timer_ticks']['interval']['p99_ms']),
    row('  step interval max (baseline: one step per timer tick)', 'realtime_clock', 'ms',
        lambda r: r['deadline']['interval']['max_ms'],
        lambda r: r['timer_ticks']['interval']['max_ms']),
    row('  steps caught up late (overruns) / given up', 'realtime_clock', 'steps',
        lambda r: r['deadline']['overruns'], lambda r: r['deadline']['slipped_steps']),
    *[row(f'msm_logger, {n} Imu topic(s), 10,000 msgs/s in all: lost', 'scaling', 'msgs',
          _scaled_at('logged_topics', 'topics', n, 'lost'), None, None, '0',
          lambda x: x == 0) for n in _TOPICS],
    *[row(f'  logger CPU, {n} topic(s)', 'scaling', '% core',
          _scaled_at('logged_topics', 'topics', n, 'logger_cpu_percent')) for n in _TOPICS],
    row('lockstep steps/s, msm_graph --visualization (baseline: off, same run)',
        'visualization', 'steps/s', _figure('on_steps_per_s'), _figure('off_steps_per_s'),
        _figure('on_ratio'), '≥ 0.9 × off', lambda x: x >= 0.9),
    row('  with a scene every step, no wall cap (baseline: off, same run)', 'visualization',
        'steps/s', _figure('every_step_steps_per_s'), _figure('off_steps_per_s'),
        _figure('every_step_ratio')),
    row('  one scene: geometry and the pose and markers bytes', 'visualization', 'µs',
        _figure('scene_us')),
]

#: key → (script, arguments, repeats in the default run)
SUITE = {
    'pingpong': ('pingpong.py', ('--executor', 'events'), 2),
    'pingpong_single': ('pingpong.py', ('--executor', 'single', '--no-wire'), 1),
    'wire_codec': ('wire_codec.py', (), 1),
    'latency': ('latency.py', ('--seconds', '3'), 3),
    'publisher_rate': ('publisher_rate.py', (), 3),
    'integrator': ('integrator.py', (), 1),
    'paper_cases': ('paper_cases.py', (), 2),
    'paper_cases_recorded': ('paper_cases.py', ('--record',), 1),
    'logger_throughput': ('logger_throughput.py', (), 1),
    'decode_speed': ('decode_speed.py', (), 1),
    'scaling': ('scaling.py', (), 1),
    'actuation': ('actuation.py', (), 1),
    'campaign': ('campaign.py', (), 1),
    'space_field': ('space_field.py', (), 1),
    'campaign_dask': ('campaign_dask.py', (), 1),
    'load': ('load.py', (), 1),
    'realtime_clock': ('realtime_clock.py', ('--baseline',), 1),
    'visualization': ('visualization.py', (), 1),
    'peers': ('peers.py', (), 1),  # its table also goes into its own section of the page
}
#: key → the arguments of its --quick run (one run each; the rest run their defaults)
QUICK = {'pingpong': ('--executor', 'events', '--rounds', '1000', '--trials', '1'),
         'integrator': ('--steps', '100000'), 'latency': ('--seconds', '2', '--rates', '1000'),
         'logger_throughput': ('--duration', '5', '--probe', '1'),
         'decode_speed': ('--count', '200000'),
         'scaling': ('--max', '10000', '--duration', '3'),
         'actuation': ('--steps', '1000', '--trials', '2'),
         'campaign': ('--bodies', '2000', '--duration', '5'),
         'space_field': ('--samples', '2000'),
         'campaign_dask': ('--samples', '2', '--duration', '50', '--repeats', '1'),
         'load': ('--steps', '300', '--seconds', '2'),
         'realtime_clock': ('--seconds', '10', '--baseline'),
         'visualization': ('--steps', '1000', '--trials', '2')}
#: key → seconds of one run (default arguments, --quick), measured on the 2-CPU machine of
#: docs/performance.md: the ETA of a run with no saved ``durations``; others count DEFAULT_S
EXPECTED_S = {'pingpong': (26.0, 15.0), 'pingpong_single': (33.0, 33.0),
              'wire_codec': (6.0, 6.0), 'latency': (53.0, 19.0), 'publisher_rate': (5.0, 5.0),
              'integrator': (91.0, 12.0), 'paper_cases': (18.0, 10.0),
              'paper_cases_recorded': (16.0, 15.0), 'logger_throughput': (49.0, 16.0),
              'decode_speed': (22.0, 6.0), 'scaling': (64.0, 31.0), 'actuation': (45.0, 45.0),
              'campaign': (5.0, 1.0), 'space_field': (2.0, 1.0), 'campaign_dask': (88.0, 9.0),
              'load': (28.0, 30.0), 'realtime_clock': (267.0, 26.0), 'peers': (17.0, 17.0),
              'visualization': (40.0, 10.0)}
DEFAULT_S = 30.0

# the compiled kernels (benchmarks/kernels.py) against the pure-Python code they replaced, run
# in the same process layout in the same run; and the lockstep targets they were built for
SUITE['kernels'] = ('kernels.py', (), 1)
QUICK['kernels'] = ('--bodies', '2000', '--no-sweep', '--no-compile')


def _why_sweep_csv(runs: list[dict]) -> str:
    """The baseline's bits follow the CPU's BLAS kernel; the kernels' do not."""
    skylakex = _median(runs, lambda r: r['sweep_csv_skylakex']['largest_relative_difference'])
    text = ('the pure-Python baseline takes its rounding from the BLAS kernel numpy\'s '
            'OpenBLAS picks for this CPU, the compiled code does not (docs/physics.md, The '
            'same bits on every CPU)')
    if skylakex is not None:
        text += (f'; against the baseline on the SkylakeX kernel, where the references were '
                 f'pinned: {_fmt(skylakex)}')
    return text


def _kernel(figure: str, side: str, field: str) -> Extract:
    return lambda r: r[figure][side][field]


ROWS += [
    row('compiled kernels: run_batch of 10⁴ bodies (wall, median of 3; baseline: the '
        'pure-Python code, same run)', 'kernels', 'steps/s',
        _kernel('batch', 'kernels', 'batch_body_steps_per_s'),
        _kernel('batch', 'baseline', 'batch_body_steps_per_s'), None, '≥ 10⁷ on 2 cores',
        lambda x: x >= 1e7),
    row('  the same per CPU second', 'kernels', 'steps/s',
        _kernel('batch', 'kernels', 'batch_body_steps_per_cpu_s'),
        _kernel('batch', 'baseline', 'batch_body_steps_per_cpu_s')),
    row('  the first of the 3 runs alone (wall; it pays a full garbage collection)', 'kernels',
        'steps/s', _kernel('batch', 'kernels', 'batch_first_run_body_steps_per_s'),
        _kernel('batch', 'baseline', 'batch_first_run_body_steps_per_s')),
    row('compiled kernels: scalar plant step, RigidBodyPlant.advance (CPU; baseline: '
        'pure Python)', 'kernels', 'µs', _kernel('plant', 'kernels', 'plant_step_us'),
        _kernel('plant', 'baseline', 'plant_step_us'), None, '≤ 2 µs', lambda x: x <= 2.0),
    row('  with the float torque law (advance + torque_floats)', 'kernels', 'µs',
        _kernel('plant', 'kernels', 'closed_loop_step_us'),
        _kernel('plant', 'baseline', 'closed_loop_step_us')),
    row('compiled kernels: run_case, the nodes\' scalar core (per CPU second; baseline: pure '
        'Python)', 'kernels', 'periods/s', _kernel('run_case', 'kernels',
                                                   'run_case_periods_per_cpu_s'),
        _kernel('run_case', 'baseline', 'run_case_periods_per_cpu_s'), None, '≥ 2·10⁵',
        lambda x: x >= 2e5),
    row('compiled kernels: msm_sweep config/sweep_paper.yaml, 2 workers (baseline: pure '
        'Python, same run)', 'kernels', 's', lambda r: r['sweep_s']['kernels'],
        lambda r: r['sweep_s']['baseline'],
        lambda r: r['sweep_s']['kernels'] / r['sweep_s']['baseline']),
    row('  its runs.csv: largest relative difference to the baseline\'s', 'kernels', '',
        lambda r: r['sweep_csv']['largest_relative_difference'], None, None,
        'identical, or ≤ 1e-12', lambda x: x <= 1e-12, why=_why_sweep_csv),
    row('  the same, the baseline on OpenBLAS\'s SkylakeX kernel (its reference machine\'s)',
        'kernels', '', lambda r: r['sweep_csv_skylakex']['largest_relative_difference']),
    row('compiled kernels: import to the first plant and batch steps, cold compile '
        '(baseline: pure Python)', 'kernels', 's',
        lambda r: r['startup']['cold']['first_batch_s'],
        lambda r: r['startup']['baseline']['first_batch_s']),
    row('  the same with the compile cache warm', 'kernels', 's',
        lambda r: r['startup']['warm']['first_batch_s'],
        lambda r: r['startup']['baseline']['first_batch_s'],
        lambda r: r['startup']['warm']['first_batch_s']
        / r['startup']['baseline']['first_batch_s']),
    row('  to the first plant step (the nodes\' path), warm cache', 'kernels', 's',
        lambda r: r['startup']['warm']['first_plant_step_s'],
        lambda r: r['startup']['baseline']['first_plant_step_s'],
        lambda r: r['startup']['warm']['first_plant_step_s']
        / r['startup']['baseline']['first_plant_step_s']),
    row('  the ahead-of-time build of the nodes\' kernels (make kernels, once per install)',
        'kernels', 's', lambda r: r['aot_build_s']),
    row('  msm_graph for 0.1 s of sim time, start to exit, warm cache (baseline: pure Python)',
        'kernels', 's', lambda r: r['graph_wall_s']['kernels'],
        lambda r: r['graph_wall_s']['baseline'],
        lambda r: r['graph_wall_s']['kernels'] / r['graph_wall_s']['baseline'],
        '≤ 1 × the baseline', lambda x: x <= 1.0),
    row('  the same without the ahead-of-time kernels (MSM_AOT=0: numba at start-up)',
        'kernels', 's', lambda r: r['graph_wall_s']['jit_only'],
        lambda r: r['graph_wall_s']['baseline'],
        lambda r: r['graph_wall_s']['jit_only'] / r['graph_wall_s']['baseline']),
    row('lockstep, msm_graph, against the ping-pong on bytes: the kernels\' target',
        'pingpong', 'steps/s', _rate('lockstep_graph'), _rate('wire_one_process'),
        _figure('ratio_graph_vs_wire'), '≥ 0.6', lambda x: x >= 0.6),
    row('lockstep, 2 proc, against the ping-pong on bytes: the kernels\' target', 'pingpong',
        'steps/s', _rate('lockstep_two_process'), _rate('wire_two_process'),
        _figure('ratio_two_process_vs_wire'), '≥ 0.85', lambda x: x >= 0.85),
]


def _fmt(x: float | None) -> str:
    if x is None:
        return '—'
    if x != 0 and (abs(x) < 1e-2 or abs(x) >= 1e6):
        return f'{x:.1e}'
    return f'{x:.3g}' if abs(x) < 100 else f'{x:.0f}'


def _stat(values: list[float]) -> tuple[float | None, str]:
    values = [v for v in values if v is not None]
    if not values:
        return None, ''
    spread = f'{_fmt(min(values))}–{_fmt(max(values))}' if len(values) > 1 else ''
    return statistics.median(values), spread


def table(results: dict[str, list[dict]], caption: str) -> str:
    """The caption line and the Markdown table of every row whose benchmark ran; a target
    row whose figure is missing reads "no (not measured)"."""
    lines = [caption, '',
             '| figure | value | spread | baseline | ratio | target | met |',
             '|---|---|---|---|---|---|---|']
    notes, skipped = [], {}
    for spec in ROWS:
        runs = results.get(spec['key'], [])
        if spec['key'] not in results:
            continue
        value, spread = _stat([_safe(spec['value'], r) for r in runs])
        if value is None and spec['meets'] is None:  # e.g. the 10⁶ bag of a --quick run
            for reason in {_safe(spec['absent'], r) for r in runs} - {None}:
                skipped.setdefault(reason, []).append(spec['metric'].strip())
            continue
        baseline, _ = _stat([_safe(spec['baseline'], r) for r in runs])
        ratio, _ = _stat([_safe(spec['ratio'], r) for r in runs])
        judged = ratio if spec['ratio'] is not None else value
        met = '' if spec['meets'] is None else 'no (not measured)' if judged is None else (
            'yes' if spec['meets'](judged) else 'no')
        lines.append(f'| {spec["metric"]} ({spec["unit"]}) | {_fmt(value)} | {spread} | '
                     f'{_fmt(baseline)} | {_fmt(ratio)} | {spec["target"]} | {met} |')
        if met.startswith('no') and spec['why'] is not None:
            notes.append(f'- **{spec["metric"].strip()}: {met}** ({spec["target"]}): '
                         f'{spec["why"](runs)}.')
    if notes:
        lines += ['', 'Targets not met, and where the time goes (figures of the same runs):',
                  '', *notes]
    if skipped:
        lines += ['', 'Rows skipped:', '', *[f'- {len(metrics)} rows from "{metrics[0]}": '
                                            f'{reason}.' for reason, metrics in skipped.items()]]
    return '\n'.join(lines)


def write_section(path: Path, text: str, markers: tuple[str, str] = (BEGIN, END)) -> None:
    """Replace what stands between the ``markers`` of ``path`` with ``text``."""
    page, (first, last) = path.read_text(encoding='utf-8'), markers
    begin, end = page.find(first), page.find(last)
    if begin < 0 or end < begin:
        raise SystemExit(f'{path}: no {first} … {last} markers; the table was not written')
    path.write_text(f'{page[:begin + len(first)]}\n{text}\n{page[end:]}', encoding='utf-8')


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--repeats', type=int, default=None, help='override every repeat count')
    parser.add_argument('--quick', action='store_true', help='every benchmark with a target '
                        'row, once, with its QUICK arguments (about 3 minutes)')
    parser.add_argument('--only', nargs='+', choices=tuple(SUITE), default=None,
                        help='run these benchmarks only (without --load the page is then '
                        'not written)')
    parser.add_argument('--page', type=Path, default=PAGE,
                        help='page whose marked section gets the table (default: %(default)s)')
    parser.add_argument('--no-page', action='store_true', help='print the table only')
    parser.add_argument('--save', type=Path, help='also write the raw results to this JSON file')
    parser.add_argument('--load', type=Path, help='start from the results saved by --save '
                        '(runs nothing unless --only names what to run again)')
    args = parser.parse_args()
    saved = {} if args.load is None else json.loads(args.load.read_text())
    results: dict[str, list[dict]] = saved.get('results', {})
    durations = saved.get('durations') or _saved_durations(SAVED)
    steps = [] if args.load is not None and not args.only else plan(
        args.quick, args.only, args.repeats)
    ran = run_plan(steps, results, durations, quick=args.quick)
    options = (['--quick'] if args.quick else []) + (
        [f'--repeats {args.repeats}'] if args.repeats else [])
    command = f'`benchmarks/run_all.py {" ".join(options)}`' if options else '`make bench`'
    if args.only:
        command = f'`benchmarks/run_all.py {" ".join(["--only", *args.only, *options])}`'
    run_caption = (
        f'Measured on {time.strftime("%Y-%m-%d", time.gmtime())} with {command}: '
        f'{_cpus()} CPUs ({platform.processor() or platform.machine()}), '
        f'Python {platform.python_version()}, EventsExecutor unless marked; '
        'median (min–max) of the repeats.' + (
            ' --quick: one shorter run of each benchmark that has a target (their arguments: '
            'QUICK in run_all.py; e.g. 10⁵ plant steps, bags of 10⁴, latency at 1 kHz only).'
            if args.quick else ''))
    # which run measured each benchmark's rows (a file saved before sources: its caption)
    sources = saved.get('sources') or dict.fromkeys(saved.get('results', {}),
                                                   saved.get('caption', ''))
    sources.update(dict.fromkeys(ran, run_caption))
    caption = _caption(sources, first=run_caption if ran else None)
    text = table(results, caption)
    print(text, flush=True)
    if args.save is not None:
        args.save.write_text(json.dumps({'caption': caption, 'sources': sources,
                                         'results': results, 'durations': durations}))
    if (args.only and args.load is None) or args.no_page:
        return
    write_section(args.page, text)
    if 'peers' in ran and results['peers']:
        write_peers(args.page, results['peers'][-1])
    print(f'written to {args.page}', flush=True)


def write_peers(page: Path, result: dict) -> None:
    """peers.py's comparison table of ``result`` into its own section of ``page``, if any."""
    from peers import MARKERS, section  # msm_ros and the peers: only when there is a result
    if MARKERS[0] in page.read_text(encoding='utf-8'):
        write_section(page, section(result), MARKERS)


def plan(quick: bool, only: Sequence[str] | None = None,
         repeats: int | None = None) -> list[tuple[str, str, tuple[str, ...], int]]:
    """(key, script, arguments, runs) of each benchmark to run, in :data:`SUITE`'s order.

    ``quick``: of the benchmarks ``only`` names (default: those with a target row), one run
    each with its :data:`QUICK` arguments; ``repeats`` overrides every count.
    """
    targeted = {spec['key'] for spec in ROWS if spec['meets'] is not None}
    steps = []
    for key, (script, script_args, count) in SUITE.items():
        if (only and key not in only) or (quick and not only and key not in targeted):
            continue
        if quick:
            script_args, count = QUICK.get(key, script_args), 1
        steps.append((key, script, tuple(script_args), repeats or count))
    return steps


def run_plan(steps: list[tuple[str, str, tuple[str, ...], int]], results: dict[str, list[dict]],
             durations: dict[str, dict[str, float]], *, quick: bool) -> list[str]:
    """Run ``steps`` (:func:`plan`) into ``results``, printing each with the time left.

    The seconds of one run of each benchmark go into ``durations[mode]`` (mode ``quick`` or
    ``full``), from which the next run estimates its own. Returns the keys that ran.
    """
    mode = 'quick' if quick else 'full'
    measured = durations.setdefault(mode, {})
    expected = [expected_s(key, quick, durations) * count for key, _, _, count in steps]
    start, done, ran = time.monotonic(), 0.0, []
    for index, (key, script, script_args, count) in enumerate(steps):
        if not (HERE / script).exists():
            print(f'{script}: not present in this tree (comes with its issue); skipped',
                  flush=True)
            continue
        left = eta_s(sum(expected[index:]), done, time.monotonic() - start)
        print(progress(index + 1, len(steps), f'{key}: {script} {" ".join(script_args)} '
                       f'× {count}', left), flush=True)
        runs, seconds = [], []
        for _ in range(count):
            begun = time.monotonic()
            runs.append(run(script, *script_args))
            seconds.append(time.monotonic() - begun)
        results[key] = [r for r in runs if r]
        measured[key] = statistics.median(seconds)
        done += expected[index]
        ran.append(key)
    print(f'{len(ran)} benchmarks in {_duration(time.monotonic() - start)}', flush=True)
    return ran


def expected_s(key: str, quick: bool, durations: dict[str, dict[str, float]]) -> float:
    """Seconds one run of ``key`` is expected to take: as last measured (``durations``,
    saved with the results), else :data:`EXPECTED_S`, else :data:`DEFAULT_S`."""
    last = durations.get('quick' if quick else 'full', {}).get(key)
    if last is not None:
        return last
    full, short = EXPECTED_S.get(key, (DEFAULT_S, DEFAULT_S))
    return short if quick else full


def eta_s(expected_left: float, expected_done: float, elapsed: float) -> float:
    """Seconds left: the expected durations left, stretched as much as what ran so far
    overran its own (a loaded machine); never shortened, as most benchmarks run for a fixed
    wall time."""
    if expected_done <= 0.0 or elapsed <= 0.0:
        return expected_left
    return expected_left * max(1.0, elapsed / expected_done)


def progress(number: int, total: int, label: str, left_s: float) -> str:
    """The line printed before a benchmark: ``[3/17] pingpong: … ETA 6 min``."""
    return f'[{number}/{total}] {label} … ETA {_duration(left_s)}'


def _duration(seconds: float) -> str:
    return f'{seconds:.0f} s' if seconds < 90.0 else f'{seconds / 60.0:.0f} min'


def _saved_durations(path: Path) -> dict[str, dict[str, float]]:
    try:
        return dict(json.loads(path.read_text()).get('durations') or {})
    except (OSError, ValueError):
        return {}


def _caption(sources: dict[str, str], *, first: str | None) -> str:
    """The table's caption: for each run, ``first`` (this run's) first, the benchmarks whose
    rows it measured (unnamed when one run measured them all)."""
    groups: dict[str, list[str]] = {} if first is None else {first: []}
    for key, caption in sources.items():
        groups.setdefault(caption, []).append(key)
    groups = {caption: keys for caption, keys in groups.items() if keys}
    if len(groups) == 1:
        return next(iter(groups))
    return ' '.join(f'The rows of {", ".join(keys)}: {caption}'
                    for caption, keys in groups.items())


def _safe(extract: Extract | None, result: dict) -> float | None:
    if extract is None:
        return None
    try:
        return extract(result)
    except (KeyError, TypeError, ZeroDivisionError):
        return None


def _cpus() -> int:
    import os
    return os.cpu_count() or 0


if __name__ == '__main__':
    main()
