"""What a recording says about the MSM: invariants, alignment, gap decay, energy drift.

Per IMU sample (body frame, SI units): L = σω, H = ½L·σ⁻¹L (eq. H.rigidbody.L), |L|², the
Casimir C(L²) (with the paper's constant 2kC' = gain, C is linear in L²; it is reported as
C = L²/2), the angle between L and each principal axis, the servo power τ·ω (zero for the
continuous law eq. tau.servo.L; the held torque of a sampled controller makes it small but
not zero) and the relative energy drift (H − H₀)/H₀.

Gap decay. At fixed H the target state has |L|² = 2H·I_t (I_t the target principal moment),
so the gap G = |2H·I_t − |L|²| measures the distance to the target. Linearizing eq. MPdotL
about L = L_t e_t, the Hamiltonian part moves the small transverse components l_k on the
ellipse Σ a_k l_k² = G with a_k = |I_t − I_k|/I_k (so G is its constant), while
dG/dt = −2|g|·|ω × L|² = −2|g|ω_f² Σ a_k² l_k², ω_f = L_t/I_t. Averaged over one precession
(⟨l_k²⟩ = G/(2a_k)) this gives dG/dt = −r·G with

    r = |g| ω_f² Σ_{k≠t} |I_t − I_k| / I_k,    ω_f² = 2H / I_t,

i.e. r = g ω_f² [(I₁−I₂)/I₂ + (I₁−I₃)/I₃] for the major axis I₁ (g > 0) and, for the minor
axis I₃ (g < 0), r = |g| ω_f² [(I₁−I₃)/I₁ + (I₂−I₃)/I₂]. The averaging needs r well below
the precession frequency, which holds for the paper's scenario (r ≈ 0.011 s⁻¹ vs ≈ 0.3
rad/s). :func:`analyze` compares it with the least-squares slope of ln G.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from numpy.typing import NDArray

from msm_ros.bag.cdr import ImuSeries, WrenchSeries
from msm_ros.physics.metriplectic import target_axis
from msm_ros.physics.rigid_body import InertiaTensor
from msm_ros.units import NS_PER_S

__all__ = ['TimeSeries', 'Analysis', 'time_series', 'analyze', 'predicted_gap_decay_rate',
           'settling_time', 'match_stamps']

Array = NDArray[np.float64]
#: Relative gap window of the decay fit: below the top the linearization holds, above the
#: bottom the gap is well clear of float64 round-off in |L|² and 2H·I_t.
GAP_FIT_WINDOW = (1e-12, 1e-3)


def match_stamps(a: NDArray[np.int64], b: NDArray[np.int64]) -> tuple[NDArray, NDArray]:
    """Indices (ia, ib) of samples with equal stamps (first occurrence of repeats)."""
    _, ia, ib = np.intersect1d(a, b, assume_unique=False, return_indices=True)
    return ia, ib


@dataclass(frozen=True)
class TimeSeries:
    """Per-sample quantities; shapes (N,) or (N, 3); ``time`` in s since the first sample
    (stamped ``start_stamp`` s); ``torque``/``power`` NaN where no wrench has the stamp."""

    start_stamp: float
    time: Array
    angular_velocity: Array
    angular_momentum: Array
    energy: Array
    momentum_norm_sq: Array
    casimir: Array
    axis_angles: Array
    torque: Array
    power: Array
    relative_energy_drift: Array

    def columns(self) -> dict[str, Array]:
        """Named 1-D columns (angles in degrees) for a CSV file."""
        out = {'t_s': self.time}
        for name, block in (('omega', self.angular_velocity), ('L', self.angular_momentum),
                            ('tau', self.torque)):
            for k, axis in enumerate('xyz'):
                out[f'{name}_{axis}'] = block[:, k]
        out.update(H_J=self.energy, L2=self.momentum_norm_sq, casimir=self.casimir)
        for k in range(3):
            out[f'angle_axis{k}_deg'] = np.degrees(self.axis_angles[:, k])
        out.update(power_W=self.power, relative_H_drift=self.relative_energy_drift)
        return out


def time_series(imu: ImuSeries, wrench: WrenchSeries | None,
                inertia: InertiaTensor) -> TimeSeries:
    """The time series of a recording; repeated IMU stamps (a lockstep handshake re-sends
    the first sample) are kept once, in stamp order."""
    stamps, first = np.unique(imu.stamp_ns, return_index=True)
    omega = imu.angular_velocity[first]
    momentum = inertia.angular_momentum(omega)
    energy = inertia.hamiltonian(momentum)
    norm_sq = np.einsum('ij,ij->i', momentum, momentum)
    torque = np.full_like(omega, np.nan)
    if wrench is not None:
        ia, ib = match_stamps(stamps, wrench.stamp_ns)
        torque[ia] = wrench.torque[ib]
    return TimeSeries(
        start_stamp=stamps[0] / NS_PER_S if stamps.size else 0.0,
        time=(stamps - stamps[:1]) / NS_PER_S, angular_velocity=omega, angular_momentum=momentum,
        energy=energy,
        momentum_norm_sq=norm_sq, casimir=0.5 * norm_sq,
        axis_angles=inertia.axis_angles(momentum),
        torque=torque, power=np.einsum('ij,ij->i', torque, omega),
        relative_energy_drift=(energy - energy[0]) / energy[0] if energy.size else energy)


def predicted_gap_decay_rate(inertia: InertiaTensor, gain: float, energy: float
                             ) -> float | None:
    """r = |g| ω_f² Σ_{k≠t} |I_t − I_k|/I_k (s⁻¹) near the target axis (module docstring)."""
    axis = target_axis(inertia, gain)
    if axis is None:
        return None
    moments = inertia.principal_moments
    target = moments[axis]
    others = np.delete(moments, axis)
    return float(abs(gain) * 2.0 * energy / target * np.sum(np.abs(target - others) / others))


def settling_time(time: Array, angle: Array, threshold: float) -> float | None:
    """The first time after which ``angle`` stays below ``threshold``; None if it ends above."""
    above = np.flatnonzero(angle >= threshold)
    if above.size == 0:
        return float(time[0])
    if above[-1] == angle.size - 1:
        return None
    return float(time[above[-1] + 1])


@dataclass(frozen=True)
class Analysis:
    """The summary of a recording (SI units, angles in degrees, rates in s⁻¹); times are
    seconds since the first IMU sample, whose header stamp is ``start_stamp`` s."""

    samples: int
    start_stamp: float
    final_time: float
    final_angular_momentum: list[float]
    final_momentum_norm: float
    initial_energy: float
    final_energy: float
    final_axis_angles_deg: list[float]
    target_axis: int | None
    target_moment: float | None
    alignment_deg: float | None
    tolerance_deg: float
    target_reached: bool | None
    convergence_time_1deg: float | None
    convergence_time_0p1deg: float | None
    measured_gap_decay_rate: float | None
    predicted_gap_decay_rate: float | None
    gap_fit_window: list[float] | None
    energy_drift_rate: float
    relative_energy_drift_rate: float
    final_relative_energy_drift: float
    max_abs_power: float | None
    torque_samples: int

    def as_dict(self) -> dict:
        return asdict(self)


def _slope(x: Array, y: Array) -> float:
    return float(np.polyfit(x, y, 1)[0])


def analyze(series: TimeSeries, inertia: InertiaTensor, gain: float,
            tolerance_deg: float = 1.0) -> Analysis:
    """Summarize ``series`` for a controller of ``gain`` (its sign picks the target axis)."""
    if series.time.size < 2:
        raise ValueError(f'need at least 2 IMU samples to analyse, got {series.time.size}')
    t, energy = series.time, series.energy
    axis = target_axis(inertia, gain)
    angles = np.degrees(series.axis_angles)
    target = measured = window = None
    settle_1 = settle_01 = alignment = reached = None
    predicted = predicted_gap_decay_rate(inertia, gain, float(np.mean(energy)))
    if axis is not None:
        target = float(inertia.principal_moments[axis])
        alignment = float(angles[-1, axis])
        reached = alignment < tolerance_deg
        settle_1 = settling_time(t, angles[:, axis], 1.0)
        settle_01 = settling_time(t, angles[:, axis], 0.1)
        scale = 2.0 * energy * target
        relative_gap = np.abs(scale - series.momentum_norm_sq) / scale
        low, high = GAP_FIT_WINDOW
        start = settling_time(t, relative_gap, high)  # from when the gap stays small
        inside = (t >= start) & (relative_gap > low) if start is not None else None
        if inside is not None and np.count_nonzero(inside) >= 10:
            measured = -_slope(t[inside], np.log(relative_gap[inside]))
            window = [float(t[inside][0]), float(t[inside][-1])]
    drift_rate = float(energy[-1] - energy[0]) / float(t[-1] - t[0])  # mean ΔH/Δt, J/s
    power = series.power[np.isfinite(series.power)]
    return Analysis(
        samples=int(t.size), start_stamp=float(series.start_stamp), final_time=float(t[-1]),
        final_angular_momentum=series.angular_momentum[-1].tolist(),
        final_momentum_norm=float(np.sqrt(series.momentum_norm_sq[-1])),
        initial_energy=float(energy[0]), final_energy=float(energy[-1]),
        final_axis_angles_deg=angles[-1].tolist(), target_axis=axis, target_moment=target,
        alignment_deg=alignment, tolerance_deg=tolerance_deg, target_reached=reached,
        convergence_time_1deg=settle_1, convergence_time_0p1deg=settle_01,
        measured_gap_decay_rate=measured, predicted_gap_decay_rate=predicted,
        gap_fit_window=window, energy_drift_rate=drift_rate,
        relative_energy_drift_rate=drift_rate / float(energy[0]),
        final_relative_energy_drift=float(series.relative_energy_drift[-1]),
        max_abs_power=float(np.max(np.abs(power))) if power.size else None,
        torque_samples=int(power.size))
