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
import time
import warnings
from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from typing import Any

import rclpy
from rclpy.executors import Executor, ExternalShutdownException, SingleThreadedExecutor
from rclpy.lifecycle import (
    LifecycleNodeMixin,
    LifecyclePublisher,
    LifecycleState,
    TransitionCallbackReturn,
)
from rclpy.node import Node
from rclpy.publisher import Publisher
from rclpy.signals import SignalHandlerOptions
from rclpy.subscription import Subscription
from rclpy.task import Future

from msm_ros.compat import events_executor_factory
from msm_ros.errors import ConfigError
from msm_ros.nodes.parameters import descriptor
from msm_ros.servo.spec import MANAGED

__all__ = ['init', 'make_executor', 'spin', 'run', 'spin_until', 'Managed']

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
        if isinstance(node, Managed) and node.managed and node.state != 'finalized':
            node.trigger_shutdown()  # its zero command goes out before the node does
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()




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



class Managed(LifecycleNodeMixin, ABC):
    """The lifecycle of a node that commands actuators (ros2_control's, in rclpy).

    ``configure`` builds the node from its parameters (:meth:`build`; a bad value fails the
    transition with the reason, logged and kept in :attr:`failure`), ``activate`` enables its
    command publishers, ``cleanup`` destroys what configure made. Deactivate, shutdown and
    error first publish a zero command (:meth:`publish_zero`) while the publishers still
    send, so no actuator holds the last torque. ``managed: false`` (the default) configures
    and activates at start-up, with plain publishers and no lifecycle services: the node of
    before, at its cost. docs/actuation.md (Managed nodes).
    """

    def init_lifecycle(self) -> bool:
        """Declare ``managed`` and set up the state machine; returns ``managed``."""
        self.managed: bool = self.declare_parameter(
            MANAGED.name, MANAGED.default, descriptor(MANAGED)).value
        LifecycleNodeMixin.__init__(self, enable_communication_interface=self.managed)
        self.active, self.failure = False, None  # failure: why the last configure failed
        self._built: list[Any] = []
        return self.managed

    def start(self) -> None:
        """Unmanaged: configure and activate now; managed: wait, unconfigured.

        Raises:
            ConfigError: unmanaged, and the parameters do not configure (the reason); any
                other exception of the configure, as it was raised.
        """
        if not self.managed:
            if self.trigger_configure() != TransitionCallbackReturn.SUCCESS:
                raise self.failure or ConfigError('configure failed')
            self.trigger_activate()

    @property
    def state(self) -> str:
        """The lifecycle state's label: unconfigured, inactive, active or finalized."""
        return self._state_machine.current_state[1]

    def unconfigured(self) -> bool:
        """Whether the node is unconfigured: read-only parameters may change then."""
        return self.state == 'unconfigured'

    def command_publisher(self, *args, **kwargs) -> Publisher:
        """A publisher of commands: quiet while inactive when managed, plain when not."""
        if self.managed:
            return self.create_lifecycle_publisher(*args, **kwargs)
        return self.create_publisher(*args, **kwargs)

    @abstractmethod
    def build(self) -> None:
        """Make the node's core, publishers, subscriptions and timers from its parameters."""

    @abstractmethod
    def publish_zero(self, stamp_ns: int | None = None) -> None:
        """Publish a zero command (``stamp_ns`` None: the last sample's stamp, or now)."""

    def on_configure(self, _state: LifecycleState) -> TransitionCallbackReturn:
        """Build from the parameters; a value they refuse fails with the reason."""
        before, self.failure = {id(e) for e in self._entities()}, None
        try:
            self.build()
        except (ConfigError, ValueError) as err:
            self.failure = err if isinstance(err, ConfigError) else ConfigError(str(err))
            self.get_logger().error(f'configure failed: {err}')
            return TransitionCallbackReturn.FAILURE
        # a fault, not a value: the error transition, and kept for start() to re-raise
        except Exception as err:  # noqa: BLE001
            self.failure = err
            self.get_logger().error(f'configure failed: {type(err).__name__}: {err}')
            return TransitionCallbackReturn.ERROR
        finally:
            self._built = [e for e in self._entities() if id(e) not in before]
            if self.failure is not None:
                self._destroy_built()
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Enable the command publishers and the processing of inputs."""
        result = super().on_activate(state)
        self.active = result == TransitionCallbackReturn.SUCCESS
        return result

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        """A zero command, then quiet publishers: inputs are left unanswered."""
        self._zero(state)
        return super().on_deactivate(state)

    def on_cleanup(self, _state: LifecycleState) -> TransitionCallbackReturn:
        """Destroy what configure made; the parameters stay."""
        self._destroy_built()
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state: LifecycleState) -> TransitionCallbackReturn:
        """A zero command if active, then nothing left (finalized)."""
        if self.active:
            self._zero(state)
        self._destroy_built()
        return TransitionCallbackReturn.SUCCESS

    def on_error(self, state: LifecycleState) -> TransitionCallbackReturn:
        """A zero command even through a quiet publisher, then unconfigured (the safe state)."""
        self.get_logger().error(f'error in a transition from {state.label}: zero command, '
                                'back to unconfigured')
        self._zero(state, force=True)
        self._destroy_built()
        return TransitionCallbackReturn.SUCCESS

    def _zero(self, state: LifecycleState, *, force: bool = False) -> None:
        """Publish the zero command (``force``: also through publishers gone quiet)."""
        self.active = False
        quiet = [e for e in self._managed_entities if not e.is_activated] if force else []
        for entity in quiet:  # enabled for the one zero, then quiet again
            entity.on_activate(state)
        try:
            self.publish_zero()
        except Exception as err:  # noqa: BLE001 (a failed zero must not stop the transition)
            self.get_logger().error(f'zero command not sent: {err}')
        finally:
            for entity in quiet:
                entity.on_deactivate(state)

    def _entities(self) -> list[Any]:
        return [*self.publishers, *self.subscriptions, *self.timers]

    def _destroy_built(self) -> None:
        """Destroy the publishers, subscriptions and timers configure made."""
        for entity in reversed(self._built):
            if isinstance(entity, LifecyclePublisher):
                self.destroy_lifecycle_publisher(entity)
            elif isinstance(entity, Publisher):
                self.destroy_publisher(entity)
            elif isinstance(entity, Subscription):
                self.destroy_subscription(entity)
            else:
                self.destroy_timer(entity)
        self._built = []
        self.active = False
