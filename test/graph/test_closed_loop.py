# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The paper's six cases through real DDS, simulator and controller as separate processes.

Each case runs msm_simulator (lockstep) and msm_controller as child processes with a params
file (a generous lockstep timeout: on a loaded machine a late reply must wait, not count as
missed); this test listens on ``imu`` like any other node and checks the final state itself:
alignment with the axis the gain selects within 0.1°, |L| = √(2H·I_target) to 1e-4, and
the reported H drift against the exact energy audit and the sampling estimate.
"""

from __future__ import annotations

import json
import math
import signal

import numpy as np
import pytest
from rclpy.executors import SingleThreadedExecutor
from sensor_msgs.msg import Imu

from msm_ros.nodes.runtime import spin_until
from msm_ros.nodes.simulator import RELIABLE
from support.params import write_params

MOMENTS = np.array([10.0, 5.0, 1.0])
# (gain, L(0), sim seconds): each duration is about 1.3× the time this case needs to
# align within 0.1° (the slowest, gain -0.1 from (1, .1, .1), needs about 1070 s).
CASES = [
    (0.1, (1.0, 0.1, 0.1), 1200.0),
    (0.1, (0.1, 1.0, 0.1), 800.0),
    (0.1, (0.1, 0.1, 1.0), 300.0),
    (-0.1, (1.0, 0.1, 0.1), 1400.0),
    (-0.1, (0.1, 1.0, 0.1), 600.0),
    (-0.1, (0.1, 0.1, 1.0), 150.0),
]


@pytest.mark.dds
@pytest.mark.parametrize('gain, momentum0, duration', CASES,
                         ids=[f'g{g:+}-L0{m}' for g, m, _ in CASES])
def test_paper_case_aligns_with_the_selected_axis(gain, momentum0, duration, tmp_path,
                                                  context, processes):
    from rclpy.node import Node
    observer = Node('observer', context=context)
    samples: list[Imu] = []
    observer.create_subscription(Imu, 'imu', samples.append, RELIABLE)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(observer)
    params = str(write_params(tmp_path / 'case.yaml', gain, momentum0, duration))
    try:
        # The simulator re-sends its first sample until a controller answers: start it first
        # and the controller once this observer hears it, so the observer misses nothing.
        simulator = processes('msm_simulator', '--ros-args', '--params-file', params)
        assert spin_until(executor, lambda: bool(samples), 60.0)
        controller = processes('msm_controller', '--ros-args', '--params-file', params)
        assert spin_until(executor, lambda: simulator.poll() is not None, 600.0)
        log = simulator.stdout.read()
        assert simulator.returncode == 0, log
        spin_until(executor, lambda: samples and samples[-1].header.stamp.sec >= duration, 5.0)
        controller.send_signal(signal.SIGINT)
        assert controller.wait(timeout=20) == 0
    finally:
        executor.shutdown()
        observer.destroy_node()

    report = json.loads(log.split('summary: ', 1)[1].splitlines()[0])
    assert report['missed_replies'] == 0
    assert report['steps'] == round(duration / 0.1)
    last = samples[-1]
    assert last.header.stamp.sec == duration and last.header.frame_id == 'body'
    omega = np.array([last.angular_velocity.x, last.angular_velocity.y, last.angular_velocity.z])
    momentum = MOMENTS * omega
    np.testing.assert_allclose(momentum, report['angular_momentum'], rtol=1e-15)

    axis = int(np.argmax(MOMENTS) if gain > 0 else np.argmin(MOMENTS))
    norm = np.linalg.norm(momentum)
    alignment = math.degrees(math.acos(min(1.0, abs(momentum[axis]) / norm)))
    assert alignment < 0.1
    energy = 0.5 * np.sum(momentum ** 2 / MOMENTS)
    assert norm == pytest.approx(math.sqrt(2.0 * energy * MOMENTS[axis]), rel=1e-4)

    energy0 = 0.5 * np.sum(np.array(momentum0) ** 2 / MOMENTS)
    drift = (energy - energy0) / energy0
    assert report['relative_energy_drift'] == pytest.approx(drift, rel=1e-9, abs=1e-15)
    # the exact audit: every joule of drift is work done by the held torque
    assert report['servo_work'] == pytest.approx(energy - energy0, rel=1e-8)
    # the leading-order zero-order-hold estimate predicts it within a factor 2
    assert 0.5 < report['work_estimate'] / (energy - energy0) < 2.0
    print(f'\ngain {gain:+} L0 {momentum0}: alignment {alignment:.2e} deg, H drift {drift:+.3e}'
          f' (sampling estimate {report["work_estimate"] / energy0:+.3e})')
