# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The parameters of ``mcap_logger`` (executable ``msm_logger``)."""

from __future__ import annotations

import math

from msm_ros.bag.writer import COMPRESSIONS
from msm_ros.servo.spec import (
    INT_MAX,
    STRING_ARRAY,
    Spec,
    finite,
    integer,
    one_of,
    topics,
)

__all__ = ['logger_specs']

_MIB = 1 << 20


def logger_specs() -> list[Spec]:
    """The parameters of ``mcap_logger`` (executable ``msm_logger``)."""
    return [
        Spec('topics', STRING_ARRAY, 'Topics to record (names as given, relative names '
             'resolved in the node namespace); empty records every topic with a publisher, '
             'including ones that appear later', topics, read_only=True),
        Spec('output', 'recording.mcap', 'A .mcap file, or a bag directory that gets '
             '<name>_0.mcap, <name>_1.mcap… and metadata.yaml', str, read_only=True),
        Spec('compression', 'zstd', 'Chunk compression: ' + ' | '.join(COMPRESSIONS),
             one_of(*COMPRESSIONS), read_only=True),
        Spec('chunk_size', _MIB, 'Uncompressed bytes per chunk', integer,
             read_only=True, integer_range=(0, INT_MAX)),
        Spec('split_size', 0, 'Start a new file after this many bytes; 0 never',
             integer, read_only=True, integer_range=(0, INT_MAX)),
        Spec('split_duration', 0.0, 'Start a new file after this many seconds of '
             'log time; 0 never', finite, read_only=True,
             floating_point_range=(0.0, math.inf)),
        Spec('queue_depth', 10000, 'Subscription history depth (keep last): the messages '
             'that may arrive between two drains without loss', integer, read_only=True,
             integer_range=(1, INT_MAX)),
        Spec('drain_period', 0.005, 'Wall seconds between two takes of everything queued',
             finite, read_only=True, floating_point_range=(1e-4, 1.0)),
        Spec('discovery_period', 0.5, 'Wall seconds between topic discovery passes',
             finite, read_only=True, floating_point_range=(0.01, 60.0)),
        Spec('flush_period', 1.0, 'Wall seconds between two closes of the open chunk, '
             'whatever chunk_size is: the most a SIGKILL loses (with fsync, a power cut '
             'too); 0 never (only full chunks are written)', finite, read_only=True,
             floating_point_range=(0.0, 3600.0)),
        Spec('tf_from_pose', 'pose', 'Also write /tf (tf2_msgs/msg/TFMessage, frame_id of '
             'the pose → tf_child_frame_id) from each geometry_msgs/PoseStamped recorded on '
             'this topic, for a 3-D replay (docs/visualization.md); empty: none', str,
             read_only=True),
        Spec('tf_child_frame_id', 'body', 'The child frame of the /tf written from '
             'tf_from_pose (the simulator\'s body_frame_id)', str, read_only=True),
        Spec('fsync', False, 'fsync the file at every flush and on close (power-loss '
             'safety; one disk sync per flush_period)', bool, read_only=True),
    ]
