# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Per-sample cost of the controller's IMU callback, default and with every real-IMU feature on.

Calls ``ControllerNode._on_imu`` directly with serialized Imu samples (what its raw
subscription hands it; publishing included, no DDS subscriber) and the bare torque law,
and prints µs per sample and the ratios measured in this one run:

    .venv/bin/python benchmarks/controller_imu.py
"""

from __future__ import annotations

import time

import numpy as np
import rclpy
from rclpy.parameter import Parameter

from msm_ros.law.metriplectic import MetriplecticLaw
from msm_ros.nodes.controller import ControllerNode
from msm_ros.nodes.wire import ImuEncoder
from msm_ros.physics.rigid_body import InertiaTensor

SAMPLES, REPEATS = 20_000, 5
FEATURES = {'sensor_to_body': [0.5, 0.5, 0.5, 0.5], 'gyro_bias': [0.01, -0.02, 0.015],
            'lowpass_cutoff_hz': 20.0, 'slew_rate_limit': 10.0, 'torque_limit': 0.05}
#: A non-constant Casimir (msm_ros.law.casimir): 2kC'(L²) evaluated per sample.
TANH = {'casimir': 'tanh', 'gain': 1.0, 'casimir_reference_momentum': 0.6}


def best_of(call) -> float:
    """Fastest of REPEATS runs of SAMPLES calls, s per call."""
    best = float('inf')
    for repeat in range(REPEATS):
        start = time.perf_counter()
        for k in range(SAMPLES):
            call(repeat * SAMPLES + k + 1)
        best = min(best, (time.perf_counter() - start) / SAMPLES)
    return best


def callback_cost(overrides: dict) -> float:
    node = ControllerNode(parameter_overrides=[Parameter(k, value=v)
                                               for k, v in overrides.items()])
    encode = ImuEncoder('body').encode  # sample k stamped k ms, encoded before the timing
    raws = [encode(k * 1_000_000, (0.0, 0.0, 0.0, 1.0), (0.1, 0.01, 0.1))
            for k in range(REPEATS * SAMPLES + 1)]

    def call(k: int) -> None:
        node._on_imu(raws[k])

    try:
        return best_of(call)
    finally:
        node.destroy_node()


def main() -> None:
    rclpy.init()
    try:
        servo = MetriplecticLaw(InertiaTensor.from_values([10.0, 5.0, 1.0]), 0.1)
        omega = np.array([0.1, 0.01, 0.1])
        law = best_of(lambda _: servo.torque(omega))
        default = callback_cost({})
        featured = callback_cost(FEATURES)
        tanh = callback_cost(TANH)
    finally:
        rclpy.try_shutdown()
    print(f'torque law alone          {law * 1e6:7.1f} µs')
    print(f'callback, defaults        {default * 1e6:7.1f} µs  ({default / law:.1f}× the law)')
    print(f'callback, all features on {featured * 1e6:7.1f} µs  ({featured / default:.2f}× '
          'defaults)')
    print(f'callback, tanh Casimir    {tanh * 1e6:7.1f} µs  ({tanh / default:.2f}× defaults)')


if __name__ == '__main__':
    main()
