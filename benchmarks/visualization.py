# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The cost of the simulator's ``visualization``, measured in one run: markers on against off.

* ``scene_us``: one scene (``Scene.frame`` of the state, ``SceneMessages.update``: the
  PoseStamped and MarkerArray bytes), µs, median of
  ``--trials`` timings of ``--samples`` scenes;
* ``lockstep``: msm_graph's composition (:func:`actuation.lockstep_rate`) for ``--steps``
  lockstep steps with ``visualization`` off, on with the defaults (every 0.5 s of sim time,
  at most 30 scenes per wall second) and on every step (period 0, no cap: what each scene
  costs the loop), alternated in each trial; medians and the ratios on ÷ off of each trial.

    python benchmarks/visualization.py [--samples 2000] [--steps 3000] [--trials 3]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
from rclpy.parameter import Parameter

from actuation import lockstep_rate
from harness import emit, isolate_dds
from msm_ros.nodes.conversions import SceneMessages
from msm_ros.physics.rigid_body import InertiaTensor
from msm_ros.view.scene import Scene

#: variant → the simulator's parameters
VARIANTS = {'off': (), 'on': (Parameter('visualization', value=True),),
            'every_step': (Parameter('visualization', value=True),
                           Parameter('visualization_period', value=0.0),
                           Parameter('visualization_max_rate', value=0.0))}


def scene_us(samples: int, trials: int) -> float:
    """µs per scene: geometry, messages, serialization (what publishing one costs here)."""
    inertia = InertiaTensor.from_values([10.0, 5.0, 1.0])
    messages = SceneMessages(Scene(inertia, np.array([1.0, 0.1, 0.1]),
                                   inertia.paper_axes[0]))
    rng = np.random.default_rng(0)
    states = [(q / np.linalg.norm(q), rng.normal(size=3), rng.normal(size=3) * 1e-3)
              for q in rng.normal(size=(samples, 4))]
    timings = []
    for _ in range(trials):
        start = time.perf_counter()
        for k, (quaternion, momentum, torque) in enumerate(states):
            messages.update(k, messages.scene.frame(quaternion, momentum, torque))
        timings.append((time.perf_counter() - start) / samples * 1e6)
    return statistics.median(timings)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--samples', type=int, default=2000)
    parser.add_argument('--steps', type=int, default=3000)
    parser.add_argument('--trials', type=int, default=3)
    options = parser.parse_args()
    isolate_dds()
    cost = scene_us(options.samples, options.trials)
    rates: dict[str, list[float]] = {name: [] for name in VARIANTS}
    for _ in range(options.trials):
        for name, parameters in VARIANTS.items():
            rates[name].append(lockstep_rate(options.steps, False,
                                             simulator_parameters=parameters))
    ratios = {name: statistics.median(a / o for o, a in zip(rates['off'], rates[name],
                                                            strict=True))
              for name in ('on', 'every_step')}
    emit('visualization', scene_us=cost,
         off_steps_per_s=statistics.median(rates['off']),
         on_steps_per_s=statistics.median(rates['on']), on_ratio=ratios['on'],
         every_step_steps_per_s=statistics.median(rates['every_step']),
         every_step_ratio=ratios['every_step'],
         spread={name: [min(v), max(v)] for name, v in rates.items()})


if __name__ == '__main__':
    main()
