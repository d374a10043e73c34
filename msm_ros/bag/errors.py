# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Errors of the bag modules; each names the file or the topic it is about."""

from __future__ import annotations

from msm_ros.errors import MsmError

__all__ = ['BagError', 'BagWriteError', 'SchemaNotFoundError', 'MissingTopicError',
           'UnknownSchemaError', 'TopicSkippedError']


class BagError(MsmError):
    """Base class of the bag errors."""


class BagWriteError(BagError, OSError):
    """The bag file could not be opened or written (unwritable path, disk full)."""


class SchemaNotFoundError(BagError, LookupError):
    """No installed ``share/<pkg>/msg/<Type>.msg`` for a message type."""


class MissingTopicError(BagError, LookupError):
    """The bag has no channel for a topic the analysis needs."""


class UnknownSchemaError(BagError, ValueError):
    """A channel's schema is not the type the analysis expects."""


class TopicSkippedError(BagError, LookupError):
    """The recorder cannot record a topic (its message type or schema is not installed)."""
