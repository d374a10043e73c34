# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Replay a reaction-wheel recording through the allocator's own core, bit for bit.

:func:`replay_wheels` feeds the recorded ``wrench``, ``joint_states`` and ``imu`` samples, in
receive (log) order with the log times as the steady clock, to an
:class:`~msm_ros.allocator.core.AllocatorCore` built with ``actuator_type: wheels`` from the
allocator's parameters (a params file's: the allocator does not publish them), and compares
each stamp's first answer with the first recorded ``joint_commands`` of that stamp. A wrench
waits for the state of its stamp, so in lockstep the answer does not depend on the order
in which the allocator and the logger heard the three topics.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

from msm_ros.allocator.core import AllocatorCore, AllocatorReply
from msm_ros.allocator.parameters import allocator_specs
from msm_ros.bag.cdr import ImuSeries, JointSeries, WrenchSeries
from msm_ros.servo.spec import parse_parameters
from msm_ros.units import NS_PER_S

__all__ = ['replay_wheels']


def _events(wrench: WrenchSeries, wrench_log: NDArray[np.int64], states: JointSeries,
            states_log: NDArray[np.int64], imu: ImuSeries, imu_log: NDArray[np.int64]
            ) -> list[tuple[int, int, int, int]]:
    """(log time, topic, index, stamp) of every sample, in log order (stable per topic)."""
    events = [(int(t), topic, i, int(stamp))
              for topic, (logs, stamps) in enumerate(((wrench_log, wrench.stamp_ns),
                                                      (states_log, states.stamp_ns),
                                                      (imu_log, imu.stamp_ns)))
              for i, (t, stamp) in enumerate(zip(logs.tolist(), stamps.tolist(),
                                                 strict=True))]
    return sorted(events)


def replay_wheels(wrench: WrenchSeries, wrench_log: NDArray[np.int64], states: JointSeries,
                  states_log: NDArray[np.int64], imu: ImuSeries, imu_log: NDArray[np.int64],
                  commands: JointSeries, parameters: Mapping[str, Any]) -> dict[str, Any]:
    """The allocator's wheel commands recomputed from the recording, against ``commands``.

    ``commands``: the recorded joint_commands; ``parameters``: raw values of a params file
    (those that are not the allocator's are ignored; ``actuator_type`` is wheels). Returns
    matched stamps, bit-for-bit mismatches and the largest difference (N·m).
    """
    specs = allocator_specs()
    names = {spec.name for spec in specs}
    raw = {name: value for name, value in parameters.items() if name in names}
    core = AllocatorCore(parse_parameters(specs, {**raw, 'actuator_type': 'wheels'}))
    frame = wrench.frame_ids[0] if wrench.frame_ids else 'body'
    answers: dict[int, tuple[float, ...]] = {}
    for log_time, topic, i, stamp in _events(wrench, wrench_log, states, states_log, imu,
                                             imu_log):
        now = log_time / NS_PER_S
        reply: AllocatorReply | None
        if topic == 0:
            reply = core.on_wrench(frame, wrench.torque[i].tolist(), now=now, stamp=stamp)
            if reply.stamp is None:
                reply = reply._replace(stamp=stamp)
        elif topic == 1:
            reply = core.on_wheel_state(stamp, states.names, states.velocity[i].tolist(),
                                        now=now)
        else:
            reply = core.on_imu(stamp, imu.angular_velocity[i].tolist(), now=now)
        if reply is not None and reply.commands is not None and reply.stamp is not None:
            answers.setdefault(reply.stamp, reply.commands)
    recorded: dict[int, tuple[float, ...]] = {}
    for stamp, effort in zip(commands.stamp_ns.tolist(), commands.effort.tolist(), strict=True):
        recorded.setdefault(stamp, tuple(effort))
    matched = sorted(set(answers) & set(recorded))
    differences = [max(abs(a - b) for a, b in zip(answers[s], recorded[s], strict=True))
                   for s in matched]
    return {'matched': len(matched), 'answers': len(answers), 'recorded': len(recorded),
            'mismatches': sum(answers[s] != recorded[s] for s in matched),
            'max_abs_difference': max(differences, default=0.0)}
