# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The compiled kernels against the pure-Python code they replaced, measured in one run.

Each figure runs in a child process on this tree and on a baseline tree (``git archive`` of
``--baseline``, the last commit before the kernels), alternately, so the load of the shared
machine hits both alike: the scalar plant step (µs of CPU per ``RigidBodyPlant.advance``, and
with the float torque law), ``run_case`` (periods per CPU second), ``run_batch`` on 10⁴ bodies
(body-steps per wall and per CPU second), msm_sweep of config/sweep_paper.yaml (wall s, CSV
compared), the start-up (import and first steps, cold compile and warm cache) and msm_graph's
wall time for a 0.1 s run. Figures only, nothing asserted (docs/performance.md).

    python benchmarks/kernels.py [--baseline cf33355] [--bodies 10000] [--no-sweep]
                                 [--no-compile]
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from harness import BIN, REPO, emit, isolate_dds

HERE = Path(__file__).resolve().parent


def plant_figures() -> dict:
    """µs of CPU per plant step (paper's body, dt = period = 0.1 s), alone and with the law."""
    import numpy as np

    from msm_ros.law.metriplectic import MetriplecticLaw
    from msm_ros.physics.plant import RigidBodyPlant
    from msm_ros.physics.rigid_body import InertiaTensor
    paper = InertiaTensor.from_values([10.0, 5.0, 1.0])
    law = MetriplecticLaw(paper, 0.1)
    plant = RigidBodyPlant(paper, np.array([1.0, 0.1, 0.1]), 0.1)
    torque = law.torque_floats(plant.angular_velocity.tolist())

    def best(step, count: int = 20_000) -> float:
        step()
        times = []
        for _ in range(5):
            start = time.process_time()
            for _ in range(count):
                step()
            times.append((time.process_time() - start) / count)
        return 1e6 * min(times)

    return {'plant_step_us': best(lambda: plant.advance(torque, 0.1)),
            'closed_loop_step_us': best(lambda: plant.advance(
                law.torque_floats(plant.angular_velocity.tolist()), 0.1))}


def run_case_figures() -> dict:
    """Periods per CPU second of ``run_case`` (the nodes' scalar core) on the default case."""
    from msm_ros.campaign.scalar import run_case
    from msm_ros.campaign.schema import Case
    run_case(Case(duration=1.0))
    start = time.process_time()
    steps = run_case(Case(duration=300.0))['steps']
    return {'run_case_periods_per_cpu_s': steps / (time.process_time() - start)}


def batch_figures(bodies: int, runs: int = 3) -> dict:
    """Body-steps per wall and CPU second of ``run_batch`` (benchmarks/campaign.py's cases).

    The median of ``runs`` runs, and the first alone (it pays a full garbage collection of
    the process's objects, ≈ 35 ms here, that the next ones do not).
    """
    from campaign import campaign
    from msm_ros.campaign.batch import run_batch
    run_batch(campaign(8, 1.0))
    cases = campaign(bodies, 20.0)
    work = bodies * round(20.0 / cases[0].control_period)
    walls, cpus = [], []
    for _ in range(runs):
        start, cpu = time.perf_counter(), time.process_time()
        run_batch(cases)
        walls.append(time.perf_counter() - start)
        cpus.append(time.process_time() - cpu)
    return {'batch_body_steps_per_s': work / statistics.median(walls),
            'batch_body_steps_per_cpu_s': work / statistics.median(cpus),
            'batch_first_run_body_steps_per_s': work / walls[0]}


def startup_figures() -> dict:
    """Wall s from importing msm_ros (numpy already in) to the first plant, law, batch steps."""
    start = time.perf_counter()
    import numpy as np

    from msm_ros.campaign.batch import run_batch
    from msm_ros.campaign.schema import Case
    from msm_ros.law.metriplectic import MetriplecticLaw
    from msm_ros.physics.plant import RigidBodyPlant
    from msm_ros.physics.rigid_body import InertiaTensor
    imported = time.perf_counter()
    paper = InertiaTensor.from_values([10.0, 5.0, 1.0])
    plant = RigidBodyPlant(paper, np.array([1.0, 0.1, 0.1]), 0.1)
    plant.advance(MetriplecticLaw(paper, 0.1).torque_floats((0.1, 0.02, 0.1)), 0.1)
    first = time.perf_counter()
    run_batch([Case(duration=0.2), Case(duration=0.2, gain=-0.1)])
    return {'import_s': imported - start, 'first_plant_step_s': first - start,
            'first_batch_s': time.perf_counter() - start}


CHILDREN = {'plant': plant_figures, 'run_case': run_case_figures, 'startup': startup_figures}


def child(tree: Path, what: str, *args: str, env: dict | None = None) -> dict:
    """Run ``what`` in a child on ``tree`` (its msm_ros first on the path); its JSON line."""
    paths = os.pathsep.join([str(tree), str(HERE)])
    done = subprocess.run([sys.executable, str(Path(__file__)), '--child', what, *args],
                          capture_output=True, text=True, timeout=1800, cwd=tempfile.gettempdir(),
                          env={**os.environ, **(env or {}), 'PYTHONPATH': paths})
    if done.returncode:
        raise RuntimeError(f'{what} on {tree}: {done.stderr[-600:]}')
    return json.loads(done.stdout.strip().splitlines()[-1])


def sweep(tree: Path, output: Path, env: dict | None = None) -> float:
    """Wall s of msm_sweep config/sweep_paper.yaml on ``tree`` (2 local workers)."""
    code = ('import sys; from msm_ros.apps.sweep import main; sys.exit(main(sys.argv[1:]))')
    start = time.perf_counter()
    subprocess.run([sys.executable, '-c', code, str(REPO / 'config' / 'sweep_paper.yaml'),
                    '--output', str(output), '--no-progress', '--no-plots', '--jobs', '2'],
                   check=True, capture_output=True, timeout=1800, cwd=tempfile.gettempdir(),
                   env={**os.environ, **(env or {}), 'PYTHONPATH': str(tree)})
    return time.perf_counter() - start


def csv_difference(new: Path, old: Path) -> tuple[bool, float]:
    """(identical, largest relative difference of a number) of two runs.csv."""
    with new.open() as a, old.open() as b:
        rows = list(zip(csv.reader(a), csv.reader(b), strict=True))
    worst = 0.0
    for x_row, y_row in rows[1:]:
        for x, y in zip(x_row, y_row, strict=True):
            try:
                u, v = float(x), float(y)
            except ValueError:
                continue
            if u != v and not (math.isnan(u) and math.isnan(v)):
                worst = max(worst, abs(u - v) / max(abs(u), abs(v)))
    return all(x == y for x, y in rows), worst


def graph_wall_s(tree: Path, repeats: int = 3, env: dict | None = None) -> float:
    """Median wall s of msm_graph --no-record for 0.1 s of sim time (start-up dominated)."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        subprocess.run([sys.executable, str(BIN / 'msm_graph'), '--no-record', '--ros-args',
                        '-p', 'simulator:duration:=0.1'], check=True, capture_output=True,
                       timeout=300, cwd=tempfile.gettempdir(),
                       env={**os.environ, **(env or {}), 'PYTHONPATH': str(tree)})
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def export(commit: str, into: Path) -> Path:
    """The msm_ros package and its config/ of ``commit`` under ``into`` (git archive)."""
    archive = subprocess.run(['git', 'archive', commit, 'msm_ros', 'config'], cwd=REPO,
                             check=True, capture_output=True).stdout
    subprocess.run(['tar', '-x', '-C', str(into)], input=archive, check=True)
    return into


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--baseline', default='cf33355', help='commit of the pure-Python code')
    parser.add_argument('--bodies', type=int, default=10_000)
    parser.add_argument('--no-sweep', action='store_true', help='skip the msm_sweep figure')
    parser.add_argument('--no-compile', action='store_true',
                        help='skip the one-time figures: cold compile and ahead-of-time build')
    parser.add_argument('--child', help=argparse.SUPPRESS)
    parser.add_argument('rest', nargs='*', help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        figures = (batch_figures(int(args.rest[0])) if args.child == 'batch'
                   else CHILDREN[args.child]())
        print(json.dumps(figures))
        return
    isolate_dds()
    with tempfile.TemporaryDirectory() as scratch:
        root = Path(scratch)
        (root / 'baseline').mkdir()
        old, new = export(args.baseline, root / 'baseline'), REPO
        result: dict = {'baseline_commit': args.baseline}
        for name, what in (('plant', ('plant',)), ('run_case', ('run_case',)),
                           ('batch', ('batch', str(args.bodies)))):
            result[name] = {'kernels': child(new, *what), 'baseline': child(old, *what)}
            print(name, result[name], file=sys.stderr, flush=True)
        if args.no_compile:  # the batch children above have warmed the package's cache
            result['startup'] = {'warm': child(new, 'startup'),
                                 'baseline': child(old, 'startup')}
        else:
            cache = {'NUMBA_CACHE_DIR': str(root / 'numba_cache')}
            result['startup'] = {'cold': child(new, 'startup', env=cache),
                                 'warm': child(new, 'startup', env=cache),
                                 'baseline': child(old, 'startup')}
            start = time.perf_counter()  # the ahead-of-time kernels, as make kernels builds them
            subprocess.run([sys.executable, '-m', 'msm_ros.jit', '--force'], check=True,
                           cwd=REPO, capture_output=True, timeout=1800)
            result['aot_build_s'] = time.perf_counter() - start
        print('startup', result['startup'], file=sys.stderr, flush=True)
        result['graph_wall_s'] = {'kernels': graph_wall_s(new), 'baseline': graph_wall_s(old),
                                  'jit_only': graph_wall_s(new, env={'MSM_AOT': '0'})}
        print('graph', result['graph_wall_s'], file=sys.stderr, flush=True)
        if not args.no_sweep:
            result['sweep_s'] = {'kernels': sweep(new, root / 'sweep_new'),
                                 'baseline': sweep(old, root / 'sweep_old')}
            identical, worst = csv_difference(root / 'sweep_new' / 'runs.csv',
                                              root / 'sweep_old' / 'runs.csv')
            result['sweep_csv'] = {'identical': identical, 'largest_relative_difference': worst}
            # the pure-Python code's bits follow the BLAS kernel (docs/physics.md, The same bits
            # on every CPU): the kernel of the machine its references were pinned on
            if 'avx512f' in Path('/proc/cpuinfo').read_text().split():
                sweep(old, root / 'sweep_skylakex', env={'OPENBLAS_CORETYPE': 'SkylakeX'})
                identical, worst = csv_difference(root / 'sweep_new' / 'runs.csv',
                                                  root / 'sweep_skylakex' / 'runs.csv')
                result['sweep_csv_skylakex'] = {'identical': identical,
                                                'largest_relative_difference': worst}
    print(json.dumps(result, indent=1))
    emit('kernels', **result)


if __name__ == '__main__':
    main()
