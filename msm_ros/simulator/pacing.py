# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Realtime pacing by deadline (pure, no rclpy; times passed in, s of a steady clock).

Step k is due at t₀ + k·P, P = control period / real_time_factor (wall s): a tick takes
every step whose deadline has passed (half a period early at most, so a timer firing on the
same grid never alternates between 0 and 2 steps), so a late tick loses no step and the
sim/wall factor holds over a run. A tick takes at most :attr:`Pacer.burst` steps; the steps
taken after their own tick are counted as overruns; a lag beyond :attr:`Pacer.max_lag` s
is given up (t₀ moves, the steps counted as slipped) rather than run as one long burst.
"""

from __future__ import annotations

import math

from msm_ros.servo.core import Level

__all__ = ['Pacer', 'BURST', 'MAX_LAG']

#: Steps one tick may take at most (the due one and the caught-up ones).
BURST = 10
#: Wall s of lag after which the missing steps are given up instead of caught up.
MAX_LAG = 1.0


class Pacer:
    """How many steps are due at each tick of a steady clock.

    Attributes:
        period: wall s per step.
        steps: steps taken since the origin was last set (:meth:`retime`).
        overruns: steps taken late: beyond the first of a tick (caught up), in all.
        slipped: steps given up (a lag beyond ``max_lag``), in all.
    """

    def __init__(self, period: float, *, now: float | None = None, burst: int = BURST,
                 max_lag: float = MAX_LAG) -> None:
        if not (period > 0.0 and math.isfinite(period)) or burst < 1 or not max_lag > 0.0:
            raise ValueError(f'pacing needs period > 0, burst ≥ 1 and max_lag > 0, got '
                             f'{period}, {burst}, {max_lag}')
        self.burst, self.max_lag = burst, max_lag
        self.overruns = self.slipped = 0
        self.origin: float | None = None
        self.retime(period, now=now)
        self._reported = (0, 0)

    def retime(self, period: float, *, now: float | None) -> None:
        """Start a new period grid from ``now`` (a changed real_time_factor).

        Step 1 is due at now + P; ``now`` None: from the first :meth:`due`, whose tick takes
        one step (an executor that starts spinning late does not begin with a burst).
        """
        self.period, self.origin, self.steps = period, now, 0

    def due(self, now: float) -> int:
        """The steps to take at ``now``: those whose deadline passed, at most ``burst``."""
        if self.origin is None:
            self.origin = now - self.period
        behind = math.floor((now - self.origin) / self.period + 0.5) - self.steps
        if behind <= 0:
            return 0
        lag = behind - self.burst
        if lag * self.period > self.max_lag:  # give the lag up: t₀ moves by it
            self.slipped += lag
            self.origin += lag * self.period
            behind = self.burst
        take = min(behind, self.burst)
        self.steps += take
        self.overruns += take - 1
        return take

    def diagnostics(self) -> tuple[Level, str, list[tuple[str, str]]]:
        """The counters; WARN when steps were given up since the previous report."""
        slipped = self.slipped - self._reported[1]
        overruns = self.overruns - self._reported[0]
        self._reported = (self.overruns, self.slipped)
        values = [('step period [s]', f'{self.period:.6g}'),
                  ('overruns (steps caught up late)', str(self.overruns)),
                  ('slipped steps (given up)', str(self.slipped))]
        if slipped:
            message = (f'{slipped} steps given up (lag > {self.max_lag} s): sim time behind '
                       'wall time')
            return Level.WARN, message, values
        if overruns:
            return Level.OK, f'{overruns} steps caught up late', values
        return Level.OK, 'ok', values
