# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The float fast path (fixed-point Gauss–Legendre, quaternion Magnus) equals the numpy path."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from msm_ros.law.metriplectic import MetriplecticLaw
from msm_ros.physics.attitude import compose, compose_batch, magnus_quaternion, magnus_quaternions
from msm_ros.physics.integrators import GaussLegendre
from msm_ros.physics.plant import HeldTorqueField, RigidBodyBatch, RigidBodyPlant
from msm_ros.physics.rigid_body import InertiaTensor

PAPER = InertiaTensor.from_values([10.0, 5.0, 1.0])
TILTED = InertiaTensor.from_values([[4.0, 0.3, -0.2], [0.3, 2.0, 0.1], [-0.2, 0.1, 1.0]])


class NumpyOnly:
    """The same field without ``evaluate``: forces the numpy/Newton path."""

    def __init__(self, field: HeldTorqueField) -> None:
        self.field = field

    def __call__(self, y):
        return self.field(y)

    def jacobian(self, y):
        return self.field.jacobian(y)


def _states(count: int, seed: int) -> list[tuple[np.ndarray, np.ndarray]]:
    rng = np.random.default_rng(seed)
    return [(rng.normal(size=3), 0.01 * rng.normal(size=3)) for _ in range(count)]


@pytest.mark.parametrize('inertia', [PAPER, TILTED], ids=['diagonal', 'full'])
@pytest.mark.parametrize('stages', [1, 2, 3])
def test_fixed_point_step_equals_newton_step_to_round_off(inertia, stages):
    method = GaussLegendre(stages)
    for momentum, torque in _states(20, seed=stages):
        field = HeldTorqueField(inertia, torque)
        reference = method.step(field, momentum, 0.1)
        fast = method.step_floats(field, tuple(momentum.tolist()), 0.1)
        # each solver stops within tolerance (1e-15) × state scale of the exact stages
        bound = 2.0 * method.tolerance * np.max(np.abs(momentum))
        assert np.max(np.abs(np.array(fast.y) - reference.y)) <= bound
        assert np.max(np.abs(np.array(fast.stages) - reference.stages)) <= bound


def test_predicted_start_converges_to_the_same_step():
    method, h = GaussLegendre(2), 0.1
    field = HeldTorqueField(PAPER, np.array([1e-3, -2e-3, 5e-4]))
    first = method.step_floats(field, (1.0, 0.1, 0.1), h)
    cold = method.step_floats(field, first.y, h)
    warm = method.step_floats(field, first.y, h, method.predict(first.stage_derivatives, h))
    assert np.allclose(warm.y, cold.y, rtol=0.0, atol=1e-16)
    # the prediction is the continued collocation polynomial: close to the solved stages
    predicted = np.array(method.predict(first.stage_derivatives, h))
    solved = np.array(warm.stages) - np.array(first.y)
    assert np.max(np.abs(predicted - solved)) < 1e-3 * np.max(np.abs(solved))


def test_fixed_point_hands_a_non_contracting_step_to_newton(monkeypatch):
    method = GaussLegendre(2)
    field = HeldTorqueField(PAPER, np.zeros(3))
    momentum = np.array([3.0, 2.0, 1.0])  # h‖J‖ > 1: fixed point diverges, Newton does not
    reference = method.step(field, momentum, 1.0)
    newton_calls = []
    newton = GaussLegendre.step
    monkeypatch.setattr(GaussLegendre, 'step',
                        lambda self, *args: newton_calls.append(args) or newton(self, *args))
    fast = method.step_floats(field, tuple(momentum.tolist()), 1.0)
    assert len(newton_calls) == 1
    assert np.array_equal(np.array(fast.y), reference.y)
    assert field.inertia.hamiltonian(np.array(fast.y)) == pytest.approx(
        field.inertia.hamiltonian(momentum), rel=1e-14)


def test_magnus_quaternion_is_scipys_rotation_vector_exponential():
    rng = np.random.default_rng(3)
    for scale in (1e-9, 1e-5, 1e-3, 0.3, 2.0):  # both sides of the small-angle series
        w1, w2 = scale * rng.normal(size=3), scale * rng.normal(size=3)
        h = 0.7
        theta = 0.5 * h * (w1 + w2) + np.sqrt(3.0) / 12.0 * h * h * np.cross(w1, w2)
        expected = Rotation.from_rotvec(theta).as_quat()
        assert np.allclose(magnus_quaternion(w1, w2, h), expected, rtol=0.0, atol=2e-16)
        assert np.allclose(Rotation.from_quat(magnus_quaternion(w1, w2, h)).as_quat(), expected,
                           rtol=0.0, atol=2e-16)


def test_compose_is_scipy_composition():
    p, q = Rotation.random(2, random_state=4)
    expected = (p * q).as_quat()
    got = np.array(compose(tuple(p.as_quat()), tuple(q.as_quat())))
    assert np.allclose(got * np.sign(got[3] * expected[3]), expected, rtol=0.0, atol=1e-15)


def test_fast_path_tracks_numpy_and_keeps_the_energy_audit():
    fast = RigidBodyPlant(PAPER, np.array([1.0, 0.1, 0.1]), 0.05)
    reference = RigidBodyPlant(PAPER, np.array([1.0, 0.1, 0.1]), 0.05)
    for _ in range(200):
        fast.advance(MetriplecticLaw(PAPER, 0.1).torque(fast.angular_velocity), 0.1)
        torque = MetriplecticLaw(PAPER, 0.1).torque(reference.angular_velocity)
        reference.integrate(NumpyOnly(HeldTorqueField(PAPER, torque)), 0.1, torque)
    assert np.allclose(fast.momentum, reference.momentum, rtol=0.0, atol=1e-14)
    assert np.allclose(fast.quaternion, reference.quaternion, rtol=0.0, atol=1e-13)
    audit = fast.energy - fast.initial_energy - fast.servo_work
    assert abs(audit) <= 1e-15
    assert fast.energy != pytest.approx(fast.initial_energy, abs=1e-9)  # the held torque did work


def test_attitude_property_round_trips_the_quaternion():
    plant = RigidBodyPlant(PAPER, np.array([1.0, 0.1, 0.1]), 0.1)
    rotation = Rotation.from_rotvec([0.3, -0.2, 0.1])
    plant.attitude = rotation
    assert np.allclose(plant.quaternion, rotation.as_quat(), rtol=0.0, atol=1e-16)
    plant.advance(np.zeros(3), 0.1)
    omega = plant.inertia.angular_velocity(np.array([1.0, 0.1, 0.1]))
    turned = rotation.inv() * plant.attitude
    assert np.linalg.norm(turned.as_rotvec()) == pytest.approx(0.1 * np.linalg.norm(omega),
                                                               rel=1e-2)


def test_free_body_h_stays_at_round_off_over_many_fast_steps():
    # a stage solve stopped short of round-off drifts H by ~1e-18 J per step (2e-14 here)
    plant = RigidBodyPlant(PAPER, np.array([1.0, 0.1, 0.1]), 0.1)
    zero = np.zeros(3)
    for _ in range(20_000):
        plant.advance(zero, 0.1)
    assert abs(plant.energy - plant.initial_energy) <= 4e-15
    assert plant.time == pytest.approx(2000.0)


# -- batches: the kernel on B rows is the one-body step, row by row ---------------------------
def _batch_states(count: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    return (np.array([10.0, 5.0, 1.0]) * rng.uniform(0.5, 1.5, (count, 3)),
            rng.normal(size=(count, 3)), 0.01 * rng.normal(size=(count, 3)))


@pytest.mark.parametrize('stages', [1, 2, 3])
def test_batch_step_is_each_row_s_float_step_bit_for_bit(stages):
    method, h = GaussLegendre(stages), 0.1
    moments, momentum, torque = _batch_states(40, seed=stages)
    field = HeldTorqueField(InertiaTensor.principal(moments), torque)
    first = method.step_batch(field, momentum, h)
    second = method.step_batch(field, first.y, h, first.stage_derivatives)
    for b in range(40):
        one = HeldTorqueField(InertiaTensor.from_values(moments[b]), torque[b])
        cold = method.step_floats(one, tuple(momentum[b].tolist()), h)
        warm = method.step_floats(one, cold.y, h, method.predict(cold.stage_derivatives, h))
        assert first.y[b].tolist() == list(cold.y)
        assert first.stages[b].tolist() == [list(s) for s in cold.stages]
        assert second.y[b].tolist() == list(warm.y)


def test_batch_step_hands_only_non_contracting_rows_to_newton(monkeypatch):
    method = GaussLegendre(2)
    field = HeldTorqueField(InertiaTensor.principal([[10.0, 5.0, 1.0]] * 3), np.zeros((3, 3)))
    momentum = np.array([[0.1, 0.1, 0.1], [3.0, 2.0, 1.0], [0.2, -0.1, 0.1]])
    newton_rows = []
    newton = GaussLegendre.step
    monkeypatch.setattr(GaussLegendre, 'step', lambda self, f, y, h, *rest: newton_rows.append(
        y.tolist()) or newton(self, f, y, h, *rest))
    batch = method.step_batch(field, momentum, 1.0)  # h‖J‖ > 1 for row 1 only
    assert newton_rows == [[3.0, 2.0, 1.0]]
    assert batch.y[1].tolist() == newton(method, HeldTorqueField(PAPER, np.zeros(3)),
                                         momentum[1], 1.0).y.tolist()
    for b in (0, 2):
        one = method.step_floats(HeldTorqueField(PAPER, np.zeros(3)),
                                 tuple(momentum[b].tolist()), 1.0)
        assert batch.y[b].tolist() == list(one.y)


def test_batch_plant_is_each_body_s_plant_bit_for_bit():
    moments, momentum, torque = _batch_states(12, seed=9)
    batch = RigidBodyBatch(InertiaTensor.principal(moments), momentum, 0.05, attitude=True)
    plants = [RigidBodyPlant(InertiaTensor.from_values(moments[b]), momentum[b], 0.05)
              for b in range(12)]
    for k in range(30):  # periods of 2 substeps; the torque changes every period
        held = torque * np.cos(0.3 * k)
        batch.advance(held, 0.1)
        for b, plant in enumerate(plants):
            plant.advance(held[b], 0.1)
    for b, plant in enumerate(plants):
        assert batch.momentum[b].tolist() == plant.momentum.tolist()
        assert batch.quaternion[b].tolist() == list(plant.quaternion)
    assert not np.allclose(batch.quaternion, [0.0, 0.0, 0.0, 1.0])


def test_batch_magnus_and_composition_are_the_float_ones():
    rng = np.random.default_rng(2)
    w1, w2 = rng.normal(size=(50, 3)), rng.normal(size=(50, 3))
    w2[0] = w1[0] = 1e-7  # the series branch
    batch = magnus_quaternions(w1, w2, 0.1)
    for b in range(50):
        assert np.allclose(batch[b], magnus_quaternion(w1[b], w2[b], 0.1), rtol=0.0,
                           atol=2e-16)
    p = Rotation.random(50, random_state=1).as_quat()
    q = Rotation.random(50, random_state=2).as_quat()
    composed = compose_batch(p, q)
    for b in range(50):
        assert composed[b].tolist() == list(compose(tuple(p[b]), tuple(q[b])))
