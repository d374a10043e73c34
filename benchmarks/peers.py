# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The MSM closed loop on the simulators users would pick instead: MuJoCo and Basilisk.

The loop of eq. tau.servo.L, the torque sampled every 0.1 s and held in the body frame, on a
physical body (σ = diag(1, 2, 2.5) kg·m²: both peers refuse the paper's (10, 5, 1), whose
I_max > I_mid + I_min), 2kC' = 0.1 s, L(0) = (1, 0.1, 0.1) N·m·s, ``--duration`` s; on msm_ros
(``campaign.scalar.run_case``; ``campaign.batch.run_batch`` on ``--bodies`` copies), MuJoCo
(RK4, dt 0.1 and 0.01 s) and Basilisk (RK4, dt 0.1 s, a Python torque module run before the
spacecraft). Per engine: final |L| and H against a DOP853 reference of the same held torque,
H drift of the free body, body-steps (control periods) per second. A peer not installed (the
extra ``peers``) is reported absent. docs/performance.md (Against the simulators ...).

    python benchmarks/peers.py [--duration 200] [--bodies 10000] [--repeats 3] [--page]

``make bench`` (run_all.py) writes the same section from its own run of this script.
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from collections.abc import Callable
from importlib import metadata
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

from harness import emit
from msm_ros.campaign.batch import run_batch
from msm_ros.campaign.scalar import run_case
from msm_ros.campaign.schema import Case
from msm_ros.law.metriplectic import MetriplecticLaw
from msm_ros.physics.rigid_body import InertiaTensor
from msm_ros.typing import Array

INERTIA = (1.0, 2.0, 2.5)  # kg·m², principal moments along body x, y, z
SIGMA = InertiaTensor.from_values(INERTIA)
GAIN, PERIOD = 0.1, 0.1  # 2kC' (s), control period (s)
L0 = (1.0, 0.1, 0.1)  # N·m·s, body frame
PAGE = Path(__file__).resolve().parent.parent / 'docs' / 'performance.md'
MARKERS = ('<!-- peers:begin -->', '<!-- peers:end -->')

#: An engine's loop: (gain, control periods, bodies) → (final L in the body frame, wall s).
Loop = Callable[[float, int, int], tuple[Array, float]]


def reference(gain: float, periods: int) -> Array:
    """Final L of the sampled-and-held loop by DOP853 (rtol 1e-12), period by period."""
    law, momentum = MetriplecticLaw(SIGMA, gain), np.array(L0)
    for _ in range(periods):
        torque = law.torque(SIGMA.angular_velocity(momentum))
        momentum = solve_ivp(lambda _t, m, tau=torque: SIGMA.euler_rhs(m, tau), (0.0, PERIOD),
                             momentum, method='DOP853', rtol=1e-12, atol=1e-14).y[:, -1]
    return momentum


def _case(gain: float, periods: int) -> Case:
    return Case(gain=gain, control_period=PERIOD, dt=PERIOD, duration=periods * PERIOD,
                inertia=INERTIA, initial_angular_momentum=L0)


def _final(row: dict[str, float]) -> Array:
    return np.array([row['final_L1'], row['final_L2'], row['final_L3']])


def scalar(gain: float, periods: int, _bodies: int) -> tuple[Array, float]:
    """msm_ros's scalar reference runner (GL2, dt = period), one body."""
    start = time.perf_counter()
    row = run_case(_case(gain, periods))
    return _final(row), time.perf_counter() - start


def batch(gain: float, periods: int, bodies: int) -> tuple[Array, float]:
    """msm_ros's batch engine on ``bodies`` copies of the case."""
    cases = [_case(gain, periods)] * bodies
    start = time.perf_counter()
    rows = run_batch(cases)
    return _final(rows[0]), time.perf_counter() - start


_MJCF = ('<mujoco><option timestep="{dt}" integrator="RK4" gravity="0 0 0"/><worldbody>'
         '<body><freejoint/><inertial pos="0 0 0" mass="1" diaginertia="{moments}"/></body>'
         '</worldbody></mujoco>')


def mujoco_loop(dt: float, *, rotate_every_step: bool = True) -> Loop:
    """MuJoCo's RK4 on a free body. ``xfrc_applied`` is a world-frame torque held over each
    step, so the body-frame command is rotated before each step (or once per period)."""
    import mujoco

    model = mujoco.MjModel.from_xml_string(
        _MJCF.format(dt=dt, moments=' '.join(map(str, INERTIA))))
    substeps = round(PERIOD / dt)

    def run(gain: float, periods: int, _bodies: int) -> tuple[Array, float]:
        law, data, rotation = MetriplecticLaw(SIGMA, gain), mujoco.MjData(model), np.zeros(9)
        data.qvel[3:] = SIGMA.angular_velocity(L0)  # a free joint's ω is in the body frame
        start = time.perf_counter()
        for _ in range(periods):
            torque = np.array(law.torque_floats(data.qvel[3:].tolist()))
            for substep in range(substeps):
                if rotate_every_step or not substep:
                    mujoco.mju_quat2Mat(rotation, data.qpos[3:])  # body → world, (w, x, y, z)
                    data.xfrc_applied[1, 3:] = rotation.reshape(3, 3) @ torque
                mujoco.mj_step(model, data)
        return SIGMA.angular_momentum(data.qvel[3:]), time.perf_counter() - start
    return run


def basilisk_loop() -> Loop:
    """Basilisk's spacecraft hub (RK4, dt = period) with an external body torque from a
    Python module of higher priority, so each period's torque is computed from the state at
    its start (after the spacecraft it would arrive a period late)."""
    from Basilisk.architecture import messaging, sysModel
    from Basilisk.simulation import extForceTorque, spacecraft
    from Basilisk.utilities import SimulationBaseClass, macros

    class Servo(sysModel.SysModel):
        def __init__(self, law: MetriplecticLaw) -> None:
            super().__init__()
            self.law, self.state = law, messaging.SCStatesMsgReader()
            self.torque = messaging.CmdTorqueBodyMsg()

        def UpdateState(self, nanos: int) -> None:  # noqa: N802 (Basilisk's name)
            command = messaging.CmdTorqueBodyMsgPayload()
            command.torqueRequestBody = list(self.law.torque_floats(self.state().omega_BN_B))
            self.torque.write(command, nanos, self.moduleID)

    def run(gain: float, periods: int, _bodies: int) -> tuple[Array, float]:
        sim = SimulationBaseClass.SimBaseClass()
        sim.CreateNewProcess('p').addTask(sim.CreateNewTask('t', macros.sec2nano(PERIOD)))
        craft = spacecraft.Spacecraft()
        craft.hub.mHub, craft.hub.r_BcB_B = 1.0, [[0.0], [0.0], [0.0]]
        craft.hub.IHubPntBc_B = np.diag(INERTIA).tolist()
        craft.hub.omega_BN_BInit = [[w] for w in SIGMA.angular_velocity(L0)]
        servo, external = Servo(MetriplecticLaw(SIGMA, gain)), extForceTorque.ExtForceTorque()
        servo.state.subscribeTo(craft.scStateOutMsg)
        external.cmdTorqueInMsg.subscribeTo(servo.torque)
        craft.addDynamicEffector(external)
        for model, priority in ((servo, 300), (external, 200), (craft, 100)):
            sim.AddModelToTask('t', model, priority)
        sim.InitializeSimulation()
        sim.ConfigureStopTime(macros.sec2nano(periods * PERIOD))
        start = time.perf_counter()
        sim.ExecuteSimulation()
        seconds = time.perf_counter() - start
        return SIGMA.angular_momentum(craft.scStateOutMsg.read().omega_BN_B), seconds
    return run


#: engine key → (label, the loop's factory; an ImportError means the peer is absent)
ENGINES: dict[str, tuple[str, Callable[[], Loop]]] = {
    'scalar': ('msm_ros run_case (GL2, dt 0.1 s)', lambda: scalar),
    'batch': ('msm_ros run_batch (GL2, dt 0.1 s)', lambda: batch),
    'mujoco_0.1': ('MuJoCo RK4, dt 0.1 s', lambda: mujoco_loop(0.1)),
    'mujoco_0.01': ('MuJoCo RK4, dt 0.01 s, torque rotated every step',
                    lambda: mujoco_loop(0.01)),
    'mujoco_0.01_world': ('MuJoCo RK4, dt 0.01 s, torque rotated once per period',
                          lambda: mujoco_loop(0.01, rotate_every_step=False)),
    'basilisk': ('Basilisk RK4, dt 0.1 s, Python torque module', basilisk_loop),
}
_PEERS = {'mujoco': 'mujoco', 'basilisk': 'bsk'}  # engine prefix → its PyPI name


def measure(loop: Loop, periods: int, bodies: int, repeats: int, ref: Array) -> dict:
    """One engine's figures against ``ref`` (the reference's final L)."""
    final, seconds = loop(GAIN, periods, bodies)
    for _ in range(repeats - 1):  # the best of the repeats: the least disturbed by the load
        seconds = min(seconds, loop(GAIN, periods, bodies)[1])
    free, _ = loop(0.0, periods, 1)
    energy = SIGMA.hamiltonian
    return {'L_error': abs(float(np.linalg.norm(final) - np.linalg.norm(ref))),
            'H_error': abs(float(energy(final) - energy(ref))),
            'free_H_drift': abs(float(energy(free) - energy(np.array(L0)))),
            'body_steps_per_s': bodies * periods / seconds}


def run_engines(periods: int, bodies: int, repeats: int,
                keys: tuple[str, ...] = tuple(ENGINES)) -> dict[str, dict]:
    """The figures of each engine of ``keys``, or ``{'absent': why}`` for a missing peer."""
    ref, figures = reference(GAIN, periods), {}
    for key in keys:
        try:
            loop = ENGINES[key][1]()
        except ImportError as err:
            package = _PEERS[key.split('_')[0]]
            figures[key] = {'absent': f'{package} is not installed (pip install {package}, '
                                      f'the extra "peers"): {err}'}
            continue
        count = bodies if key == 'batch' else 1
        figures[key] = measure(loop, periods, count, 1 if key == 'batch' else repeats, ref)
    return figures


def caption(periods: int, bodies: int, repeats: int) -> str:
    """What measured the table: the command, the run's size, the machine and the versions."""
    installed = []
    for name in ('mujoco', 'bsk'):
        try:
            installed.append(f'{name} {metadata.version(name)}')
        except metadata.PackageNotFoundError:
            installed.append(f'{name} absent')
    return (f'Measured on {time.strftime("%Y-%m-%d", time.gmtime())} with `python '
            f'benchmarks/peers.py --page` ({periods} control periods, run_batch on {bodies} '
            f'bodies, best of {repeats} timed runs): {os.cpu_count()} CPUs, Python '
            f'{platform.python_version()}, {", ".join(installed)}.')


def section(result: dict) -> str:
    """The page's section of a result (this script's ``RESULT`` line): caption and table."""
    return (f'{caption(result["periods"], result["bodies"], result["repeats"])}\n\n'
            f'{markdown(result["engines"])}')


def markdown(figures: dict[str, dict]) -> str:
    """The comparison table of docs/performance.md."""
    lines = [('| engine | final ‖L‖ error (N·m·s) | H error, torque (J) | free-body H drift '
              '(J) | body-steps/s |'), '|---|---|---|---|---|']
    for key, result in figures.items():
        if 'absent' in result:
            lines.append(f'| {ENGINES[key][0]} | absent: {result["absent"]} | | | |')
            continue
        lines.append(f'| {ENGINES[key][0]} | {result["L_error"]:.1e} | {result["H_error"]:.1e}'
                     f' | {result["free_H_drift"]:.1e} | {result["body_steps_per_s"]:.2g} |')
    return '\n'.join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--duration', type=float, default=200.0, help='sim seconds per run')
    parser.add_argument('--bodies', type=int, default=10_000, help='copies for run_batch')
    parser.add_argument('--repeats', type=int, default=3, help='timed runs (best taken)')
    parser.add_argument('--page', action='store_true',
                        help=f'write the table between {MARKERS[0]} and {MARKERS[1]} of {PAGE}')
    args = parser.parse_args()
    periods = round(args.duration / PERIOD)
    result = {'periods': periods, 'bodies': args.bodies, 'repeats': args.repeats,
              'inertia': INERTIA, 'engines': run_engines(periods, args.bodies, args.repeats)}
    print(section(result), flush=True)
    if args.page:
        from run_all import write_section
        write_section(PAGE, section(result), MARKERS)
    emit('peers', **result)


if __name__ == '__main__':
    main()
