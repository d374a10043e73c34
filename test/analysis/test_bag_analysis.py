# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""msm_analyze on recordings whose answers the test works out on its own."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from scipy.integrate import solve_ivp

from msm_ros.apps.analyze import main
from msm_ros.bag.cdr import decode_imu, decode_wrench_stamped
from msm_ros.bag.reader import read_bag
from msm_ros.bag.writer import BagWriter
from support.bags import MOMENTS, PERIOD, trajectory, write_recording
from support.paths import executable


def analyse(bag: Path, out: Path, *extra: str) -> dict:
    assert main([str(bag), '--output', str(out), '--inertia', *map(str, MOMENTS), *extra]) == 0
    return json.loads((out / 'summary.json').read_text())


def first_time_staying_below(t, values, threshold):
    above = [k for k, v in enumerate(values) if v >= threshold]
    return t[above[-1] + 1] if above else t[0]


@pytest.fixture(scope='module')
def major(tmp_path_factory):
    t, momentum = trajectory([1.0, 0.03, 0.03], 0.1, 700.0)
    bag = write_recording(tmp_path_factory.mktemp('major') / 'major.mcap', t, momentum, 0.1)
    return t, momentum, bag


def test_summary_matches_state_convergence_and_decay_worked_here(major, tmp_path):
    t, momentum, bag = major
    summary = analyse(bag, tmp_path, '--gain', '0.1', '--no-plots')
    np.testing.assert_allclose(summary['final_angular_momentum'], momentum[-1], rtol=1e-12)
    # Alignment with the major axis, straight from L: cos θ = |L1| / |L|.
    angle = np.degrees(np.arccos(np.abs(momentum[:, 0]) / np.linalg.norm(momentum, axis=1)))
    assert summary['target_reached'] is True
    assert summary['convergence_time_1deg'] == pytest.approx(
        first_time_staying_below(t, angle, 1.0))
    assert summary['convergence_time_0p1deg'] == pytest.approx(
        first_time_staying_below(t, angle, 0.1))
    # The linear prediction as the issue states it, r = g ω_f² [(I1−I2)/I2 + (I1−I3)/I3].
    energy = 0.5 * np.sum(momentum[0] ** 2 / MOMENTS)
    omega_f2 = 2.0 * energy / MOMENTS[0]
    r = 0.1 * omega_f2 * ((MOMENTS[0] - MOMENTS[1]) / MOMENTS[1]
                          + (MOMENTS[0] - MOMENTS[2]) / MOMENTS[2])
    assert summary['predicted_gap_decay_rate'] == pytest.approx(r, rel=1e-6)
    assert summary['measured_gap_decay_rate'] == pytest.approx(r, rel=0.03)
    assert abs(summary['relative_energy_drift_rate']) < 1e-9  # the continuous law keeps H
    assert summary['max_abs_power'] < 1e-15


def test_minor_axis_gap_decays_at_the_derived_rate(tmp_path):
    gain = -0.02
    t, momentum = trajectory([0.03, 0.03, 1.0], gain, 500.0)
    bag = write_recording(tmp_path / 'minor.mcap', t, momentum, gain)
    summary = analyse(bag, tmp_path / 'out', '--gain', str(gain), '--no-plots')
    assert summary['target_axis'] == 'L(3)' and summary['target_reached'] is True
    # Gap fit done here: ln(|L|² − 2H·I3) against t over the linear regime.
    energy = 0.5 * np.sum(momentum ** 2 / MOMENTS, axis=1)
    gap = np.sum(momentum ** 2, axis=1) - 2.0 * energy * MOMENTS[2]
    window = (gap / (2.0 * energy * MOMENTS[2]) < 1e-3) & (t > 50.0)
    fitted = -np.polyfit(t[window], np.log(gap[window]), 1)[0]
    assert summary['measured_gap_decay_rate'] == pytest.approx(fitted, rel=0.02)
    assert summary['predicted_gap_decay_rate'] == pytest.approx(fitted, rel=0.03)


def test_outputs_are_the_json_the_csv_and_five_plots(major, tmp_path):
    _, momentum, bag = major
    summary = analyse(bag, tmp_path, '--gain', '0.1')
    for name in ('summary.json', 'timeseries.csv', 'momentum.png', 'phase_portrait.png',
                 'invariants.png', 'free_energy.png', 'power.png'):
        assert (tmp_path / name).stat().st_size > 0
    table = np.genfromtxt(tmp_path / 'timeseries.csv', delimiter=',', names=True)
    np.testing.assert_allclose(table['L_x'], momentum[:, 0], rtol=1e-12)
    # the angle columns name the paper's axes, major first: body x is L(1) (I = 10 kg·m²)
    angle = np.degrees(np.arccos(np.abs(momentum[:, 0]) / np.linalg.norm(momentum, axis=1)))
    np.testing.assert_allclose(table['angle_L1_deg'], angle, rtol=1e-9, atol=1e-9)
    assert [n for n in table.dtype.names if n.startswith('angle')] == [
        'angle_L1_deg', 'angle_L2_deg', 'angle_L3_deg']
    assert summary['samples'] == table.size


def test_without_csv_and_plots_only_the_json_is_written(major, tmp_path):
    _, momentum, bag = major
    lean = analyse(bag, tmp_path / 'lean', '--gain', '0.1', '--no-csv', '--no-plots')
    assert sorted(p.name for p in (tmp_path / 'lean').iterdir()) == ['summary.json']
    assert lean['samples'] == len(momentum)  # every sample, as in the full run's CSV


@pytest.mark.parametrize('damage', ['truncated', 'corrupted'])
def test_damaged_file_is_analysed_as_far_as_it_reads(major, tmp_path, capsys, damage):
    _, momentum, bag = major
    data = bytearray(bag.read_bytes())
    if damage == 'truncated':
        data = data[:len(data) // 2]
    else:  # flip bytes inside the third chunk: its CRC (or lz4 frame) no longer checks out
        with open(bag, 'rb') as f:
            chunk = make_reader(f).get_summary().chunk_indexes[2]
        middle = chunk.chunk_start_offset + chunk.chunk_length // 2
        data[middle:middle + 16] = bytes(b ^ 0xFF for b in data[middle:middle + 16])
    broken = tmp_path / f'{damage}.mcap'
    broken.write_bytes(bytes(data))
    summary = analyse(broken, tmp_path / 'out', '--gain', '0.1', '--no-plots')
    assert summary['complete'] is False and 'broke off after byte' in summary['damage'][0]
    assert 0 < summary['samples'] < len(momentum)
    np.testing.assert_allclose(summary['final_angular_momentum'],
                               momentum[summary['samples'] - 1], rtol=1e-12)
    assert 'warning' in capsys.readouterr().err


def test_a_corrupt_file_is_a_clear_error(tmp_path, capsys):
    junk = tmp_path / 'junk.mcap'
    junk.write_bytes(b'not an mcap file at all' * 10)
    assert main([str(junk), '--gain', '0.1', '-o', str(tmp_path)]) == 2
    assert 'invalid magic' in capsys.readouterr().err


def test_a_missing_topic_is_a_clear_error(major, tmp_path, capsys):
    _, _, bag = major
    assert main([str(bag), '--gain', '0.1', '--imu-topic', '/gyro', '-o', str(tmp_path)]) == 2
    assert "topic '/gyro' is not in" in capsys.readouterr().err


def test_a_topic_of_another_type_is_a_clear_error(major, tmp_path, capsys):
    _, _, bag = major
    assert main([str(bag), '--gain', '0.1', '--imu-topic', '/wrench', '-o',
                 str(tmp_path)]) == 2
    assert 'expected sensor_msgs/msg/Imu' in capsys.readouterr().err


@pytest.mark.dds
def test_replay_is_zero_on_clean_bag_and_finds_tampered_torque(tmp_path):
    bag = tmp_path / 'clean.mcap'
    subprocess.run([executable('msm_graph'), '--bag', str(bag), '--ros-args', '-p',
                    'simulator:duration:=3.0'], check=True, capture_output=True, timeout=120)
    clean = analyse(bag, tmp_path / 'clean', '--gain', '0.1', '--replay', '--no-plots')
    assert clean['replay']['matched'] == 31
    assert clean['replay']['max_abs_difference'] == 0.0

    with open(bag, 'rb') as stream, BagWriter(tmp_path / 'tampered.mcap') as writer:
        channels, wrenches = {}, 0
        for schema, channel, message in make_reader(stream).iter_messages():
            if channel.topic not in channels:
                channels[channel.topic] = writer.add_channel(channel.topic, schema.name)
            payload = message.data
            if channel.topic == '/wrench':
                wrenches += 1
                if wrenches == 11:
                    torque_z = np.frombuffer(payload[-8:])[0] + 1e-4
                    payload = payload[:-8] + np.float64(torque_z).tobytes()
            writer.write(channels[channel.topic], payload, message.log_time, message.log_time)
    result = analyse(tmp_path / 'tampered.mcap', tmp_path / 'tampered', '--gain', '0.1',
                     '--replay', '--no-plots')
    assert result['replay']['max_abs_difference'] == pytest.approx(1e-4, rel=1e-6)
    assert result['replay']['rms_difference'] == pytest.approx(1e-4 / np.sqrt(31), rel=1e-6)


def test_rosbag2_directory_written_by_rosbags_is_read(tmp_path):
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore
    store = get_typestore(Stores.ROS2_JAZZY)
    Imu, Header, Time = (store.types[n] for n in ('sensor_msgs/msg/Imu',
                                                  'std_msgs/msg/Header',
                                                  'builtin_interfaces/msg/Time'))
    Vector3, Quaternion = store.types['geometry_msgs/msg/Vector3'], \
        store.types['geometry_msgs/msg/Quaternion']
    zeros = np.zeros(9)
    with Writer(tmp_path / 'rosbag2_dir', version=9, storage_plugin=StoragePlugin.MCAP) as w:
        connection = w.add_connection('/imu', Imu.__msgtype__, typestore=store)
        for k in range(20):
            msg = Imu(Header(Time(k, 0), 'frame_' + 'x' * k), Quaternion(0.0, 0.0, 0.0, 1.0),
                      zeros, Vector3(float(k), 2.0, 3.0), zeros, Vector3(0.0, 0.0, 9.81),
                      zeros)
            w.write(connection, k, store.serialize_cdr(msg, Imu.__msgtype__))
    series = read_bag(tmp_path / 'rosbag2_dir').imu()
    np.testing.assert_array_equal(series.angular_velocity[:, 0], np.arange(20.0))
    np.testing.assert_array_equal(series.stamp_ns, np.arange(20) * 1_000_000_000)


@pytest.mark.parametrize('little_endian', [True, False], ids=['little', 'big'])
def test_vectorized_decode_equals_rosbags_deserialization(little_endian):
    from rosbags.typesys import Stores, get_typestore
    store = get_typestore(Stores.ROS2_JAZZY)
    T = store.types
    rng = np.random.default_rng(7)
    imus, wrenches = [], []
    for k in range(50):
        header = T['std_msgs/msg/Header'](T['builtin_interfaces/msg/Time'](k, 17 * k),
                                           'f' * int(rng.integers(0, 20)))
        v = [T['geometry_msgs/msg/Vector3'](*rng.normal(size=3)) for _ in range(4)]
        imus.append(store.serialize_cdr(T['sensor_msgs/msg/Imu'](
            header, T['geometry_msgs/msg/Quaternion'](*rng.normal(size=4)), rng.normal(size=9),
            v[0], rng.normal(size=9), v[1], rng.normal(size=9)), 'sensor_msgs/msg/Imu',
            little_endian=little_endian))
        wrenches.append(store.serialize_cdr(T['geometry_msgs/msg/WrenchStamped'](
            header, T['geometry_msgs/msg/Wrench'](v[2], v[3])),
            'geometry_msgs/msg/WrenchStamped', little_endian=little_endian))
    imu, wrench = decode_imu(imus), decode_wrench_stamped(wrenches)
    for k, raw in enumerate(imus):
        msg = store.deserialize_cdr(raw, 'sensor_msgs/msg/Imu')
        assert imu.stamp_ns[k] == msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
        q = msg.orientation
        np.testing.assert_array_equal(imu.orientation[k], [q.x, q.y, q.z, q.w])
        w, a = msg.angular_velocity, msg.linear_acceleration
        np.testing.assert_array_equal(imu.angular_velocity[k], [w.x, w.y, w.z])
        np.testing.assert_array_equal(imu.linear_acceleration[k], [a.x, a.y, a.z])
    for k, raw in enumerate(wrenches):
        msg = store.deserialize_cdr(raw, 'geometry_msgs/msg/WrenchStamped')
        f, tq = msg.wrench.force, msg.wrench.torque
        np.testing.assert_array_equal(wrench.force[k], [f.x, f.y, f.z])
        np.testing.assert_array_equal(wrench.torque[k], [tq.x, tq.y, tq.z])
    assert set(imu.frame_ids) <= {'f' * n for n in range(20)}


def test_plot_envelope_keeps_bin_extremes_ends_and_time_order():
    from msm_ros.analysis.plots import envelope
    rng = np.random.default_rng(3)
    n, bins = 10_003, 100
    time = np.cumsum(rng.uniform(0.5, 1.5, n))
    values = np.sin(time / 50.0) + rng.normal(0.0, 0.3, n)
    t, v = envelope(time, values, bins)
    assert t.size <= 2 * bins + n % bins + 2
    assert np.all(np.diff(t) > 0) and t[0] == time[0] and t[-1] == time[-1]
    width = n // bins
    for k in range(bins):  # each bin's extremes are drawn, at their own times
        block = slice(k * width, (k + 1) * width)
        for i in (np.argmin(values[block]), np.argmax(values[block])):
            j = k * width + i
            assert np.any((t == time[j]) & (v == values[j]))
    short = time[:150], values[:150]
    assert all(np.array_equal(a, b) for a, b in zip(envelope(*short, bins), short, strict=True))


def test_outputs_report_the_casimir_and_a_monotone_free_energy(tmp_path):
    # 2kC' = a·tanh((R − L²)/W), R = 0.6², W = 2·0.6·0.1: worked out here, from the paper's
    # L(0) = (1, .1, .1), |L| relaxes to 0.6 at the same H (H = 0.056 J)
    a, R, W = 1.0, 0.36, 0.12

    def rhs(_, L):
        w = L / MOMENTS
        return np.cross(L, w) + a * np.tanh((R - L @ L) / W) * ((w @ w) * L - (w @ L) * w)
    t = np.arange(0.0, 200.0 + PERIOD / 2, PERIOD)
    momentum = solve_ivp(rhs, (0.0, t[-1]), [1.0, 0.1, 0.1], t_eval=t, method='DOP853',
                         rtol=1e-12, atol=1e-14).y.T
    bag = write_recording(tmp_path / 'tanh.mcap', t, momentum, 0.0)  # wrench unused here
    summary = analyse(bag, tmp_path / 'out', '--gain', str(a), '--no-plots', '--param',
                      'casimir=tanh', '--param', 'casimir_reference_momentum=0.6',
                      '--param', 'casimir_width=0.1')
    table = np.genfromtxt(tmp_path / 'out' / 'timeseries.csv', delimiter=',', names=True)
    x = np.sum(momentum ** 2, axis=1)
    log_cosh = lambda v: np.log(np.cosh(v))  # noqa: E731 - small arguments here
    casimir = a * W * (log_cosh(R / W) - log_cosh((R - x) / W))
    energy = 0.5 * np.sum(momentum ** 2 / MOMENTS, axis=1)
    free = energy - casimir / (2.0 * MOMENTS.max() * a)  # ζ/(2k) = −1/(2·I_max·|a|)
    np.testing.assert_allclose(table['casimir'], casimir, rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(table['free_energy'], free, rtol=1e-9)
    drop = free[0] - free[-1]  # ζ < 0: F decreases, up to the integration's H round-off
    assert drop > 0.02 and np.all(np.diff(table['free_energy']) <= 1e-10 * drop)
    assert summary['free_energy_rise'] <= 1e-10 * drop
    assert summary['casimir_form'] == 'tanh' and summary['target_axis'] is None
    assert summary['selected_momentum_norm'] == pytest.approx(0.6)
    assert summary['selected_momentum_error'] < 1e-6
    assert summary['final_casimir'] > summary['initial_casimir']  # the entropy grows
    # the constant form reports G = gain·L² and F = H − L²/(2·I_max) for gain > 0
    t, momentum = trajectory([1.0, 0.1, 0.1], 0.1, 50.0)
    bag = write_recording(tmp_path / 'constant.mcap', t, momentum, 0.1)
    analyse(bag, tmp_path / 'constant', '--gain', '0.1', '--no-plots')
    table = np.genfromtxt(tmp_path / 'constant' / 'timeseries.csv', delimiter=',', names=True)
    x = np.sum(momentum ** 2, axis=1)
    np.testing.assert_allclose(table['casimir'], 0.1 * x, rtol=1e-12)
    np.testing.assert_allclose(table['free_energy'], 0.5 * np.sum(momentum ** 2 / MOMENTS, 1)
                               - x / 20.0, rtol=1e-9, atol=1e-15)
