# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Offered QoS profiles as rosbag2 stores them in the channel metadata ``offered_qos_profiles``.

The YAML is a list with one mapping per publisher (rosbag2_storage ``qos.cpp``, bag version
9: policies as strings, durations as ``{sec, nsec}``). :func:`adapted_request` is rosbag2's
``adapt_request_to_offers``: request reliable only if every publisher offers it (else best
effort, which connects to all), transient-local only if every publisher offers it.
:func:`qos_offer` reads a publisher's profile (an ``rclpy.qos.QoSProfile``, or anything of
its shape, :class:`QosProfileLike`) without importing rclpy.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Protocol

import yaml

from msm_ros.units import NS_PER_S

__all__ = ['QosOffer', 'QosProfileLike', 'qos_offer', 'offered_qos_yaml', 'adapted_request',
           'INFINITE_NS']

#: RMW_DURATION_INFINITE, ns.
INFINITE_NS = 9_223_372_036_854_775_807


@dataclass(frozen=True)
class QosOffer:
    """One publisher's QoS; policies as rmw's strings (``reliable``, ``keep_last``…)."""

    history: str = 'keep_last'
    depth: int = 10
    reliability: str = 'reliable'
    durability: str = 'volatile'
    deadline_ns: int = INFINITE_NS
    lifespan_ns: int = INFINITE_NS
    liveliness: str = 'automatic'
    liveliness_lease_duration_ns: int = INFINITE_NS
    avoid_ros_namespace_conventions: bool = False


class _Policy(Protocol):
    """A policy enum member (``ReliabilityPolicy.RELIABLE``…)."""

    @property
    def name(self) -> str: ...


class _Duration(Protocol):
    """An ``rclpy.duration.Duration``."""

    @property
    def nanoseconds(self) -> int: ...


class QosProfileLike(Protocol):
    """What :func:`qos_offer` reads of a profile: ``rclpy.qos.QoSProfile``'s attributes."""

    history: _Policy
    depth: int
    reliability: _Policy
    durability: _Policy
    deadline: _Duration
    lifespan: _Duration
    liveliness: _Policy
    liveliness_lease_duration: _Duration
    avoid_ros_namespace_conventions: bool


def qos_offer(profile: QosProfileLike) -> QosOffer:
    """A publisher's QoS profile as :class:`QosOffer`.

    (policy names lower-case, durations in ns).
    """
    return QosOffer(
        history=profile.history.name.lower(), depth=int(profile.depth),
        reliability=profile.reliability.name.lower(),
        durability=profile.durability.name.lower(),
        deadline_ns=profile.deadline.nanoseconds, lifespan_ns=profile.lifespan.nanoseconds,
        liveliness=profile.liveliness.name.lower(),
        liveliness_lease_duration_ns=profile.liveliness_lease_duration.nanoseconds,
        avoid_ros_namespace_conventions=bool(profile.avoid_ros_namespace_conventions))


def _duration(nanoseconds: int) -> dict[str, int]:
    sec, nsec = divmod(int(nanoseconds), NS_PER_S)
    return {'sec': sec, 'nsec': nsec}


def offered_qos_yaml(offers: Iterable[QosOffer]) -> str:
    """rosbag2's ``offered_qos_profiles`` YAML for the publishers' offers."""
    text: str = yaml.safe_dump([{
        'history': o.history, 'depth': o.depth, 'reliability': o.reliability,
        'durability': o.durability, 'deadline': _duration(o.deadline_ns),
        'lifespan': _duration(o.lifespan_ns), 'liveliness': o.liveliness,
        'liveliness_lease_duration': _duration(o.liveliness_lease_duration_ns),
        'avoid_ros_namespace_conventions': o.avoid_ros_namespace_conventions,
    } for o in offers], sort_keys=False)
    return text


def adapted_request(offers: Sequence[QosOffer]) -> tuple[str, str]:
    """(reliability, durability) a recorder should request to hear every publisher."""
    if not offers:
        return 'reliable', 'volatile'
    reliable = all(o.reliability == 'reliable' for o in offers)
    latched = all(o.durability == 'transient_local' for o in offers)
    return ('reliable' if reliable else 'best_effort',
            'transient_local' if latched else 'volatile')
