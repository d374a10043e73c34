"""Start-up and spinning shared by the executables.

rclpy's own signal handler shuts the context down from under a running executor, which can
surface as an exception in the middle of taking a message; here SIGINT and SIGTERM instead
resolve a future, the executor loop returns, and the node is torn down in order, so every
executable stops with exit code 0 and can still report its final state.

The simulator and the controller spin rclpy's EventsExecutor (``rclpy.experimental``, a C++
event queue): it runs the Imu → wrench ping-pong 2–4× faster than SingleThreadedExecutor,
with the better tail (benchmarks/pingpong.py, docs/performance.md). In Jazzy it cannot
serve a subscription whose callback also takes the MessageInfo (the logger's raw
subscriptions: SystemError), so a process with the logger stays on SingleThreadedExecutor.
Its ``spin()`` serves no callbacks either, hence :func:`spin` serves them with
``spin_until_future_complete`` in slices of ``_POLL`` seconds, the signals looked at between.
"""

from __future__ import annotations

import signal
from typing import Sequence

import rclpy
from rclpy.executors import Executor, SingleThreadedExecutor
from rclpy.experimental.events_executor import EventsExecutor
from rclpy.signals import SignalHandlerOptions
from rclpy.task import Future

__all__ = ['init', 'make_executor', 'spin']

#: Longest wait in the executor, s: how late a signal may be noticed on an idle graph.
_POLL = 0.1


def init(args: Sequence[str] | None = None) -> None:
    """``rclpy.init`` without rclpy's signal handlers (see :func:`spin`)."""
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)


def make_executor(events: bool = False) -> Executor:
    """SingleThreadedExecutor, or the EventsExecutor for a process without the logger."""
    return EventsExecutor() if events else SingleThreadedExecutor()


def spin(executor: Executor, until: Future | None = None) -> int | None:
    """Spin until ``until`` completes or SIGINT/SIGTERM arrives; returns the signal, if any."""
    received: list[int] = []

    def on_signal(signum, _frame) -> None:
        received.append(signum)

    previous = {sig: signal.signal(sig, on_signal) for sig in (signal.SIGINT, signal.SIGTERM)}
    until = Future() if until is None else until
    try:
        while not received and not until.done() and executor.context.ok():
            executor.spin_until_future_complete(until, timeout_sec=_POLL)
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return received[0] if received else None
