"""The executor every msm_ros process spins with, chosen once here.

rclpy's EventsExecutor (``rclpy.experimental``, C++ event queue) runs the Imu → wrench
ping-pong about 2-4× faster than SingleThreadedExecutor and has the better latency tail
(benchmarks/pingpong.py, benchmarks/latency.py). In Jazzy its ``spin()`` serves no
callbacks and its C++ wait neither returns on Ctrl-C nor on SIGTERM, so :func:`spin` runs
``spin_until_future_complete`` in short slices and gives the interpreter the signals in
between, behaving like ``rclpy.spin`` (KeyboardInterrupt, ExternalShutdownException).
"""

from __future__ import annotations

from rclpy.context import Context
from rclpy.executors import Executor, ExternalShutdownException
from rclpy.experimental.events_executor import EventsExecutor
from rclpy.node import Node
from rclpy.task import Future

__all__ = ['make_executor', 'spin']

_SLICE = 0.1  # s of C++ waiting between two returns to the interpreter (signal latency)


def make_executor(context: Context | None = None) -> Executor:
    """A new EventsExecutor on ``context`` (the default context if None)."""
    return EventsExecutor(context=context)


def spin(*nodes: Node, until: Future | None = None) -> None:
    """Serve ``nodes`` (one context) until ``until`` completes or the context shuts down.

    Exceptions (KeyboardInterrupt, ExternalShutdownException) propagate to the caller,
    as with ``rclpy.spin``.
    """
    until = Future() if until is None else until
    context = nodes[0].context
    executor = make_executor(context)
    for node in nodes:
        executor.add_node(node)
    try:
        while not until.done():
            if not context.ok():
                raise ExternalShutdownException()
            executor.spin_until_future_complete(until, timeout_sec=_SLICE)
    finally:
        for node in nodes:
            executor.remove_node(node)
        executor.shutdown()
