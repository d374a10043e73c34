# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The controller's per-sample rules on the pure pipeline (msm_ros.controller.core), no rclpy."""

from __future__ import annotations

import numpy as np
import pytest

from msm_ros.controller.core import Action, ControllerCore
from msm_ros.controller.input_guard import Rejection
from msm_ros.controller.parameters import controller_specs
from msm_ros.law.metriplectic import MetriplecticLaw
from msm_ros.law.sampled_data import energy_conserving_torque
from msm_ros.servo.core import LOG_PERIOD, WatchdogState
from msm_ros.servo.limits import limit_norm, limit_slew
from msm_ros.servo.spec import parse_parameters

MS = 1_000_000
OMEGA = (0.3, -0.2, 0.5)


def pipeline(**overrides) -> ControllerCore:
    return ControllerCore.from_parameters(parse_parameters(controller_specs(), overrides))


def samples(count: int, seed: int = 11) -> list[tuple[int, tuple[float, float, float]]]:
    rng = np.random.default_rng(seed)
    return [(k * MS, tuple(rng.normal(scale=0.5, size=3).tolist()))
            for k in range(1, count + 1)]


def run(servo: ControllerCore, stream, frame: str = 'body', start: float = 0.0) -> np.ndarray:
    torques = []
    for k, (stamp, omega) in enumerate(stream):
        reply = servo.on_sample(stamp, frame, omega, now=start + 1e-3 * k)
        assert reply.action is Action.PUBLISH, reply
        torques.append(reply.torque)
    return np.array(torques)


def test_with_stages_off_the_torque_is_the_law_on_floats():
    servo = pipeline()
    assert not servo.corrects_omega and not servo.shapes_torque
    stream = samples(20)
    law = MetriplecticLaw(servo.inertia, 0.1)
    reply = servo.on_sample(stream[0][0], 'body', stream[0][1], now=0.0)
    assert type(reply.torque) is tuple and all(type(v) is float for v in reply.torque)
    expected = law.torque(np.array([omega for _, omega in stream]))
    np.testing.assert_array_equal(run(pipeline(), stream), expected)


def test_neutral_stages_on_numpy_give_the_float_torques():
    # all on, all neutral: a 10 kHz low-pass at 1 kHz samples passes ω (α = 1 − e^−63),
    # the |τ| limit is never reached
    staged = pipeline(lowpass_cutoff_hz=1e4, torque_limit=1e3)
    assert staged.corrects_omega and staged.shapes_torque
    stream = samples(50)
    fast, numpy_path = run(pipeline(), stream), run(staged, stream)
    scale = np.abs(fast).max()
    np.testing.assert_allclose(numpy_path, fast, rtol=0.0, atol=1e-15 * scale)


def test_a_stage_switched_on_at_run_time_acts_on_the_next_sample():
    servo = pipeline()
    values = parse_parameters(controller_specs())
    (s1, w1), (s2, w2), (s3, w3) = samples(3)
    assert np.linalg.norm(servo.on_sample(s1, 'body', w1, now=0.0).torque) > 1e-3
    servo.configure({**values, 'torque_limit': 1e-3}, {'torque_limit'})
    assert np.linalg.norm(servo.on_sample(s2, 'body', w2, now=0.1).torque) == \
        pytest.approx(1e-3, rel=1e-12)
    servo.configure({**values, 'gyro_bias': [0.1, 0.0, 0.0]}, {'gyro_bias'})
    assert servo.corrects_omega
    expected = MetriplecticLaw(servo.inertia, 0.1).torque(np.array(w3) - [0.1, 0.0, 0.0])
    np.testing.assert_allclose(servo.on_sample(s3, 'body', w3, now=0.2).torque, expected,
                               rtol=1e-15)


def test_exact_resend_gets_same_torque_other_duplicates_none():
    servo = pipeline()
    first = servo.on_sample(5 * MS, 'body', OMEGA, now=0.0)
    again = servo.on_sample(5 * MS, 'body', OMEGA, now=0.1)
    assert again.action is Action.RESEND and again.torque == first.torque
    other = servo.on_sample(5 * MS, 'body', (0.3, -0.2, 0.6), now=0.2)
    assert other.action is Action.REJECT and other.cause is Rejection.DUPLICATE_STAMP
    assert servo.guard.counts[Rejection.DUPLICATE_STAMP] == 2  # the resend is counted too


@pytest.mark.parametrize('stamp, frame, omega, cause', [
    (2 * MS, 'imu', OMEGA, Rejection.WRONG_FRAME),
    (2 * MS, 'body', (float('nan'), 0.0, 0.0), Rejection.NON_FINITE),
    (2 * MS, 'body', (0.0, 101.0, 0.0), Rejection.ABSURD_RATE),
    (0, 'body', OMEGA, Rejection.ZERO_STAMP),
    (MS // 2, 'body', OMEGA, Rejection.OUT_OF_ORDER),
])
def test_rejected_sample_gets_no_torque_one_log_per_cause(stamp, frame, omega, cause):
    servo = pipeline()
    servo.on_sample(MS, 'body', OMEGA, now=0.0)
    first = servo.on_sample(stamp, frame, omega, now=1.0)
    assert first.action is Action.REJECT and first.cause is cause and first.torque is None
    assert cause.value in first.log and repr(frame) in first.log
    assert servo.on_sample(stamp, frame, omega, now=1.0 + LOG_PERIOD / 2).log is None
    assert servo.on_sample(stamp, frame, omega, now=2.0 + LOG_PERIOD).log is not None
    other = Rejection.WRONG_FRAME if cause is not Rejection.WRONG_FRAME else \
        Rejection.NON_FINITE
    bad = ('imu', OMEGA) if other is Rejection.WRONG_FRAME else ('body', (np.inf, 0.0, 0.0))
    assert servo.on_sample(9 * MS, *bad, now=2.0 + LOG_PERIOD).log is not None
    assert servo.guard.counts[cause] == 3


def test_malformed_bytes_get_no_torque_counted_logged_once():
    servo = pipeline()
    first = servo.on_malformed('9 bytes, not plain CDR', now=1.0)
    assert first.action is Action.REJECT and first.torque is None
    assert first.cause is Rejection.MALFORMED
    assert first.log == 'imu rejected (malformed): 9 bytes, not plain CDR; 1 so far'
    assert servo.on_malformed('again', now=1.0 + LOG_PERIOD / 2).log is None
    assert servo.on_malformed('later', now=2.0 + LOG_PERIOD).log.endswith('; 3 so far')
    assert servo.guard.counts[Rejection.MALFORMED] == 3
    values = dict(servo.diagnostics(3.0 + LOG_PERIOD)[2])
    assert values['rejected malformed'] == '3'
    assert servo.on_sample(MS, 'body', OMEGA, now=3.0).action is Action.PUBLISH


def test_watchdog_zeroes_once_per_silence_then_new_stream():
    servo = pipeline(imu_timeout=0.5, lowpass_cutoff_hz=5.0)
    servo.on_sample(7_000 * MS, 'body', OMEGA, now=10.0)
    assert servo.poll(10.4) is None
    zero = servo.poll(10.6)
    assert zero.action is Action.ZERO and zero.torque == (0.0, 0.0, 0.0) and 'no imu' in zero.log
    assert servo.poll(11.0) is None and servo.torque == (0.0, 0.0, 0.0)
    assert servo.watchdog.state is WatchdogState.TIMED_OUT
    restarted = servo.on_sample(0, 'body', OMEGA, now=12.0)  # a restarted simulator: stamp 0
    assert restarted.action is Action.PUBLISH
    # the low-pass forgot its state: the first sample of the stream passes unfiltered
    np.testing.assert_allclose(restarted.torque, MetriplecticLaw(servo.inertia, 0.1).torque(
        np.array(OMEGA)), rtol=1e-15)


def test_rest_bias_gives_zero_then_subtracts_the_sensor_mean():
    mount = [0.0, 0.0, np.sin(np.pi / 4), np.cos(np.pi / 4)]  # 90° about z
    servo = pipeline(estimate_bias_at_rest=True, rest_bias_samples=4, sensor_to_body=mount,
                     imu_frame_id='imu')
    rest = [(0.01, -0.02, 0.005), (0.012, -0.018, 0.004), (0.008, -0.022, 0.006),
            (0.01, -0.02, 0.005)]
    logs = []
    for k, omega in enumerate(rest):
        reply = servo.on_sample((k + 1) * MS, 'imu', omega, now=0.0)
        assert reply.action is Action.PUBLISH and reply.torque == (0.0, 0.0, 0.0)
        logs.append(reply.log)
    assert logs[:3] == [None] * 3 and 'gyro bias estimated' in logs[3]
    bias = np.mean(rest, axis=0)
    np.testing.assert_allclose(servo.bias, bias, rtol=1e-15)
    reply = servo.on_sample(5 * MS, 'imu', OMEGA, now=0.0)
    body = np.array([-(OMEGA[1] - bias[1]), OMEGA[0] - bias[0], OMEGA[2] - bias[2]])
    np.testing.assert_allclose(reply.torque, MetriplecticLaw(servo.inertia, 0.1).torque(body),
                               rtol=1e-12, atol=1e-16)


def test_shaping_runs_slew_then_norm_limit_then_the_hold():
    servo = pipeline(slew_rate_limit=0.5, torque_limit=0.01, energy_conserving_hold=True,
                     hold_period=0.1, hold_step=0.05)
    law = MetriplecticLaw(servo.inertia, 0.1)
    previous = None
    for k, (stamp, omega) in enumerate(samples(6)):
        stamp *= 10  # 10 ms apart
        reply = servo.on_sample(stamp, 'body', omega, now=0.01 * k)
        dt = 0.0 if k == 0 else 0.01
        shaped = limit_slew(law.torque(np.array(omega)), previous, 0.5, dt)
        shaped, _ = limit_norm(shaped, 0.01)
        shaped = energy_conserving_torque(servo.inertia.angular_momentum(np.array(omega)),
                                          shaped, servo.inertia, 0.1, 0.05)
        np.testing.assert_array_equal(reply.torque, shaped)
        previous = np.array(reply.torque)
    assert np.linalg.norm(previous) <= 0.01 * (1 + 1e-12)


def test_diagnostics_show_latency_only_when_clocks_agree():
    servo = pipeline()
    wall = 1_797_000_000 * 10**9
    servo.on_sample(MS, 'body', OMEGA, now=0.0, received_ns=MS + 2 * MS)
    servo.on_sample(2 * MS, 'body', OMEGA, now=0.0, received_ns=2 * MS + 4 * MS)
    _, _, values = servo.diagnostics(1.0)
    assert float(dict(values)['latency mean [s]']) == pytest.approx(3e-3)
    assert float(dict(values)['latency max [s]']) == pytest.approx(4e-3)
    servo.on_sample(3 * MS, 'body', OMEGA, now=1.5, received_ns=wall)  # sim stamps, wall clock
    _, _, values = servo.diagnostics(2.0)
    assert dict(values)['latency mean [s]'].startswith('n/a (stamps are 1.797e+09 s off')
    assert float(dict(values)['input rate [Hz]']) == 1.0
    _, _, values = servo.diagnostics(3.0)  # an empty window
    assert dict(values)['latency max [s]'] == 'n/a'
