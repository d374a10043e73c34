"""Start-up and spinning shared by the executables.

rclpy's own signal handler shuts the context down from under a running executor, which can
surface as an exception in the middle of taking a message; here SIGINT and SIGTERM instead
resolve a future, the executor loop returns, and the node is torn down in order, so every
executable stops with exit code 0 and can still report its final state.
"""

from __future__ import annotations

import signal
from typing import Sequence

import rclpy
from rclpy.executors import Executor, SingleThreadedExecutor
from rclpy.signals import SignalHandlerOptions
from rclpy.task import Future

__all__ = ['init', 'make_executor', 'spin']

#: Longest wait in the executor, s: how late a signal may be noticed on an idle graph.
_POLL = 0.1


def init(args: Sequence[str] | None = None) -> None:
    """``rclpy.init`` without rclpy's signal handlers (see :func:`spin`)."""
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)


def make_executor() -> Executor:
    return SingleThreadedExecutor()


def spin(executor: Executor, until: Future | None = None) -> int | None:
    """Spin until ``until`` completes or SIGINT/SIGTERM arrives; returns the signal, if any."""
    received: list[int] = []

    def on_signal(signum, _frame) -> None:
        received.append(signum)

    previous = {sig: signal.signal(sig, on_signal) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        while not received and not (until is not None and until.done()) and executor.context.ok():
            executor.spin_once(timeout_sec=_POLL)
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return received[0] if received else None
