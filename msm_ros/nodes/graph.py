"""``msm_graph``: the whole closed loop in one process, without ``ros2 launch``.

The simulator and the controller run as two nodes of one executor (the composition of
ros2/examples ``executors/composed.py``). Lockstep is a strict ping-pong, so a second process
buys no parallelism; one process saves a wake-up per hop, lets Ctrl-C/SIGTERM stop both
nodes together, and lets the graph read the final state and the controller's gain for the
summary. The messages still cross DDS, exactly as between two processes. For separate
processes run ``msm_simulator`` and ``msm_controller``.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import rclpy
from rclpy.executors import ExternalShutdownException

from msm_ros.config import default_params_file
from msm_ros.nodes import runtime
from msm_ros.nodes.controller import ControllerNode
from msm_ros.nodes.simulator import SimulatorNode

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
    return parser.parse_args(argv), ros_args


def main(argv: list[str] | None = None) -> int:
    options, ros_args = _parse(sys.argv[1:] if argv is None else argv)
    params_file = options.params_file or default_params_file()
    runtime.init(['msm_graph', '--ros-args', '--params-file', str(params_file), *ros_args[1:]])
    simulator = controller = None
    executor = runtime.make_executor()
    try:
        simulator = SimulatorNode(log_summary=False)
        controller = ControllerNode()
        executor.add_node(simulator)
        executor.add_node(controller)
        runtime.spin(executor, simulator.finished)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if simulator is not None and controller is not None:
            summary = simulator.summary(controller.params['gain'])
            print(f'msm_graph summary (params {params_file}, {simulator.steps} steps, '
                  f'{simulator.missed_replies} missed replies):\n{summary.format()}', flush=True)
            if options.summary_json is not None:
                options.summary_json.write_text(json.dumps(simulator.report(summary), indent=2))
        for node in (controller, simulator):
            if node is not None:
                executor.remove_node(node)
                node.destroy_node()
        executor.shutdown()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
