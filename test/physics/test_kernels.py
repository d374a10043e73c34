# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The compiled kernels: their pinned bits, their fallback, a read-only install, any BLAS kernel.

And the ahead-of-time build (``make kernels``): the same bits without numba, not run when stale,
replaced by numba's kernels when one without a signature runs.
"""

from __future__ import annotations

import ctypes
import json
import os
import shutil
import stat
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from msm_ros.jit import ahead_of_time, compiled
from msm_ros.physics.plant import RigidBodyBatch, RigidBodyPlant
from msm_ros.physics.rigid_body import InertiaTensor
from support.kernel_reference import RUNS, digest

REFERENCE = json.loads((Path(__file__).with_name('kernel_reference.json')).read_text())
PACKAGE = Path(__file__).resolve().parents[2] / 'msm_ros'
#: runs cheap enough for the interpreted fallback
FALLBACK_RUNS = ['closed_loop_paper_substeps', 'newton_fallback', 'batch_attitude', 'torques',
                 'gyro_samples']
needs_numba = pytest.mark.skipif(not compiled(), reason='numba missing or MSM_NO_JIT set')
needs_aot = pytest.mark.skipif(ahead_of_time() is None,
                               reason='no ahead-of-time kernels (make kernels; a C compiler)')
#: The scalar runs: the plant and the law on floats, the nodes' path.
SCALAR_RUNS = ['closed_loop_paper', 'closed_loop_tilted', 'newton_fallback',
               'random_tilted_gl2', 'gyro_samples']


@pytest.mark.parametrize('name', sorted(RUNS))
def test_kernels_give_the_pinned_bits(name):
    assert digest(RUNS[name]()) == REFERENCE['digests'][name]


#: In the child, as root (whom permissions do not bind): refuse writes inside the package
#: as the OS refuses them to anyone else (numba probes a cache folder with a temporary file).
_READ_ONLY = """
import os, tempfile
_package, _temporary = os.environ['READ_ONLY_PACKAGE'], tempfile.TemporaryFile
def _refuse(*args, dir=None, **kwargs):
    if dir is not None and os.path.abspath(dir).startswith(_package):
        raise PermissionError(13, 'read-only install', dir)
    return _temporary(*args, dir=dir, **kwargs)
tempfile.TemporaryFile = _refuse
"""


def _digests_in_child(names: list[str], env: dict[str, str], cwd: Path,
                      prelude: str = '') -> dict[str, str]:
    code = prelude + ('import json, sys; from support.kernel_reference import RUNS, digest; '
                      'print(json.dumps({n: digest(RUNS[n]()) for n in sys.argv[1:]}))')
    test_dir = str(Path(__file__).resolve().parents[1])
    done = subprocess.run([sys.executable, '-c', code, *names], capture_output=True, text=True,
                          env={**env, 'PYTHONPATH': os.pathsep.join([str(cwd), test_dir])},
                          cwd=cwd, timeout=600, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


@needs_numba
def test_pure_python_fallback_equals_the_compiled_kernels():
    env = {**os.environ, 'MSM_NO_JIT': '1'}
    got = _digests_in_child(FALLBACK_RUNS, env, PACKAGE.parent)
    assert got == {name: digest(RUNS[name]()) for name in FALLBACK_RUNS}


@needs_numba
def test_read_only_install_compiles_into_the_user_cache(tmp_path):
    install = tmp_path / 'site'
    shutil.copytree(PACKAGE, install / 'msm_ros', ignore=shutil.ignore_patterns('__pycache__'))
    paths = [install, *install.rglob('*')]
    for path in paths:
        path.chmod(path.stat().st_mode & ~(stat.S_IWUSR | stat.S_IWGRP | stat.S_IWOTH))
    home = tmp_path / 'home'
    env = {k: v for k, v in os.environ.items() if not k.startswith(('NUMBA_', 'XDG_'))}
    env.update(HOME=str(home), PYTHONDONTWRITEBYTECODE='1', READ_ONLY_PACKAGE=str(install))
    try:  # the law's kernels: the cold compile of the whole plant would cost ~10 s here
        got = _digests_in_child(['torques'], env, install,
                                _READ_ONLY if os.geteuid() == 0 else '')
    finally:
        for path in paths:
            path.chmod(path.stat().st_mode | stat.S_IWUSR)
    assert got == {'torques': REFERENCE['digests']['torques']}
    assert not list(install.rglob('*.nbi'))  # nothing written into the package
    assert list((home / '.cache' / 'numba').rglob('*.nbi'))


def test_batch_of_one_is_the_plant_bit_for_bit_with_three_substeps():
    inertia = InertiaTensor.from_values([[4.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 1.0]])
    plant = RigidBodyPlant(inertia, np.array([0.3, 1.0, 0.2]), 0.04)
    batch = RigidBodyBatch(InertiaTensor.principal([[4.0, 2.0, 1.0]]), np.array([[0.3, 1.0, 0.2]]),
                           0.04, attitude=True)
    for k in range(50):
        torque = np.array([1e-3 * np.cos(k), -2e-3, 5e-4 * np.sin(k)])
        plant.advance(torque, 0.1)
        batch.advance(torque[None, :], 0.1)
    assert batch.momentum[0].tolist() == plant.momentum.tolist()
    assert batch.quaternion[0].tolist() == list(plant.quaternion)


@pytest.mark.parametrize('warm', [False, True], ids=['cold_guess', 'predicted_guess'])
def test_two_stage_fixed_point_is_the_generic_loop_bit_for_bit(warm):
    """``_solve_two`` (registers) and ``_solve_any`` (arrays) on GL4: the same steps."""
    from msm_ros.physics import kernels
    from msm_ros.physics.integrators import GaussLegendre
    method = GaussLegendre(2)
    inverse = np.linalg.inv(np.array([[10.0, 0.3, 0.0], [0.3, 5.0, 0.2], [0.0, 0.2, 1.0]]))
    torque = np.array([1e-3, -2e-3, 5e-4])
    ends = []
    for solver in (kernels._solve_two, kernels._solve_any):
        y, derivatives = np.array([1.0, 0.4, -0.7]), np.zeros((2, 3))
        trace = []
        for step in range(300):
            z = np.zeros((2, 3))
            if warm and step:
                kernels.predict(method.extrapolation, derivatives, 0.1, z)
            out, stages = np.empty(3), np.empty((2, 3))
            assert solver(method.tables, inverse, torque, y, 0.1, z, method.tolerance,
                          method.max_iterations, out, stages, derivatives)
            trace.append(np.concatenate([out, stages.ravel(), derivatives.ravel()]))
            y = out
        ends.append(np.array(trace))
    assert np.array_equal(ends[0], ends[1])


def _child(code: str, env: dict[str, str] | None = None, cwd: Path = PACKAGE.parent) -> dict:
    test_dir = str(Path(__file__).resolve().parents[1])
    done = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                          env={**os.environ, **(env or {}),
                               'PYTHONPATH': os.pathsep.join([str(cwd), test_dir])},
                          cwd=cwd, timeout=600, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


@needs_aot
def test_ahead_of_time_kernels_give_the_pure_python_bits_without_importing_numba():
    got = _child('import json, sys; from support.kernel_reference import RUNS, digest; '
                 f'd = {{n: digest(RUNS[n]()) for n in {SCALAR_RUNS!r}}}; '
                 'from msm_ros.physics import kernels; '
                 'print(json.dumps([d, "numba" in sys.modules, type(kernels.advance).__name__]))')
    assert got == [{name: REFERENCE['digests'][name] for name in SCALAR_RUNS}, False,
                   'builtin_function_or_method']


@needs_aot
def test_numba_takes_over_every_module_when_a_kernel_without_a_signature_runs():
    got = _child(
        'import json; from support.kernel_reference import RUNS, digest; '
        'from msm_ros.physics import kernels; from msm_ros.campaign import loop; '
        'from msm_ros.campaign.batch import run_batch; from msm_ros.campaign.schema import Case; '
        'before = type(kernels.advance).__name__; '
        'run_batch([Case(duration=0.3)]); '
        'print(json.dumps([before, type(kernels.advance).__name__, '
        'type(loop.servo_numbers).__name__, loop.prange is range, '
        'digest(RUNS["closed_loop_paper"]())]))')
    assert got == ['builtin_function_or_method', 'CPUDispatcher', 'CPUDispatcher',
                   False, REFERENCE['digests']['closed_loop_paper']]


@needs_aot
def test_stale_ahead_of_time_kernels_are_left_alone_with_a_warning(tmp_path):
    install = tmp_path / 'site' / 'msm_ros'
    shutil.copytree(PACKAGE, install, ignore=shutil.ignore_patterns('__pycache__'))
    with (install / 'physics' / 'kernels.py').open('a') as source:
        source.write('# edited after the build\n')
    code = """
import json, warnings
from msm_ros import jit
with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter('always')
    module = jit.ahead_of_time()
print(json.dumps([module is None, [str(w.message) for w in caught], jit.compiled()]))
"""
    got = _child(code, cwd=install.parent)
    assert got[0] is True and got[2] is True  # numba compiles them at first use instead
    assert len(got[1]) == 1 and 'older than their source' in got[1][0]


#: OpenBLAS kernels numpy's wheels can be told to use (OPENBLAS_CORETYPE) and the CPU flag each
#: needs: Prescott runs on any x86-64
_BLAS_KERNELS = {'Prescott': 'sse3', 'Haswell': 'avx2', 'SkylakeX': 'avx512f'}
_CORENAME = 'scipy_openblas_get_corename64_'  # numpy's wheels: which kernel runs
_BLAS_RUN = """
import ctypes, json, sys
from support.kernel_reference import RUNS, digest
from msm_ros.campaign.batch import run_batch
from msm_ros.campaign.scalar import run_case
from msm_ros.campaign.schema import Case
core = getattr(ctypes.CDLL(sys.argv[1]), sys.argv[2])
core.restype = ctypes.c_char_p
cases = [Case(gain=0.3, duration=5.0, inertia=(4.0, 2.0, 1.5), mounting_error=(0.0, 0.02, 0.01),
              gyro_noise_std=1e-3, seed=2, torque_limit=2e-3),
         Case(gain=-0.2, duration=5.0, model_inertia=(11.0, 5.0, 0.9))]
rows = run_batch(cases) + [run_case(case) for case in cases]
print(json.dumps([core().decode(), {n: digest(RUNS[n]()) for n in ('closed_loop_tilted',
                  'newton_fallback', 'random_tilted_gl3')},
                  digest([v for row in rows for v in row.values()])]))
"""


def _openblas() -> str | None:
    """numpy's OpenBLAS library when it names its kernel (the x86-64 wheels), else None."""
    for path in sorted((Path(np.__file__).parent.parent / 'numpy.libs').glob('*openblas*')):
        if hasattr(ctypes.CDLL(str(path)), _CORENAME):
            return str(path)
    return None


def _blas_kernels() -> list[str]:
    """The kernels of :data:`_BLAS_KERNELS` this CPU runs, if numpy's OpenBLAS can be told."""
    if _openblas() is None or not Path('/proc/cpuinfo').exists():
        return []
    flags = Path('/proc/cpuinfo').read_text().split()
    return [name for name, flag in _BLAS_KERNELS.items() if flag in flags]


@pytest.mark.skipif(len(_blas_kernels()) < 2, reason='no two OpenBLAS kernels to choose from')
def test_runs_keep_their_bits_whichever_blas_kernel_numpy_picks():
    """σ⁻¹, the Butcher tables, Newton's algebra and the gyro take no rounding from BLAS."""
    code = f'import sys; sys.argv[1:] = [{_openblas()!r}, {_CORENAME!r}]\n' + _BLAS_RUN
    got = [_child(code, env={'OPENBLAS_CORETYPE': name}) for name in _blas_kernels()]
    assert [core for core, _, _ in got] == _blas_kernels()  # each child ran the kernel asked for
    assert all(runs == {n: REFERENCE['digests'][n] for n in runs} for _, runs, _ in got)
    assert len({rows for _, _, rows in got}) == 1


@pytest.mark.parametrize('max_iterations', [50, 6], ids=['all_converge', 'some_run_out'])
def test_lanes_step_each_body_with_the_one_body_solvers_bits(max_iterations):
    """:func:`solve_lanes`: each LIVE lane as ``_solve_two`` steps it; an IDLE lane kept."""
    from msm_ros.physics import kernels
    from msm_ros.physics.integrators import GaussLegendre
    method, width, rng = GaussLegendre(2), kernels.LANES, np.random.default_rng(3)
    bodies = width - 3  # a partial block; the last lane is IDLE
    block = np.full(kernels.BLOCK_ROWS * width, np.nan)
    expected = []
    for lane in range(bodies):
        sigma = np.diag(rng.uniform(1.0, 10.0, 3)) + 0.2 * (lane % 2) * np.eye(3)[[1, 0, 2]]
        inverse, torque = np.linalg.inv(sigma), 1e-2 * rng.normal(size=3)
        y = rng.normal(size=3) * (1.0 + 0.5 * lane)  # faster bodies need more iterations
        derivatives = rng.normal(size=(2, 3)) * 0.1
        block[np.arange(12) * width + lane] = np.concatenate([inverse.ravel(), torque])
        kernels.load_lane(block, lane, y, derivatives)
        if lane == bodies - 1:
            block[kernels.STATUS * width + lane] = kernels.IDLE
            continue
        warm = lane % 3 != 0
        z = np.zeros((2, 3))
        if warm:
            kernels.predict(method.extrapolation, derivatives, 0.1, z)
        out, stages, f = np.empty(3), np.empty((2, 3)), np.empty((2, 3))
        done = kernels._solve_two(method.tables, inverse, torque, y, 0.1, z, method.tolerance,
                                  max_iterations, out, stages, f)
        expected.append((done, np.concatenate([out, stages.ravel(), f.ravel()])))
    kernels.predict_lanes(block, bodies, method.extrapolation, 0.1, True,
                           kernels.DERIVATIVES)
    cold = [(kernels.GUESS + i) * width + lane for lane in range(0, bodies - 1, 3)
            for i in range(6)]
    block[cold] = 0.0  # every third lane starts from Z = 0
    idle = block.reshape(-1, width)[:, bodies - 1][:kernels.STATUS + 1].copy()
    kernels.solve_lanes(method.tables, 0.1, method.tolerance, max_iterations, bodies, block)
    rows = block.reshape(-1, width)
    for lane, (done, numbers) in enumerate(expected):
        assert rows[kernels.STATUS, lane] == (kernels.DONE if done else kernels.FAILED)
        if done:
            assert rows[kernels.RESULT:kernels.RESULT + 15, lane].tolist() == numbers.tolist()
    assert {bool(d) for d, _ in expected} == ({True} if max_iterations == 50 else {True, False})
    kept = rows[:kernels.STATUS + 1, bodies - 1]
    assert kept[kernels.STATUS] == kernels.IDLE
    assert np.array_equal(kept[:15], idle[:15], equal_nan=True)
