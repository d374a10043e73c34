# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""A managed ``msm_controller`` whose activation fails, as its own process (a broken driver).

Configured at start-up, it answers nothing; ``activate`` raises after the command publishers
are enabled, so its error transition has to send the zero and go quiet.
"""

from __future__ import annotations

import sys

from msm_ros.nodes import runtime
from msm_ros.nodes.controller import ControllerNode


class FailingActivation(ControllerNode):
    """The controller, with an activation that fails halfway."""

    def on_activate(self, state):
        super().on_activate(state)
        raise RuntimeError('the actuator bus did not come up')


if __name__ == '__main__':
    runtime.init(sys.argv)
    runtime.run(FailingActivation())
