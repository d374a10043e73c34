# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The gyro between the body and the MSM: mounting, bias, low-pass filter, and a gyro model.

Frames: ``body`` is the frame of σ and of the torque (eq. tau.servo.L); ``sensor`` is the
IMU's own frame. ``sensor_to_body`` is the rotation R with ω_body = R ω_sensor (quaternion
x, y, z, w, as in geometry_msgs and scipy); a bias b is subtracted in the sensor frame,
ω_body = R (ω_meas − b). The controller side (:class:`Mounting`, :class:`RestBiasEstimator`,
:class:`LowPass`) runs per sample on 3×3 matrices prepared at start-up; the simulator side
(:class:`GyroModel`, :class:`DelayLine`) turns the plant's exact ω into what a gyro publishes.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence
from dataclasses import KW_ONLY, dataclass, field
from typing import Generic, TypeVar

import numpy as np
from numpy.typing import ArrayLike
from scipy.spatial.transform import Rotation

from msm_ros.errors import ConfigError
from msm_ros.physics.rigid_body import InertiaTensor, matvec
from msm_ros.typing import Array

__all__ = ['quaternion', 'Mounting', 'RestBiasEstimator', 'LowPass', 'lowpass_phase_lag',
           'lowpass_delay', 'GyroModel', 'DelayLine']

T = TypeVar('T')


def quaternion(values: Sequence[float]) -> Rotation:
    """A rotation from a quaternion (x, y, z, w); it is normalized, zero or NaN rejected."""
    quat = np.asarray(values, dtype=float).ravel()
    if quat.size != 4 or not np.all(np.isfinite(quat)):
        raise ConfigError(f'quaternion needs 4 finite numbers (x, y, z, w), got {list(values)}')
    if np.linalg.norm(quat) < 1e-9:
        raise ConfigError(f'quaternion must not be zero, got {quat.tolist()}')
    return Rotation.from_quat(quat)


@dataclass(frozen=True)
class Mounting:
    """How the IMU sits on the body: ω_body = R (ω_sensor − bias).

    Attributes:
        rotation: R, sensor → body.
        matrix: R as a 3×3 matrix (what the per-sample path uses).
        identity: True when R is the identity (the per-sample rotation is skipped).
    """

    rotation: Rotation
    matrix: Array
    identity: bool

    @classmethod
    def from_quaternion(cls, values: Sequence[float]) -> Mounting:
        """The mounting of a quaternion x, y, z, w."""
        rotation = quaternion(values)
        matrix = rotation.as_matrix()
        matrix.setflags(write=False)
        return cls(rotation, matrix, bool(rotation.magnitude() < 1e-12))

    @classmethod
    def from_quaternions(cls, values: ArrayLike) -> Mounting:
        """The mountings of B bodies from quaternions (B, 4) (x, y, z, w).

        ``matrix`` is then (B, 3, 3); :meth:`to_body` and :meth:`to_sensor` then take vectors
        (B, 3), row b for body b.
        """
        quats = np.asarray(values, dtype=float)
        if quats.ndim != 2 or quats.shape[1] != 4 or not np.all(np.isfinite(quats)):
            raise ConfigError(f'quaternions need shape (B, 4) of finite numbers, got shape '
                              f'{quats.shape}')
        if np.any(np.linalg.norm(quats, axis=1) < 1e-9):
            raise ConfigError('quaternion must not be zero')
        rotation = Rotation.from_quat(quats)
        matrix = rotation.as_matrix()
        matrix.setflags(write=False)
        return cls(rotation, matrix, bool(np.all(rotation.magnitude() < 1e-12)))

    def to_body(self, omega_sensor: Array) -> Array:
        """Rotate a sensor-frame vector into the body frame."""
        if self.identity:
            return omega_sensor
        return matvec(self.matrix, omega_sensor)  # not matmul: the same bits on every CPU

    def to_sensor(self, omega_body: Array) -> Array:
        """Rotate a body-frame vector into the sensor frame (the gyro model's view)."""
        if self.identity:
            return omega_body
        return matvec(np.swapaxes(self.matrix, -1, -2), omega_body)  # Rᵀω

    def inertia_in_body(self, sigma: InertiaTensor, frame: str) -> InertiaTensor:
        """σ in the body frame from σ given in ``frame`` ('body' or 'sensor').

        σ_body = R σ_sensor Rᵀ; its principal axes are then computed by
        :meth:`InertiaTensor.from_values` in the body frame.
        """
        if frame == 'body' or self.identity:
            return sigma
        if frame != 'sensor':
            raise ConfigError(f"inertia_frame must be 'body' or 'sensor', got {frame!r}")
        return InertiaTensor.from_values(self.matrix @ sigma.matrix @ self.matrix.T)


@dataclass
class RestBiasEstimator:
    """Mean of ``samples`` raw gyro readings (sensor frame, rad/s) taken while at rest.

    At rest the true ω is zero, so the mean is the bias; its standard error is
    σ_noise / √samples per axis.
    """

    samples: int
    _sum: Array = field(default_factory=lambda: np.zeros(3))
    _count: int = 0

    def add(self, omega_sensor: Array) -> Array | None:
        """Take one reading; returns the bias estimate once ``samples`` were taken."""
        self._sum += omega_sensor
        self._count += 1
        return self._sum / self._count if self._count >= self.samples else None

    @property
    def count(self) -> int:
        """Samples averaged so far."""
        return self._count


class LowPass:
    """First-order low-pass y += α (x − y), α = 1 − exp(−2π f_c Δt), on each axis.

    Δt is the actual interval between sample stamps, so the cutoff f_c (Hz) holds for
    any IMU rate (50 Hz … 2 kHz) and for irregular samples. ``cutoff`` 0 disables it.

    Phase lag: at a signal frequency f well below the sample rate the filter behaves like
    1/(1 + s/(2π f_c)): lag arctan(f/f_c), i.e. a delay of ≈ 1/(2π f_c) s, which is
    f_s/(2π f_c) control periods at control rate f_s (e.g. f_c = 5 Hz at 100 Hz: 32 ms,
    3.2 periods). See :func:`lowpass_phase_lag` for the exact value of the sampled filter.
    The body ω turns in the body frame at the precession frequency, so a lagged ω̂ makes
    τ·ω ≠ 0: the filter costs energy conservation in proportion to that lag.
    """

    def __init__(self, cutoff: float = 0.0) -> None:
        self.cutoff = float(cutoff)
        self.state: Array | None = None

    def reset(self) -> None:
        """Forget the filter state (the next sample passes unfiltered)."""
        self.state = None

    def __call__(self, x: Array, dt: float) -> Array:
        """Filter x over ``dt`` s since the previous sample."""
        if self.cutoff <= 0.0:
            return x
        if self.state is None or dt <= 0.0:
            self.state = x.copy()
        else:
            alpha = 1.0 - math.exp(-2.0 * math.pi * self.cutoff * dt)
            self.state = self.state + alpha * (x - self.state)
        return self.state


def lowpass_phase_lag(frequency: float, cutoff: float, sample_period: float) -> float:
    """Phase lag (rad) of :class:`LowPass` at ``frequency`` Hz, sampled every ``sample_period`` s.

    H(z) = α / (1 − (1 − α) z⁻¹) at z = exp(i 2π f T); the sample-and-hold delay that
    follows is not included.
    """
    alpha = 1.0 - math.exp(-2.0 * math.pi * cutoff * sample_period)
    z = np.exp(-1j * 2.0 * math.pi * frequency * sample_period)
    return float(-np.angle(alpha / (1.0 - (1.0 - alpha) * z)))


def lowpass_delay(cutoff: float) -> float:
    """Low-frequency delay 1/(2π f_c), s, of :class:`LowPass`; 0 when it is off."""
    return 1.0 / (2.0 * math.pi * cutoff) if cutoff > 0.0 else 0.0


@dataclass
class GyroModel:
    """What a real gyro reports for the true body ω (simulator side), in the sensor frame.

    ω_meas = Q(Rᵀ ω_body + bias + n), n ~ N(0, noise_std²) per axis, Q rounding to
    multiples of ``quantization`` (rad/s per LSB; 0 = off); with probability
    ``dropout_probability`` the sample is lost (None).
    """

    mounting: Mounting
    _: KW_ONLY  # the error model's options
    noise_std: float = 0.0
    bias: Array = field(default_factory=lambda: np.zeros(3))
    quantization: float = 0.0
    dropout_probability: float = 0.0
    rng: np.random.Generator = field(default_factory=np.random.default_rng)

    @property
    def exact(self) -> bool:
        """True when the model passes ω through unchanged (the default)."""
        return (self.mounting.identity and self.noise_std == 0.0 and not np.any(self.bias)
                and self.quantization == 0.0 and self.dropout_probability == 0.0)

    def measure(self, omega_body: Array) -> Array | None:
        """What the gyro reports for the body ω, rad/s, sensor frame; None when dropped."""
        if self.dropout_probability and self.rng.random() < self.dropout_probability:
            return None
        noise = self.rng.normal(0.0, self.noise_std, 3) if self.noise_std else None
        return self.corrupt(omega_body, noise)

    def corrupt(self, omega_body: Array, noise: Array | None = None) -> Array:
        """Q(Rᵀω + bias + noise), rad/s, sensor frame, for given noise draws (rad/s).

        The deterministic part of :meth:`measure`. For B bodies (a batch ``mounting`` of
        :meth:`Mounting.from_quaternions`, ``bias`` (B, 3)) ω and the noise are (B, 3):
        the campaign draws each body's noise from its own generator, as :meth:`measure`
        draws it (``rng.normal(0, noise_std, 3)`` per sample).
        """
        omega = self.mounting.to_sensor(omega_body) + self.bias
        if noise is not None:
            omega = omega + noise
        if self.quantization:
            omega = np.round(omega / self.quantization) * self.quantization
        return omega


class DelayLine(Generic[T]):
    """A fixed delay of ``length`` samples: push one item, get the one pushed ``length`` ago.

    Models transport latency quantized to the IMU sample period; length 0 passes through.
    """

    def __init__(self, length: int) -> None:
        self.length = length
        self._items: deque[T] = deque()

    def push(self, item: T) -> T | None:
        """Put ``item`` in; return the one that comes out, or None while filling."""
        if self.length == 0:
            return item
        self._items.append(item)
        return self._items.popleft() if len(self._items) > self.length else None
