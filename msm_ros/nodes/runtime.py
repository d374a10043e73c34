# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Start-up and spinning shared by the executables.

SIGINT and SIGTERM resolve a future instead of shutting the context down under a running
executor, so every executable tears its node down in order, exits 0 and can still report its
final state. Every executable spins rclpy's EventsExecutor (:func:`make_executor`); :func:`spin`
spins on that future in slices, and :func:`run` is the rest of every ``main``. Why:
docs/performance.md (Inside the shells).
"""

from __future__ import annotations

import signal
import warnings
from collections.abc import Sequence

import rclpy
from rclpy.executors import Executor, ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from rclpy.task import Future

from msm_ros.compat import events_executor_factory

__all__ = ['init', 'make_executor', 'spin', 'run']

#: Longest wait in the executor, s: how late a signal may be noticed on an idle graph.
_POLL = 0.1


def init(args: Sequence[str] | None = None) -> None:
    """``rclpy.init`` without rclpy's signal handlers (see :func:`spin`)."""
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)


def make_executor(events: bool = False) -> Executor:
    """The executor of a node: SingleThreadedExecutor or EventsExecutor.

    SingleThreadedExecutor, or the EventsExecutor (which serves no MessageInfo callbacks;
    :func:`msm_ros.compat.events_executor_factory`). An rclpy without the EventsExecutor gets a
    SingleThreadedExecutor and a RuntimeWarning.
    """
    factory = events_executor_factory() if events else SingleThreadedExecutor
    if factory is None:
        warnings.warn('this rclpy has no rclpy.experimental.events_executor: spinning a '
                      'SingleThreadedExecutor instead', RuntimeWarning, stacklevel=2)
        factory = SingleThreadedExecutor
    return factory()


def spin(executor: Executor, until: Future | None = None) -> int | None:
    """Spin until ``until`` completes or SIGINT/SIGTERM arrives; returns the signal, if any."""
    received: list[int] = []
    stop = Future()  # done on ``until`` or on a signal: a busy EventsExecutor keeps
    # running past its timeout while events keep coming, but returns when the future it
    # spins on completes (a signal handler runs between two Python callbacks)

    def on_signal(signum, _frame) -> None:
        received.append(signum)
        if not stop.done():
            stop.set_result(signum)

    previous = {sig: signal.signal(sig, on_signal) for sig in (signal.SIGINT, signal.SIGTERM)}
    if until is not None:
        until.add_done_callback(lambda _: stop.done() or stop.set_result(None))
    try:
        while not received and not stop.done() and executor.context.ok():
            executor.spin_until_future_complete(stop, timeout_sec=_POLL)
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return received[0] if received else None


def run(node: Node, until: Future | None = None, *, events: bool = True) -> None:
    """An executable's whole life after start-up, as Jazzy's demo_nodes_py mains.

    ``node`` alone in an executor, spun until ``until`` or a signal, then torn down in order.
    """
    executor = make_executor(events)
    executor.add_node(node)
    try:
        spin(executor, until)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()


import time  # noqa: E402
from collections.abc import Callable  # noqa: E402


def spin_until(executor: Executor, predicate: Callable[[], bool], timeout: float) -> bool:
    """Spin ``executor`` until ``predicate()`` is true or ``timeout`` passes.

    Spin ``executor`` in slices of 50 ms until ``predicate()`` is true or ``timeout`` wall seconds
    pass; returns whether it became true (the start-up waits of msm_graph and the tests).
    """
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            return False
        executor.spin_once(timeout_sec=0.05)
    return True
