# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""``msm_graph``: the whole closed loop in one process, without ``ros2 launch``.

The simulator, the controller (with ``--allocator`` the allocator, ``--wheels`` the allocator
and reaction wheels, ``--magnetorquer`` magnetorquer actuation) and the MCAP logger run as nodes
of one executor (``--foxglove``: and a bridge to a Foxglove WebSocket server); the messages
still cross DDS. The loop starts once the logger hears ``imu`` and ``wrench`` (``--no-record``:
no logger), and the final summary is printed. Why one process: docs/performance.md (Inside the
shells).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import rclpy
from rclpy.executors import Executor, ExternalShutdownException
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile

from msm_ros.bag.errors import BagWriteError
from msm_ros.bag.recorder import message_type
from msm_ros.config import default_params_file
from msm_ros.errors import ConfigError
from msm_ros.nodes import runtime
from msm_ros.nodes.allocator import AllocatorNode
from msm_ros.nodes.controller import ControllerNode
from msm_ros.nodes.logger import LoggerNode
from msm_ros.nodes.simulator import SimulatorNode
from msm_ros.view.live import DEFAULT_PORT, LIVE_TOPICS, LiveScene

__all__ = ['main']


def _parse(argv: list[str]) -> tuple[argparse.Namespace, list[str]]:
    ros_args = []
    if '--ros-args' in argv:
        index = argv.index('--ros-args')
        argv, ros_args = argv[:index], argv[index:]
    parser = argparse.ArgumentParser(
        prog='msm_graph', description='Run simulator and MSM controller in one process; '
        'options after --ros-args go to both nodes (e.g. -p simulator:duration:=100.0).')
    parser.add_argument('--params-file', type=Path, default=None,
                        help='ROS params file (default: the installed config/msm.yaml)')
    parser.add_argument('--summary-json', type=Path, default=None,
                        help='also write the final summary to this JSON file')
    parser.add_argument('--bag', type=Path, default=None,
                        help='MCAP file or bag directory to record to (default: '
                        'output/msm_graph_<UTC time>.mcap)')
    parser.add_argument('--no-record', action='store_true', help='do not start the logger')
    actuation = parser.add_mutually_exclusive_group()
    actuation.add_argument('--allocator', action='store_true',
                           help='put msm_allocator in the loop: wrench → allocator → '
                           'joint_commands → simulator (actuation motors)')
    actuation.add_argument('--wheels', action='store_true',
                           help='drive the body with reaction wheels: wrench → allocator '
                           '(actuator_type wheels) → joint_commands → simulator (actuation '
                           'wheels) → joint_states')
    actuation.add_argument('--magnetorquer', action='store_true',
                           help='drive the body with magnetorquers: controller and simulator '
                           'actuation magnetorquer (imu/mag, magnetorquer/dipole)')
    parser.add_argument('--visualization', action='store_true',
                        help='the simulator publishes pose and markers for Foxglove or RViz '
                        '(recorded, with /tf; docs/visualization.md)')
    parser.add_argument('--foxglove', nargs='?', type=int, const=DEFAULT_PORT, default=None,
                        metavar='PORT', help='serve the scene (implies --visualization) to the '
                        f'Foxglove app on ws://127.0.0.1:PORT (default {DEFAULT_PORT}); needs '
                        'the foxglove extra')
    return parser.parse_args(argv), ros_args


def main(argv: list[str] | None = None) -> int:
    """Run ``msm_graph``; returns the exit status."""
    options, ros_args = _parse(sys.argv[1:] if argv is None else argv)
    params_file = options.params_file or default_params_file()
    runtime.init(['msm_graph', '--ros-args', '--params-file', str(params_file), *ros_args[1:]])
    simulator = controller = logger = allocator = bridge = live = None
    status = 0
    executor = runtime.make_executor(events=True)  # see runtime
    try:
        if options.foxglove is not None:
            live = LiveScene(options.foxglove)
            bridge = _bridge(live)
            executor.add_node(bridge)
            print(f'msm_graph: Foxglove: ws://127.0.0.1:{live.port}', flush=True)
        if not options.no_record:
            bag = options.bag or Path('output') / time.strftime(
                'msm_graph_%Y%m%d-%H%M%S.mcap', time.gmtime())
            logger = LoggerNode(parameter_overrides=[Parameter('output', value=str(bag))])
        simulator = SimulatorNode(log_summary=False, parameter_overrides=_actuation(
            'motors' if options.allocator else 'wheels' if options.wheels
            else 'magnetorquer' if options.magnetorquer else None) + (
            [Parameter('visualization', value=True)]
            if options.visualization or live is not None else []))
        controller = ControllerNode(parameter_overrides=_actuation(
            'magnetorquer' if options.magnetorquer else None))
        if options.allocator or options.wheels:
            allocator = AllocatorNode(parameter_overrides=[
                Parameter('actuator_type', value='wheels')] if options.wheels else [])
        if logger is not None:
            executor.add_node(logger)
            runtime.spin_until(executor, lambda: logger.hears('/imu', '/wrench'), 10.0)
        executor.add_node(simulator)
        executor.add_node(controller)
        if allocator is not None:
            executor.add_node(allocator)
        if runtime.spin(executor, simulator.finished) is None and logger is not None:
            _drain(executor, logger)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (BagWriteError, ConfigError) as err:  # an unwritable --bag, no foxglove-sdk
        print(f'msm_graph: {err}', file=sys.stderr)
        status = 1
    finally:
        if simulator is not None and controller is not None:
            constant = controller.params['casimir'] == 'constant'  # else the target depends on H
            summary = simulator.summary(controller.params['gain'] if constant else None)
            print(f'msm_graph summary (params {params_file}, {simulator.steps} steps, '
                  f'{simulator.missed_replies} missed replies):\n{summary.format()}', flush=True)
            if options.summary_json is not None:
                options.summary_json.write_text(json.dumps(simulator.report(summary), indent=2))
        for node in (logger, allocator, controller, simulator, bridge):
            if node is not None:
                executor.remove_node(node)
                node.destroy_node()
        if live is not None:
            live.close()
        executor.shutdown()
        rclpy.try_shutdown()
    return status


def _actuation(value: str | None) -> list[Parameter]:
    """The ``actuation`` override of a node (none: the params file and --ros-args decide)."""
    return [] if value is None else [Parameter('actuation', value=value)]


def _bridge(live: LiveScene) -> Node:
    """A node whose raw subscriptions hand the scene's topics to ``live`` as they come."""
    node = Node('foxglove_bridge')
    for topic, type_name in LIVE_TOPICS.items():
        node.create_subscription(message_type(type_name), topic,
                                 lambda raw, topic=topic: live.log(topic, raw, time.time_ns()),
                                 QoSProfile(depth=100), raw=True)
    return node


def _drain(executor: Executor, logger: LoggerNode, quiet: float = 0.3) -> None:
    """Spin until the logger has heard nothing for ``quiet`` s: the last messages are in."""
    count, changed = logger.message_count, time.monotonic()
    deadline = changed + 5.0
    while time.monotonic() - changed < quiet and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
        if logger.message_count != count:
            count, changed = logger.message_count, time.monotonic()


if __name__ == '__main__':
    sys.exit(main())
