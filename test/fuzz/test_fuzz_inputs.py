# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Fuzzed inputs at every receiving end (property-based, hypothesis; profile in conftest).

For each receiving end of the graph: the controller's ``imu`` and ``imu/mag``
(:class:`ControllerCore` and the wire decoders), the simulator's ``wrench``,
``joint_commands`` and ``magnetorquer/dipole`` (:meth:`SimulatorCore.take_command` and the
decoders) and the allocator's ``wrench`` (:class:`AllocatorCore`), on arbitrary bytes and
on valid CDR with arbitrary values (NaN, ±inf, huge, subnormal, zero, wrong frame ids,
stamps going back): no exception escapes, every command produced is finite and within its
limit (``torque_limit``, ``dipole_limit``, ``actuator_limits``), and every input refused is
counted with a reason. The pure tests run many cases; one test per node feeds generated
garbage through its real rclpy subscription, in-process, with fewer cases.
"""

from __future__ import annotations

import math
import struct

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from msm_ros.allocator.core import AllocatorCore, Fault
from msm_ros.allocator.parameters import allocator_specs
from msm_ros.controller.core import Action, ControllerCore
from msm_ros.controller.field import FieldFault
from msm_ros.controller.parameters import controller_specs
from msm_ros.nodes import wire
from msm_ros.servo.spec import parse_parameters
from msm_ros.simulator.core import SimulatorCore
from msm_ros.simulator.parameters import simulator_specs
from support.fuzz import count_case

#: Relative slack on a limit: the scaling that enforces it rounds.
SLACK = 1e-9
SPECIAL = [0.0, -0.0, 5e-324, -5e-324, 2.2250738585072014e-308, 1e-300, 1e300, -1e300,
           1.7976931348623157e308, -1.7976931348623157e308, math.nan, math.inf, -math.inf]
#: Any float64 (NaN, ±inf, subnormals), with the special ones often.
anything = st.floats(allow_nan=True, allow_infinity=True, allow_subnormal=True) | \
    st.sampled_from(SPECIAL)
#: Plausible gyro rates, so that some samples are accepted.
rates = st.floats(-20.0, 20.0, allow_subnormal=True)
vector = st.tuples(anything | rates, anything | rates, anything | rates)
frames = st.sampled_from(['body', 'imu', '', 'Body', 'bödy', 'body ', 'base_link']) | \
    st.text(max_size=12).filter(lambda text: '\0' not in text)
#: Stamps a Time can carry (int32 s, uint32 ns), near one another so they also go back.
stamps = st.integers(-2 ** 31 * 10 ** 9, 2 ** 31 * 10 ** 9 - 1) | \
    st.integers(0, 40).map(lambda k: k * 100_000_000)
IMU = wire.ImuEncoder('body')


def _finite(values) -> bool:
    return all(math.isfinite(v) for v in values)


def _norm(values) -> float:
    return math.sqrt(sum(v * v for v in values))


def _limited(value: float, limit: float) -> bool:
    return not 0.0 < limit < math.inf or value <= limit * (1.0 + SLACK)


# -- the wire decoders ----------------------------------------------------------------------
DECODERS = [wire.ImuDecoder, wire.WrenchDecoder, wire.MagneticFieldDecoder,
            wire.Vector3StampedDecoder, wire.JointStateDecoder]


def _mutated(draw, good: bytes) -> bytes:
    """``good`` truncated, extended, with bytes overwritten, or as it is."""
    data = bytearray(good)
    for _ in range(draw(st.integers(0, 4))):
        kind = draw(st.sampled_from(['cut', 'grow', 'poke']))
        if kind == 'cut':
            data = data[:draw(st.integers(0, len(data)))]
        elif kind == 'grow':
            data += draw(st.binary(max_size=16))
        elif data:
            data[draw(st.integers(0, len(data) - 1))] = draw(st.integers(0, 255))
    return bytes(data)


@st.composite
def messages(draw) -> bytes:
    """Arbitrary bytes, or the CDR of one of the types with arbitrary values, mutated."""
    kind = draw(st.sampled_from(['bytes', 'imu', 'wrench', 'field', 'joints']))
    if kind == 'bytes':
        return draw(st.binary(max_size=400))
    frame, stamp = draw(frames), draw(stamps)
    if kind == 'imu':
        good = wire.ImuEncoder(frame).encode(stamp, draw(st.tuples(*[anything] * 4)),
                                             draw(vector), draw(vector))
    elif kind == 'wrench':
        good = wire.WrenchEncoder(frame).encode(stamp, *draw(vector))
    elif kind == 'field':
        good = wire.MagneticFieldEncoder(frame).encode(stamp, *draw(vector))
    else:
        names = draw(st.lists(frames, max_size=5))
        efforts = draw(st.lists(anything, min_size=len(names), max_size=len(names)))
        good = wire.JointCommandsEncoder(frame, names).encode(stamp, efforts)[1]
    return _mutated(draw, good)


@given(messages())
def test_every_decoder_decodes_or_raises_wire_error_on_any_bytes(raw) -> None:
    count_case('decoders on arbitrary bytes')
    for decoder in DECODERS:
        try:
            stamp, frame, *_ = decoder().decode(raw)
        except wire.WireError as err:
            assert str(err)  # a reason
            continue
        assert isinstance(stamp, int) and isinstance(frame, str)
        assert -2 ** 31 * 10 ** 9 <= stamp < 2 ** 31 * 10 ** 9


@given(stamps, frames, vector, st.sampled_from(['<', '>']))
def test_valid_cdr_with_any_values_decodes_to_those_values(stamp, frame, omega, order) -> None:
    """Either byte order, every value bit for bit (NaN payloads too)."""
    count_case('decoders on valid CDR')
    raw = IMU.encode(stamp, (0.0, 0.0, 0.0, 1.0), omega) if frame == 'body' else \
        wire.ImuEncoder(frame).encode(stamp, (0.0, 0.0, 0.0, 1.0), omega)
    if order == '>':  # the same message as a big-endian writer sends it
        raw = _big_endian_imu(raw)
    decoded = wire.ImuDecoder().decode(raw)
    assert decoded[:2] == (stamp, frame)
    assert struct.pack('<3d', *decoded[2:]) == struct.pack('<3d', *omega)


def _big_endian_imu(raw: bytes) -> bytes:
    sec, nanosec, length = struct.unpack_from('<iII', raw, 4)
    base = 4 + (12 + length + 7) // 8 * 8
    doubles = struct.unpack_from('<37d', raw, base)
    return (b'\x00\x00\x00\x00' + struct.pack('>iII', sec, nanosec, length)
            + raw[16:base] + struct.pack('>37d', *doubles))


# -- the controller: imu and imu/mag ---------------------------------------------------------
CONTROLLER_OPTIONS = st.fixed_dictionaries({
    'gain': st.floats(-10.0, 10.0),
    'torque_limit': st.sampled_from([0.0, 1e-3, 0.05, math.inf]),
    'slew_rate_limit': st.sampled_from([0.0, 0.5, math.inf]),
    'lowpass_cutoff_hz': st.sampled_from([0.0, 2.0]),
    'energy_conserving_hold': st.booleans(),
    'hold_period': st.sampled_from([0.0, 0.1]),
    'imu_frame_id': st.sampled_from(['body', 'imu', '']),
    'max_angular_rate': st.sampled_from([100.0, 1e4]),
    'gyro_bias': st.sampled_from([[0.0, 0.0, 0.0], [0.01, -0.02, 0.0]]),
})
#: One IMU arrival: raw bytes (a fuzzed message) or a decoded sample, and the time step.
samples = st.tuples(st.booleans(), messages(), stamps, frames, vector,
                    st.sampled_from([0.0, 0.01, 0.1, 2.0]))


def _feed_imu(pipeline: ControllerCore, arrival, now: float):
    """What ControllerNode._on_imu does with one arrival (decode or take as decoded)."""
    as_bytes, raw, stamp, frame, omega, _ = arrival
    if as_bytes:
        try:
            stamp, frame, *omega = wire.ImuDecoder().decode(raw)
        except wire.WireError as err:
            return pipeline.on_malformed(str(err), now=now)
    return pipeline.on_sample(stamp, frame, omega, now=now)


@given(CONTROLLER_OPTIONS, st.lists(samples, min_size=1, max_size=25))
def test_controller_torque_is_finite_limited_rejections_counted(options, arrivals) -> None:
    count_case('controller imu (torque)')
    values = parse_parameters(controller_specs(), options)
    pipeline = ControllerCore.from_parameters(values)
    limit, now = values['torque_limit'], 0.0
    for arrival in arrivals:
        now += arrival[-1]
        pipeline.poll(now)
        before = sum(pipeline.guard.counts.values())
        reply = _feed_imu(pipeline, arrival, now)
        counted = sum(pipeline.guard.counts.values()) - before
        if reply.action is Action.REJECT:
            assert reply.cause is not None and counted == 1
            assert pipeline.guard.counts[reply.cause] >= 1
        else:
            assert _finite(reply.torque) and _limited(_norm(reply.torque), limit)
            assert counted == (reply.action is Action.RESEND)  # a re-send is a duplicate
    assert pipeline.guard.accepted + sum(pipeline.guard.counts.values()) == len(arrivals)
    level, message, _ = pipeline.diagnostics(now)
    if sum(pipeline.guard.counts.values()):
        assert level > 0 and 'rejected' in message


MAG_OPTIONS = st.fixed_dictionaries({
    'actuation': st.just('magnetorquer'),
    'gain': st.floats(-10.0, 10.0),
    'dipole_limit': st.sampled_from([0.0, 1.0, 50.0, math.inf]),
    'bdot_gain': st.sampled_from([0.0, 1e4]),
    'energy_conserving_hold': st.booleans(),
    'imu_frame_id': st.sampled_from(['body', '']),
})
fields = st.tuples(*[anything | st.floats(-6e-5, 6e-5)] * 3)


@given(MAG_OPTIONS, st.lists(st.tuples(st.booleans(), samples, stamps, frames, fields),
                             min_size=1, max_size=25))
def test_controller_dipole_is_finite_limited_refusals_counted(options, arrivals) -> None:
    count_case('controller imu + imu/mag (dipole)')
    values = parse_parameters(controller_specs(), options)
    pipeline = ControllerCore.from_parameters(values)
    stage = pipeline.magnetorquer
    assert stage is not None
    limit, now = values['dipole_limit'], 0.0
    for field_first, arrival, stamp, frame, field in arrivals:
        now += arrival[-1]
        if field_first:
            before = sum(stage.counts.values())
            pipeline.on_field(stamp, frame, field, now=now)
            refused = sum(stage.counts.values()) - before
            assert refused in (0, 1)  # refused: one cause counted
            if not refused:
                assert stage.field == field and _finite(field)
        reply = _feed_imu(pipeline, arrival, now)
        if reply.action in (Action.PUBLISH, Action.RESEND):
            assert reply.dipole is not None and _finite(reply.dipole) and _finite(reply.torque)
            assert all(_limited(abs(m), limit) for m in reply.dipole)
    assert pipeline.guard.accepted + sum(pipeline.guard.counts.values()) == len(arrivals)


# -- the simulator: wrench, joint_commands, magnetorquer/dipole ------------------------------
SIMULATORS = {
    'wrench': {},
    'motors': {'joints': ['a', 'b', 'c', 'd'], 'actuator_limits': [0.2],
               'actuator_axes': [0.5, 0.0, 0.0, -0.5, 0.0, 0.5, 0.0, 0.5, 0.0, 0.0, 0.5,
                                 0.5]},
    'magnetorquer': {},
}
DECODER_OF = {'wrench': wire.WrenchDecoder, 'motors': wire.JointStateDecoder,
              'magnetorquer': wire.Vector3StampedDecoder}


def _simulated(actuation: str) -> SimulatorCore:
    values = parse_parameters(simulator_specs(), {'actuation': actuation,
                                                  **SIMULATORS[actuation]})
    body = SimulatorCore(values, lockstep=True)
    body.measure_field()  # the field of the current state, as the node does before imu
    return body


def _refusals(body: SimulatorCore) -> int:
    return body.rejected_frames + body.malformed + sum(body.command_faults.values())


def _take(body: SimulatorCore, decoder, raw: bytes):
    """What SimulatorNode._on_command does with one command sample."""
    try:
        _, frame, *values = decoder.decode(raw)
    except wire.WireError as err:
        return body.malformed_command(str(err))
    return body.take_command(frame, values)


@st.composite
def commands(draw, actuation: str) -> bytes:
    """The CDR of a command of ``actuation`` with any values, mutated, or any bytes."""
    if draw(st.integers(0, 4)) == 0:
        return draw(messages())
    frame = draw(st.sampled_from(['body', 'body']) | frames)
    if actuation == 'wrench':
        good = wire.WrenchEncoder(frame).encode(draw(stamps), *draw(vector))
    elif actuation == 'magnetorquer':
        good = wire.Vector3StampedEncoder(frame).encode(draw(stamps), *draw(vector))
    else:
        joints = SIMULATORS['motors']['joints']
        names = draw(st.sampled_from([[], joints, joints[::-1], ['a', 'a', 'b', 'c'],
                                      joints[:3]]) | st.lists(frames, max_size=5))
        count = draw(st.sampled_from([len(names), 4, 3, 0]))
        efforts = draw(st.lists(anything | st.floats(-1.0, 1.0), min_size=count,
                                max_size=count))
        if len(names) == count:
            good = wire.JointCommandsEncoder(frame, names).encode(draw(stamps), efforts)[1]
        else:  # a JointState whose effort count differs from its names
            good = _with_efforts(frame, names, efforts)
    return _mutated(draw, good) if draw(st.integers(0, 3)) == 0 else good


def _with_efforts(frame: str, names, efforts) -> bytes:
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState
    msg = JointState()
    msg.header.frame_id = frame
    msg.name = list(names)
    msg.effort = [float(v) for v in efforts]
    return serialize_message(msg)


@pytest.mark.parametrize('actuation', sorted(SIMULATORS))
def test_simulator_command_is_finite_torque_or_counted_refusal(actuation) -> None:
    limit = None
    if actuation == 'motors':  # τ = A clip(u): |τ| ≤ Σ |A_i| ℓ_i
        axes = np.array(SIMULATORS['motors']['actuator_axes']).reshape(3, -1)
        limit = float(np.linalg.norm(axes, axis=0).sum() * 0.2)

    @given(st.lists(commands(actuation), min_size=1, max_size=10))
    def run(raws) -> None:
        count_case(f'simulator {actuation}')
        body = _simulated(actuation)
        decoder = DECODER_OF[actuation]()
        for raw in raws:
            before = _refusals(body)
            torque, reason = _take(body, decoder, raw)
            if torque is None:
                assert reason and _refusals(body) == before + 1, reason
            else:
                assert _finite(torque) and _refusals(body) == before
                assert limit is None or _norm(torque) <= limit * (1.0 + SLACK)
        report = body.report(body.summary(), _lockstep())
        assert report['malformed_wrenches'] == body.malformed

    run()


def _lockstep():
    from msm_ros.simulator.lockstep import Lockstep
    return Lockstep(1.0, now=0.0)


# -- the allocator: wrench -----------------------------------------------------------------
ALLOCATORS = st.sampled_from([
    {},
    {'joints': ['a', 'b', 'c', 'd'], 'actuator_limits': [0.2, 0.1, 0.3, 0.05],
     'actuator_axes': [0.5, 0.0, 0.0, -0.5, 0.0, 0.5, 0.0, 0.5, 0.0, 0.0, 0.5, 0.5]},
    {'joints': ['a', 'b'], 'actuator_limits': [1e-3], 'actuator_axes': [1e-3, 0, 0, 1e-3,
                                                                         0, 0]},
])


@given(ALLOCATORS, st.lists(st.tuples(frames | st.just('body'), vector,
                                      st.lists(st.booleans(), min_size=4, max_size=4)),
                            min_size=1, max_size=20))
def test_allocator_commands_are_finite_limited_faults_counted(config, wrenches) -> None:
    count_case('allocator wrench')
    values = parse_parameters(allocator_specs(), config)
    stage = AllocatorCore(values)
    limits = stage.config.actuators.limits
    for frame, torque, mask in wrenches:
        available = mask[:len(stage.joints)]
        proposed = {**values, 'available': available}
        if stage.check(proposed) is None:
            stage.configure(proposed)
        before = sum(stage.counts.values())
        reply = stage.on_wrench(frame, torque, now=0.0)
        if reply.fault is not None:
            assert sum(stage.counts.values()) == before + 1
        else:
            assert sum(stage.counts.values()) == before
        if reply.fault is Fault.WRONG_FRAME:
            assert reply.commands is None
            continue
        commands = np.array(reply.commands)
        assert np.all(np.isfinite(commands)), (torque, commands)
        assert np.all(np.abs(commands) <= limits * (1.0 + SLACK)), (torque, commands)
        if reply.fault is not None:  # a non-finite torque or no actuator: zero commands
            assert not np.any(commands)
    stage.diagnostics(1.0)


# -- through the real rclpy subscriptions, in-process ------------------------------------------
pytest_dds = pytest.mark.dds


def _spin_for(executor, predicate, timeout: float = 10.0) -> bool:
    from msm_ros.nodes.runtime import spin_until
    return spin_until(executor, predicate, timeout)


class _Publisher:
    """A peer node publishing serialized messages (``bytes``) on one topic, reliable."""

    def __init__(self, context, node, message_type, topic: str) -> None:
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        self.peer = rclpy.create_node('fuzz_peer', context=context)
        self.pub = self.peer.create_publisher(
            message_type, topic, QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(node)
        assert _spin_for(self.executor, lambda: self.pub.get_subscription_count() > 0, 30.0)

    def send(self, raws, counted, timeout: float = 10.0) -> bool:
        """Publish ``raws``; spin until ``counted()`` says all were taken."""
        for raw in raws:
            self.pub.publish(raw)
        return _spin_for(self.executor, counted, timeout)

    def close(self) -> None:
        self.executor.shutdown()
        self.peer.destroy_node()


#: Cases through DDS: a fifth of the profile's (each case up to 8 messages).
NODE_CASES = settings(max_examples=max(10, settings.default.max_examples // 5))


@pytest_dds
def test_controller_node_survives_and_counts_fuzzed_imu_bytes(context) -> None:
    from rclpy.parameter import Parameter
    from sensor_msgs.msg import Imu

    from msm_ros.nodes.controller import ControllerNode
    node = ControllerNode(context=context, parameter_overrides=[
        Parameter('imu_qos_reliability', value='reliable'),
        Parameter('imu_qos_depth', value=100), Parameter('torque_limit', value=0.05),
        Parameter('imu_timeout', value=60.0)])
    peer = _Publisher(context, node, Imu, 'imu')
    answers: list[bytes] = []
    node.wrench_pub.publish = answers.append  # what the node would put on wrench
    guard = node.core.guard

    @NODE_CASES
    @given(st.lists(messages(), min_size=1, max_size=8))
    def run(raws) -> None:
        count_case('controller node, imu bytes')
        seen = guard.accepted + sum(guard.counts.values())
        assert peer.send(raws, lambda: guard.accepted + sum(guard.counts.values())
                         >= seen + len(raws))
        assert guard.accepted + sum(guard.counts.values()) == seen + len(raws)

    try:
        run()
    finally:
        peer.close()
    assert node.context.ok()
    for raw in answers:  # every wrench published: body frame, finite, limited
        _, frame, *torque = wire.WrenchDecoder().decode(raw)
        assert frame == 'body' and _finite(torque) and _limited(_norm(torque), 0.05)


@pytest_dds
def test_simulator_node_survives_and_counts_fuzzed_wrenches(context) -> None:
    from geometry_msgs.msg import WrenchStamped
    from rclpy.parameter import Parameter

    from msm_ros.nodes.simulator import SimulatorNode
    node = SimulatorNode(context=context, log_summary=False, parameter_overrides=[
        Parameter('lockstep_timeout', value=60.0)])
    peer = _Publisher(context, node, WrenchStamped, 'wrench')
    body, lockstep = node.core, node.lockstep
    decoder = wire.WrenchDecoder()

    def outcome(raw: bytes) -> str:
        try:
            _, frame, *torque = decoder.decode(raw)
        except wire.WireError:
            return 'refused'
        return 'taken' if frame == 'body' and _finite(torque) else 'refused'

    @NODE_CASES
    @given(st.lists(commands('wrench'), min_size=1, max_size=8))
    def run(raws) -> None:
        count_case('simulator node, wrench bytes')
        refused = sum(outcome(raw) == 'refused' for raw in raws)
        taken = len(raws) - refused
        before = (_refusals(body), lockstep.stale, body.steps)
        assert peer.send(raws, lambda: (_refusals(body) - before[0] + lockstep.stale
                                        - before[1] + body.steps - before[2]) >= len(raws))
        assert _refusals(body) == before[0] + refused
        assert lockstep.stale - before[1] + body.steps - before[2] == taken

    try:
        run()
    finally:
        peer.close()


@pytest_dds
def test_allocator_node_survives_and_counts_fuzzed_wrenches(context) -> None:
    from geometry_msgs.msg import WrenchStamped

    from msm_ros.nodes.allocator import AllocatorNode
    node = AllocatorNode(context=context)
    peer = _Publisher(context, node, WrenchStamped, 'wrench')
    stage = node.core
    published: list[bytes] = []
    node.commands_pub.publish = published.append
    replies: list = []
    on_wrench, malformed = stage.on_wrench, stage.malformed

    def recording(method):
        def call(*args, **kwargs):
            reply = method(*args, **kwargs)
            replies.append(reply)
            return reply
        return call

    stage.on_wrench, stage.malformed = recording(on_wrench), recording(malformed)

    @NODE_CASES
    @given(st.lists(commands('wrench'), min_size=1, max_size=8))
    def run(raws) -> None:
        count_case('allocator node, wrench bytes')
        seen = len(replies)
        assert peer.send(raws, lambda: len(replies) >= seen + len(raws))

    try:
        run()
    finally:
        peer.close()
    faults = [reply.fault for reply in replies if reply.fault is not None]
    assert sum(stage.counts.values()) == len(faults)  # every fault counted
    assert len(published) == sum(reply.commands is not None for reply in replies)
    for raw in published:
        (count,) = struct.unpack_from('<I', raw, 12)
        values = struct.unpack_from(f"<{count}d", raw, 20)
        assert _finite(values) and all(abs(u) <= 1.0 * (1 + SLACK) for u in values)


# -- regressions: the bugs these tests found ---------------------------------------------------
def test_huge_finite_wrench_gets_finite_saturated_commands() -> None:
    """A⁺τ overflowed for |τ| ~ 1e308 with axes < 1 N·m per unit: the common factor was 0
    and the commands NaN."""
    stage = AllocatorCore(parse_parameters(allocator_specs(), {
        'joints': ['a', 'b', 'c', 'd'], 'actuator_limits': [0.2, 0.1, 0.3, 0.05],
        'actuator_axes': [0.5, 0.0, 0.0, -0.5, 0.0, 0.5, 0.0, 0.5, 0.0, 0.0, 0.5, 0.5]}))
    reply = stage.on_wrench('body', (8.98846567431158e307, 0.0, 0.0), now=0.0)
    commands = np.array(reply.commands)
    assert reply.fault is None and np.all(np.isfinite(commands)) and np.any(commands)
    assert np.all(np.abs(commands) <= stage.config.actuators.limits)
    assert 0.0 < reply.allocation.saturation < 1e-300
    ordinary = stage.on_wrench('body', (1.0, 0.0, 0.0), now=0.0)  # same direction, saturated
    np.testing.assert_allclose(commands, ordinary.commands, rtol=1e-12)


def test_non_finite_wrench_is_a_counted_simulator_refusal() -> None:
    body = _simulated('wrench')
    torque, reason = body.take_command('body', (math.nan, 0.0, 0.0))
    assert torque is None and 'non-finite' in reason
    report = body.report(body.summary(), _lockstep())
    assert report['rejected_commands']['non_finite'] == 1


def test_failed_hold_prediction_publishes_limited_torque_counted() -> None:
    """gain 3 s, ω = (0, 3, 3) rad/s, hold 0.1 s: the Gauss–Legendre prediction of the hold
    does not converge; the IntegrationError used to escape the pipeline (and the node)."""
    values = parse_parameters(controller_specs(), {
        'gain': 3.0, 'energy_conserving_hold': True, 'hold_period': 0.1,
        'torque_limit': 1e3})
    pipeline = ControllerCore.from_parameters(values)
    reply = pipeline.on_sample(0, 'body', (0.0, 3.0, 3.0), now=0.0)
    assert reply.action is Action.PUBLISH and 'hold skipped' in reply.log
    assert reply.torque == pytest.approx(pipeline.law.torque_floats((0.0, 3.0, 3.0)))
    assert pipeline.hold_failures == 1
    _, _, diagnostics = pipeline.diagnostics(1.0)
    assert ('hold prediction failures', '1') in diagnostics


def test_a_bdot_dipole_that_overflows_is_zero_and_counted() -> None:
    values = parse_parameters(controller_specs(), {'actuation': 'magnetorquer',
                                                   'bdot_gain': 1e4})
    pipeline = ControllerCore.from_parameters(values)
    pipeline.on_field(0, 'body', (0.0, 0.0, 0.0), now=0.0)
    pipeline.on_field(1, 'body', (1e300, 0.0, 0.0), now=0.0)  # dB/dt = 1e309 T/s
    reply = pipeline.on_sample(0, 'body', (0.1, 0.2, 0.3), now=0.0)
    assert reply.dipole == (0.0, 0.0, 0.0) and _finite(reply.torque)
    assert pipeline.magnetorquer.counts[FieldFault.NON_FINITE] == 1
    # a finite dipole (1e305 A·m²) whose torque m × B overflows: zero too
    pipeline.on_field(2, 'body', (0.0, 1e292, 0.0), now=0.0)
    pipeline.on_field(3, 'body', (1e292, 0.0, 0.0), now=0.0)
    reply = pipeline.on_sample(1, 'body', (0.1, 0.2, 0.3), now=0.0)
    assert reply.dipole == (0.0, 0.0, 0.0) and _finite(reply.torque)
    assert pipeline.magnetorquer.counts[FieldFault.NON_FINITE] == 2
