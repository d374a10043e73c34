# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Errors raised by the msm_ros core; each says what is wrong and with which value."""

from __future__ import annotations

__all__ = ['MsmError', 'InertiaError', 'ConfigError', 'IntegrationError']


class MsmError(Exception):
    """Base class of every msm_ros error."""


class InertiaError(MsmError, ValueError):
    """An inertia tensor σ that is not a finite symmetric positive-definite matrix."""


class ConfigError(MsmError, ValueError):
    """A parameter value that the core cannot use (shape, range, NaN)."""


class IntegrationError(MsmError, ArithmeticError):
    """The implicit integrator's stage equations did not converge."""
