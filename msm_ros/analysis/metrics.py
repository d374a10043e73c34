# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""What a recording says about the MSM: invariants, alignment, gap decay, energy drift.

:func:`time_series` gives per IMU sample (body frame, SI units) L = σω, H (eq. H.rigidbody.L),
|L|², the Casimir and the free energy F (eq. free.energy.F.rigidbody), the angles to the
principal axes, τ·ω and the energy drift; :func:`analyze` summarizes them (the gap decay against
its linear rate), :func:`command_gaps` finds the intervals stepped without a command.
Definitions: docs/recording-analysis.md (Inside the analysis).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from msm_ros.bag.cdr import ImuSeries, JointSeries, WrenchSeries
from msm_ros.law.casimir import Casimir, ConstantCasimir, free_energy_multiplier, selected_sets
from msm_ros.law.convergence import casimir_deficit, fit_decay, settling_time
from msm_ros.law.metriplectic import MetriplecticLaw
from msm_ros.physics.rigid_body import InertiaTensor
from msm_ros.typing import Array
from msm_ros.units import NS_PER_S

__all__ = ['TimeSeries', 'Analysis', 'CommandGaps', 'time_series', 'analyze', 'match_stamps',
           'utilisation', 'command_gaps', 'REALTIME_GAP_SAMPLES', 'HOLE_PERIODS']

#: Relative gap window of the decay fit: below the top the linearization holds, above the
#: bottom the gap is well clear of float64 round-off in |L|² and 2H·I_t.
GAP_FIT_WINDOW = (1e-12, 1e-3)
#: realtime runs: the fewest consecutive IMU samples without a command that make a gap.
REALTIME_GAP_SAMPLES = 3
#: A step between two recorded IMU samples longer than this many periods (the median step) is a
#: hole: samples the recording lost (a logger that did not keep up), not a step of the body.
HOLE_PERIODS = 1.5


def match_stamps(a: NDArray[np.int64],
                 b: NDArray[np.int64]) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """Indices (ia, ib) of samples with equal stamps (first occurrence of repeats)."""
    _, ia, ib = np.intersect1d(a, b, assume_unique=False, return_indices=True)
    return ia, ib


@dataclass(frozen=True)
class TimeSeries:
    """Per-sample quantities.

    Shapes (N,) or (N, 3); ``time`` in s since the first sample (stamped ``start_stamp`` s);
    ``torque``/``power`` NaN where no wrench has the stamp.
    """

    start_stamp: float
    inertia: InertiaTensor
    time: Array
    angular_velocity: Array
    angular_momentum: Array
    energy: Array
    momentum_norm_sq: Array
    casimir: Array
    free_energy: Array
    axis_angles: Array
    torque: Array
    power: Array
    relative_energy_drift: Array

    def columns(self) -> dict[str, Array]:
        """Named 1-D columns (angles in degrees, one per axis L(1), L(2), L(3)) for a CSV file."""
        out = {'t_s': self.time}
        for name, block in (('omega', self.angular_velocity), ('L', self.angular_momentum),
                            ('tau', self.torque)):
            for k, component in enumerate('xyz'):
                out[f'{name}_{component}'] = block[:, k]
        out.update(H_J=self.energy, L2=self.momentum_norm_sq, casimir=self.casimir,
                   free_energy=self.free_energy)
        for axis in self.inertia.paper_axes:  # L(1) → angle_L1_deg
            out[f'angle_{axis.key}_deg'] = np.degrees(self.axis_angles[:, axis.index])
        out.update(power_W=self.power, relative_H_drift=self.relative_energy_drift)
        return out


#: The Casimir reported without the controller's: G = L²/2 (s·(N·m·s)²).
HALF_SQUARE = ConstantCasimir(0.5)


def time_series(imu: ImuSeries, wrench: WrenchSeries | None,
                inertia: InertiaTensor, *, casimir: Casimir = HALF_SQUARE) -> TimeSeries:
    """The time series of a recording.

    Repeated IMU stamps (a lockstep handshake re-sends the first sample) are kept once, in stamp
    order. ``casimir``: the controller's form (``MetriplecticLaw.form``), for the Casimir and
    free-energy columns.
    """
    stamps, first = np.unique(imu.stamp_ns, return_index=True)
    omega = imu.angular_velocity[first]
    momentum = inertia.angular_momentum(omega)
    energy = np.asarray(inertia.hamiltonian(momentum), dtype=np.float64)  # (N,) J
    norm_sq = np.einsum('ij,ij->i', momentum, momentum)
    value = casimir.value(norm_sq)  # G = 2kC(L²), s·(N·m·s)²
    free: Array = energy + free_energy_multiplier(casimir, inertia.principal_moments) * value
    torque = np.full_like(omega, np.nan)
    if wrench is not None:
        ia, ib = match_stamps(stamps, wrench.stamp_ns)
        torque[ia] = wrench.torque[ib]
    return TimeSeries(
        start_stamp=stamps[0] / NS_PER_S if stamps.size else 0.0, inertia=inertia,
        time=(stamps - stamps[:1]) / NS_PER_S, angular_velocity=omega, angular_momentum=momentum,
        energy=energy,
        momentum_norm_sq=norm_sq, casimir=value, free_energy=free,
        axis_angles=inertia.axis_angles(momentum),
        torque=torque, power=np.einsum('ij,ij->i', torque, omega),
        relative_energy_drift=(energy - energy[0]) / energy[0] if energy.size else energy)


@dataclass(frozen=True)
class Analysis:
    """The summary of a recording (SI units, angles in degrees, rates in s⁻¹).

    Times are seconds since the first IMU sample, whose header stamp is ``start_stamp`` s. Per-axis
    figures map the paper's L(1), L(2), L(3) (major first) to their values; ``target_axis`` is the
    name of the axis the gain selects, ``target_role`` its role (None for a non-constant Casimir,
    ``casimir_form``). ``*_casimir`` is G = 2kC(L²), s·(N·m·s)², and ``*_free_energy`` F = H +
    ζ_G·G, J, at both ends; ``free_energy_rise`` the largest increase of F between two samples (0
    when monotone); ``selected_sets`` the candidate end states at the mean H
    (:func:`~msm_ros.law.casimir.selected_sets`), and for an attracting polhode its |L|
    (``selected_momentum_norm``, N·m·s) and the final relative miss (``selected_momentum_error``).
    """

    samples: int
    start_stamp: float
    final_time: float
    final_angular_momentum: list[float]
    final_momentum_norm: float
    initial_energy: float
    final_energy: float
    principal_moments: dict[str, float]
    final_axis_angles_deg: dict[str, float]
    target_axis: str | None
    target_role: str | None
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
    casimir_form: str
    initial_casimir: float
    final_casimir: float
    initial_free_energy: float
    final_free_energy: float
    free_energy_rise: float
    selected_sets: list[dict[str, Any]]
    selected_momentum_norm: float | None
    selected_momentum_error: float | None

    def as_dict(self) -> dict[str, Any]:
        """The fields as a JSON-ready dict."""
        return asdict(self)


def analyze(series: TimeSeries, law: MetriplecticLaw, *,
            tolerance_deg: float = 1.0) -> Analysis:
    """Summarize ``series`` for the controller's ``law``.

    A constant gain's sign picks the target axis, a sign change of 2kC' an attracting polhode;
    ``free_energy_rise`` is the largest increase of F between two samples, J (0: monotone).
    """
    if series.time.size < 2:
        raise ValueError(f'need at least 2 IMU samples to analyse, got {series.time.size}')
    inertia = law.inertia
    t, energy = series.time, series.energy
    target = law.target
    angles = np.degrees(series.axis_angles)
    fit = settle_1 = settle_01 = alignment = reached = None
    aligned_norm = law.target_momentum_norm(float(np.mean(energy)))
    predicted = None if aligned_norm is None else law.decay_rate(aligned_norm)
    if target is not None:
        alignment = float(angles[-1, target.index])
        reached = alignment < tolerance_deg
        settle_1 = settling_time(t, angles[:, target.index], 1.0)
        settle_01 = settling_time(t, angles[:, target.index], 0.1)
        low, high = GAP_FIT_WINDOW
        fit = fit_decay(t, casimir_deficit(series.angular_momentum, inertia, target.index),
                        upper=high, lower=low)
    drift_rate = float(energy[-1] - energy[0]) / float(t[-1] - t[0])  # mean ΔH/Δt, J/s
    power = series.power[np.isfinite(series.power)]
    free = series.free_energy
    sets = selected_sets(law.form, float(np.mean(energy)), inertia.principal_moments)
    polhodes = [s for s in sets if s.kind == 'polhode' and s.stability == 'attracting']
    final_norm = float(np.sqrt(series.momentum_norm_sq[-1]))
    chosen = min(polhodes, key=lambda s: abs(s.momentum_norm - final_norm), default=None)
    return Analysis(
        samples=int(t.size), start_stamp=float(series.start_stamp), final_time=float(t[-1]),
        final_angular_momentum=series.angular_momentum[-1].tolist(),
        final_momentum_norm=float(np.sqrt(series.momentum_norm_sq[-1])),
        initial_energy=float(energy[0]), final_energy=float(energy[-1]),
        principal_moments=inertia.by_paper_axis(inertia.principal_moments),
        final_axis_angles_deg=inertia.by_paper_axis(angles[-1]),
        target_axis=None if target is None else target.name,
        target_role=None if target is None else target.role,
        target_moment=None if target is None else target.moment,
        alignment_deg=alignment, tolerance_deg=tolerance_deg, target_reached=reached,
        convergence_time_1deg=settle_1, convergence_time_0p1deg=settle_01,
        measured_gap_decay_rate=None if fit is None else fit.rate,
        predicted_gap_decay_rate=predicted,
        gap_fit_window=None if fit is None else [fit.start, fit.end],
        energy_drift_rate=drift_rate,
        relative_energy_drift_rate=drift_rate / float(energy[0]),
        final_relative_energy_drift=float(series.relative_energy_drift[-1]),
        max_abs_power=float(np.max(np.abs(power))) if power.size else None,
        torque_samples=int(power.size), casimir_form=law.form.form,
        initial_casimir=float(series.casimir[0]), final_casimir=float(series.casimir[-1]),
        initial_free_energy=float(free[0]), final_free_energy=float(free[-1]),
        free_energy_rise=float(max(np.max(np.diff(free)), 0.0)),
        selected_sets=[{'kind': s.kind, 'stability': s.stability,
                        'momentum_norm': s.momentum_norm} for s in sets],
        selected_momentum_norm=None if chosen is None else chosen.momentum_norm,
        selected_momentum_error=None if chosen is None else
        abs(final_norm - chosen.momentum_norm) / chosen.momentum_norm)


def utilisation(commands: JointSeries, limits: Sequence[float]) -> Array:
    """max_i |u_i|/ℓ_i per sample of the allocator's commands.

    1 where its common factor saturated the sample (one limit, or one per joint).
    """
    bounds = np.broadcast_to(np.asarray(limits, dtype=float), (len(commands.names),))
    peak: Array = np.max(np.abs(commands.effort) / bounds, axis=1, initial=0.0)
    return peak


@dataclass(frozen=True)
class CommandGaps:
    """The intervals of sim time stepped without a command (module docstring).

    ``count`` gaps, ``samples`` IMU samples without a command of their stamp in them, ``total_s``
    and ``longest_s`` their sim-time lengths, s; ``intervals`` [start, end] of each, s since the
    first IMU sample; ``min_samples`` the shortest run counted as a gap; ``holes`` the places
    where IMU samples are missing from the recording (a gap ends at one).
    """

    count: int
    samples: int
    total_s: float
    longest_s: float
    intervals: list[list[float]]
    min_samples: int
    holes: int

    def as_dict(self) -> dict[str, Any]:
        """The fields as a JSON-ready dict."""
        return asdict(self)


def command_gaps(imu_stamp_ns: NDArray[np.int64], command_stamp_ns: NDArray[np.int64], *,
                 min_samples: int = 1) -> CommandGaps:
    """The command gaps of a recording.

    IMU stamps (ns; re-sends of a sample counted once) and the stamps of the commands the simulator
    took (``wrench``, ns). Only stepped samples count (the last one is not stepped); a run of fewer
    than ``min_samples`` (≥ 1) consecutive samples without a command is no gap. Where the
    recording lost IMU samples (a step longer than :data:`HOLE_PERIODS` periods, the median step)
    nothing is known: a sample's step across the hole counts one period, and its gap ends there.

    Raises:
        ValueError: ``min_samples`` < 1.
    """
    if min_samples < 1:
        raise ValueError(f'min_samples must be >= 1, got {min_samples}')
    stamps = np.unique(np.asarray(imu_stamp_ns, dtype=np.int64))
    steps = np.diff(stamps)  # each stepped sample's, to the next sample recorded
    period = np.int64(np.median(steps)) if steps.size else np.int64(0)
    hole = steps > HOLE_PERIODS * period
    missing = ~np.isin(stamps[:-1], command_stamp_ns)  # per stepped sample
    joined = missing[:-1] & missing[1:] & ~hole[:-1]  # sample i + 1 goes on sample i's run
    starts = np.flatnonzero(missing & ~np.insert(joined, 0, False))
    ends = np.flatnonzero(missing & ~np.append(joined, False)) + 1  # run [s, e)
    keep = ends - starts >= min_samples
    starts, ends = starts[keep], ends[keep]
    spans = np.concatenate(([0], np.cumsum(np.where(hole, period, steps))))  # ns
    lengths_ns = spans[ends] - spans[starts]
    since_ns = stamps[starts] - stamps[:1]  # since the first sample
    lengths = lengths_ns / NS_PER_S
    return CommandGaps(count=int(starts.size), samples=int(np.sum(ends - starts)),
                       total_s=float(np.sum(lengths)),
                       longest_s=float(np.max(lengths, initial=0.0)),
                       intervals=np.column_stack((since_ns / NS_PER_S,
                                                  (since_ns + lengths_ns) / NS_PER_S)).tolist(),
                       min_samples=min_samples, holes=int(np.count_nonzero(hole)))
