# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The DDS tests' reading of ``/diagnostics``: the first status, after now, that satisfies a
predicate, as a dict of its key/value pairs plus ``level`` (int) and ``message``."""

from __future__ import annotations

from collections.abc import Callable

from msm_ros.nodes.runtime import spin_until


def first_status(executor, inbox: list, predicate: Callable[[dict], bool],
                 timeout: float = 10.0) -> dict:
    """Spin ``executor`` until a DiagnosticArray arriving in ``inbox`` (a subscription's
    list, cleared here) has a status that satisfies ``predicate``."""
    inbox.clear()
    found: list[dict] = []

    def check() -> bool:
        for array in inbox:
            for status in array.status:
                values = {kv.key: kv.value for kv in status.values}
                values['level'], values['message'] = status.level[0], status.message
                values['name'] = values.get('name', status.name)
                if predicate(values):
                    found.append(values)
        inbox.clear()
        return bool(found)

    assert spin_until(executor, check, timeout), 'no matching diagnostics'
    return found[0]
