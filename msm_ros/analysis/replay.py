# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Replay a recording through the controller's own pipeline and compare torques bit for bit.

:func:`replay` feeds the recorded IMU samples (and a magnetorquer run's field) to a
:class:`~msm_ros.controller.core.ControllerCore` with the run's recorded parameters
(:func:`recorded_parameters`), the log times (ns) as its clock, and compares each stamp's first
answer with the recorded wrench (and dipole). How records apply, and the limits:
docs/recording-analysis.md (Inside the analysis).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from msm_ros.bag.cdr import ImuSeries, VectorSeries, WrenchSeries, decode_string
from msm_ros.controller.core import ControllerCore
from msm_ros.controller.parameters import check_controller, controller_specs
from msm_ros.errors import ConfigError
from msm_ros.servo.spec import parameters_from_json, parse_parameters
from msm_ros.units import NS_PER_S

__all__ = ['ParameterRecord', 'ReplayComparison', 'replay', 'recorded_parameters',
           'controller_parameter_names', 'PARAMETERS_TOPIC']

#: Where msm_controller publishes its parameters.
PARAMETERS_TOPIC = '/msm_controller/parameters'


def controller_parameter_names() -> list[str]:
    """The names of the controller's parameters, in declaration order."""
    return [spec.name for spec in controller_specs()]


@dataclass(frozen=True)
class ParameterRecord:
    """The controller's raw parameter values as of log time ``log_time_ns``.

    ``changed`` are the names that were just set (at start-up: all), after the sample stamped
    ``after_stamp_ns`` (None: before any sample).
    """

    log_time_ns: int
    values: Mapping[str, Any]
    changed: frozenset[str]
    after_stamp_ns: int | None = None


@dataclass(frozen=True)
class ReplayComparison:
    """Recorded torque vs the controller pipeline replayed on the recorded IMU (N·m).

    ``matched`` stamps carry both a replayed answer and a recorded wrench; ``mismatches``
    of them differ in at least one bit; ``first_mismatch`` is the first of those in
    recording order: {stamp_ns, recorded, replayed}. For a magnetorquer run the
    ``dipole`` entry holds the same comparison of the dipole (A·m²): {matched, mismatches,
    max_abs_difference, first_mismatch}; None without a recorded dipole. ``samples``,
    ``answers`` and ``field_samples`` (the imu/mag samples fed) count re-sends too.
    """

    samples: int
    answers: int
    rejected: dict[str, int]
    matched: int
    imu_without_wrench: int
    wrench_without_imu: int
    mismatches: int
    max_abs_difference: float
    rms_difference: float
    max_recorded_torque: float
    first_mismatch: dict[str, Any] | None
    parameter_records: int
    parameters: dict[str, Any] = field(default_factory=dict)
    field_samples: int = 0
    dipole: dict[str, Any] | None = None

    def as_dict(self) -> dict[str, Any]:
        """The fields as a JSON-ready dict."""
        return asdict(self)


def recorded_parameters(paths: Iterable[Path], topic: str = PARAMETERS_TOPIC
                        ) -> list[ParameterRecord]:
    """The parameter records of ``topic`` in the MCAP files ``paths``, by log time.

    Each repeat of the one before dropped; none if the topic is missing. A file cut short yields the
    records before the break.
    """
    from mcap.reader import make_reader
    records = []
    for path in paths:
        with open(path, 'rb') as stream:
            try:
                for _, _, message in make_reader(stream).iter_messages(topics=[topic]):
                    values, changed, after = parameters_from_json(decode_string(message.data))
                    records.append(ParameterRecord(int(message.log_time), values,
                                                   frozenset(changed), after))
            except ConfigError:
                raise
            except Exception:  # noqa: BLE001 - a damaged file: keep what came before
                pass
    records.sort(key=lambda record: record.log_time_ns)
    return [r for k, r in enumerate(records)  # a record re-sent to a new subscriber: once
            if k == 0 or _content(r) != _content(records[k - 1])]


def _content(record: ParameterRecord) -> tuple[Any, ...]:
    return record.values, record.changed, record.after_stamp_ns


def _parsed(raw: Mapping[str, Any]) -> dict[str, Any]:
    known = set(controller_parameter_names())
    return parse_parameters(controller_specs(), {k: v for k, v in raw.items() if k in known},
                            check=check_controller)


def _due(record: ParameterRecord, previous_stamp: int | None) -> bool:
    """Whether ``record`` applies before the sample after ``previous_stamp``."""
    return record.after_stamp_ns is None or previous_stamp == record.after_stamp_ns


def replay(imu: ImuSeries, wrench: WrenchSeries, *, parameters: Mapping[str, Any],
           records: Sequence[ParameterRecord] = (), overrides: Mapping[str, Any] | None = None,
           imu_log_time_ns: NDArray[np.int64] | None = None,
           magnetic_field: VectorSeries | None = None,
           field_log_time_ns: NDArray[np.int64] | None = None,
           dipole: VectorSeries | None = None) -> ReplayComparison:
    """Run the controller's pipeline over ``imu`` and compare with ``wrench`` by stamp.

    Args:
        imu: the recorded gyro samples the controller answered.
        wrench: the recorded commands, compared by stamp.
        parameters: raw controller parameter values to start from (a params file's);
            names that are not the controller's are ignored.
        records: the run's own parameter records (:func:`recorded_parameters`); their
            values win over ``parameters``.
        overrides: raw values that win over both (explicit command-line flags).
        imu_log_time_ns: receive time of each IMU sample (the watchdog's clock); without
            it the stamps serve.
        magnetic_field: the recorded imu/mag samples (T, sensor frame).
        field_log_time_ns: their receive times (both clocks as for the IMU: give both
            ``magnetic_field`` and these or neither).
        dipole: the recorded magnetorquer/dipole (A·m², body frame), compared by stamp.

    Raises:
        ConfigError: a parameter value the controller would refuse, or IMU samples of more
            than one frame_id.
        ValueError: no wrench carries the stamp of an IMU sample.
    """
    overrides = dict(overrides or {})
    frame_id = _single_frame(imu.frame_ids, 'IMU')
    records = sorted(records, key=lambda record: record.log_time_ns)
    first = {**parameters, **(records[0].values if records else {}), **overrides}
    values = _parsed(first)
    pipeline = ControllerCore.from_parameters(values)
    times = (imu.stamp_ns if imu_log_time_ns is None else imu_log_time_ns).tolist()
    fields = _FieldFeed(pipeline, magnetic_field, field_log_time_ns if imu_log_time_ns
                        is not None else None)
    configure = _Reconfigure(pipeline, parameters, records[1:], overrides, first)
    count, order, answers, dipoles = _answer(pipeline, imu, frame_id, times, fields, configure)
    torque = _compare(order, answers, wrench.stamp_ns, wrench.torque)
    if torque is None:
        raise ValueError('no wrench carries the stamp of an IMU sample; nothing to replay')
    dipole_comparison = None
    if dipole is not None:
        compared = _compare([s for s in order if s in dipoles], dipoles, dipole.stamp_ns,
                            dipole.vector)
        dipole_comparison = None if compared is None else {
            k: compared[k] for k in ('matched', 'mismatches', 'max_abs_difference',
                                     'first_mismatch')}
    return ReplayComparison(
        samples=len(imu.stamp_ns), answers=count,
        rejected={cause.value: n for cause, n in pipeline.guard.counts.items() if n},
        matched=torque['matched'], imu_without_wrench=len(order) - torque['matched'],
        wrench_without_imu=torque['recorded'] - torque['matched'],
        mismatches=torque['mismatches'], max_abs_difference=torque['max_abs_difference'],
        rms_difference=torque['rms_difference'], max_recorded_torque=torque['max_recorded'],
        first_mismatch=torque['first_mismatch'], parameter_records=len(records),
        parameters={k: v for k, v in first.items() if k in set(controller_parameter_names())},
        field_samples=fields.fed, dipole=dipole_comparison)


class _Reconfigure:
    """The run's later parameter records, applied to the pipeline as they fell due."""

    def __init__(self, pipeline: ControllerCore, parameters: Mapping[str, Any],
                 records: Sequence[ParameterRecord], overrides: Mapping[str, Any],
                 raw: Mapping[str, Any]) -> None:
        self.pipeline, self.parameters, self.overrides = pipeline, parameters, overrides
        self.pending = list(reversed(records))  # the next one last
        self.raw = raw

    def before(self, previous: int | None) -> None:
        """Apply every record due before the sample after the one stamped ``previous``."""
        while self.pending and _due(self.pending[-1], previous):
            record = self.pending.pop()
            now_raw = {**self.parameters, **record.values, **self.overrides}
            changed = set(record.changed) | {k for k in now_raw
                                             if now_raw[k] != self.raw.get(k)}
            self.pipeline.configure(_parsed(now_raw), changed - set(self.overrides))
            self.raw = now_raw


def _answer(pipeline: ControllerCore, imu: ImuSeries, frame_id: str, times: Sequence[int],
            fields: _FieldFeed, configure: _Reconfigure
            ) -> tuple[int, list[int], dict[int, tuple[float, float, float]],
                       dict[int, tuple[float, float, float]]]:
    """The pipeline's replies to every IMU sample received at ``times`` (ns).

    Returns the count of replies (re-sends included), the stamps answered in order, and the
    first torque and dipole of each stamp.
    """
    answers: dict[int, tuple[float, float, float]] = {}
    dipoles: dict[int, tuple[float, float, float]] = {}
    order: list[int] = []
    count, previous = 0, None
    for stamp, log_time, omega in zip(imu.stamp_ns.tolist(), times,
                                      imu.angular_velocity.tolist(), strict=True):
        fields.until(log_time)
        configure.before(previous)
        previous = stamp
        now = log_time / NS_PER_S
        pipeline.poll(now)
        reply = pipeline.on_sample(stamp, frame_id, omega, now=now)
        if reply.torque is not None:  # a published torque or a re-send
            count += 1
            if stamp not in answers:
                answers[stamp] = reply.torque
                order.append(stamp)
                if reply.dipole is not None:
                    dipoles[stamp] = reply.dipole
    return count, order, answers, dipoles


def _single_frame(frame_ids: Sequence[str], what: str) -> str:
    if len(frame_ids) > 1:
        raise ConfigError(f'the {what} has {len(frame_ids)} frame_ids '
                          f'({", ".join(frame_ids)}); replay needs one')
    return frame_ids[0] if frame_ids else ''


class _FieldFeed:
    """The recorded field samples, handed to the pipeline in receive order."""

    def __init__(self, pipeline: ControllerCore, series: VectorSeries | None,
                 log_time_ns: NDArray[np.int64] | None) -> None:
        self.pipeline = pipeline
        self.fed = 0
        if series is None:
            self.samples: list[tuple[int, int, list[float]]] = []
            self.frame_id = ''
            return
        self.frame_id = _single_frame(series.frame_ids, 'imu/mag field')
        times = (series.stamp_ns if log_time_ns is None else log_time_ns).tolist()
        self.samples = sorted(zip(times, series.stamp_ns.tolist(), series.vector.tolist(),
                                  strict=True), key=lambda sample: sample[0])

    def until(self, time_ns: int) -> None:
        """Feed every sample received at or before ``time_ns`` not fed yet."""
        while self.fed < len(self.samples) and self.samples[self.fed][0] <= time_ns:
            received, stamp, vector = self.samples[self.fed]
            self.pipeline.on_field(stamp, self.frame_id, vector, now=received / NS_PER_S)
            self.fed += 1


def _compare(order: Sequence[int], answers: Mapping[int, Sequence[float]],
             recorded_stamp_ns: NDArray[np.int64], recorded_vectors: NDArray[np.float64]
             ) -> dict[str, Any] | None:
    """Each replayed answer against the first recorded vector of its stamp, bit for bit.

    None when no stamp has both.
    """
    recorded_stamps, first = np.unique(recorded_stamp_ns, return_index=True)
    recorded = dict(zip(recorded_stamps.tolist(), recorded_vectors[first], strict=True))
    both = [stamp for stamp in order if stamp in recorded]
    if not both:
        return None
    replayed = np.array([answers[stamp] for stamp in both], dtype=float)
    reference = np.array([recorded[stamp] for stamp in both], dtype=float)
    differs = np.flatnonzero((replayed.view(np.int64) != reference.view(np.int64)).any(1))
    difference = np.linalg.norm(replayed - reference, axis=1)
    first_mismatch = None
    if differs.size:
        k = int(differs[0])
        first_mismatch = {'stamp_ns': both[k], 'recorded': reference[k].tolist(),
                          'replayed': replayed[k].tolist()}
    return {'matched': len(both), 'recorded': len(recorded), 'mismatches': int(differs.size),
            'max_abs_difference': float(difference.max()),
            'rms_difference': float(np.sqrt(np.mean(difference ** 2))),
            'max_recorded': float(np.linalg.norm(reference, axis=1).max()),
            'first_mismatch': first_mismatch}
