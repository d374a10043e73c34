"""The controller skips the stages that are off; skipping them changes no torque."""

from __future__ import annotations

import numpy as np
from rclpy.parameter import Parameter
from sensor_msgs.msg import Imu

from msm_ros.physics.metriplectic import MetriplecticLaw
from msm_ros.nodes.controller import ControllerNode

MS = 1_000_000


def _samples(count: int) -> list[Imu]:
    rng = np.random.default_rng(11)
    samples = []
    for k in range(1, count + 1):
        msg = Imu()
        msg.header.frame_id = 'body'
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(k * MS, 1_000_000_000)
        w = msg.angular_velocity
        w.x, w.y, w.z = rng.normal(scale=0.5, size=3).tolist()
        samples.append(msg)
    return samples


def _torques(node: ControllerNode, samples: list[Imu]) -> np.ndarray:
    torques = []
    for msg in samples:
        node._on_imu(msg)
        torques.append(node.torque)
    return np.array(torques)


def test_neutral_stages_on_the_numpy_path_give_the_float_paths_torques(context):
    plain = ControllerNode(context=context)
    # all on, all neutral: a 10 kHz low-pass at 1 kHz samples passes ω (α = 1 − e^−63),
    # the |τ| limit is never reached
    staged = ControllerNode(context=context, parameter_overrides=[
        Parameter('lowpass_cutoff_hz', value=1e4), Parameter('torque_limit', value=1e3)])
    try:
        assert not plain._correct_omega and not plain._shape_torque
        assert staged._correct_omega and staged._shape_torque
        samples = _samples(50)
        fast, numpy_path = _torques(plain, samples), _torques(staged, samples)
        omegas = np.array([(m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z)
                           for m in samples])
        expected = MetriplecticLaw(plain.inertia, plain.params['gain']).torque(omegas)
        scale = np.abs(expected).max()
        np.testing.assert_allclose(fast, expected, rtol=0.0, atol=1e-15 * scale)
        np.testing.assert_allclose(numpy_path, fast, rtol=0.0, atol=1e-15 * scale)
    finally:
        plain.destroy_node()
        staged.destroy_node()


def test_a_stage_switched_on_at_runtime_acts_on_the_next_sample(context):
    node = ControllerNode(context=context)
    try:
        first, second = _samples(2)
        node._on_imu(first)
        assert np.linalg.norm(node.torque) > 1e-3
        assert node.set_parameters([Parameter('torque_limit', value=1e-3)])[0].successful
        node._on_imu(second)
        assert np.linalg.norm(node.torque) <= 1e-3 * (1.0 + 1e-12)
        assert node.set_parameters([Parameter('gyro_bias', value=[0.1, 0.0, 0.0])])[0].successful
        assert node._correct_omega
    finally:
        node.destroy_node()
