# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""``/tf`` (tf2_msgs/msg/TFMessage) of a recorded ``pose``, as CDR bytes with its schema.

The PyPI ROS wheels ship no tf2_msgs, so the recorder derives the transform inertial → body
from each geometry_msgs/PoseStamped it writes: TFMessage's one-line definition is embedded and
the schema text is concatenated as rosbag2 writes it (:func:`msm_ros.bag.schema.schema_text`).
The CDR layout is fixed (one transform, little-endian). How Foxglove replays it:
docs/visualization.md.
"""

from __future__ import annotations

import struct
from functools import cache

from msm_ros.bag.schema import SEPARATOR, schema_text

__all__ = ['TF_TOPIC', 'TF_TYPE', 'TF_TYPE_HASH', 'POSE_TYPE', 'tf_schema', 'PoseToTf',
           'decode_pose_stamped']

TF_TOPIC = '/tf'
TF_TYPE = 'tf2_msgs/msg/TFMessage'
POSE_TYPE = 'geometry_msgs/msg/PoseStamped'
#: The RIHS01 type hash of TFMessage (rosbags' ``hash_rihs01``; checked by a test).
TF_TYPE_HASH = 'RIHS01_e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087'
#: tf2_msgs/msg/TFMessage.msg of ros2/geometry2.
TF_MESSAGE_MSG = 'geometry_msgs/TransformStamped[] transforms\n'


@cache
def tf_schema() -> str:
    """The ros2msg schema text of TFMessage, dependencies concatenated as rosbag2 does."""
    return (f'{TF_MESSAGE_MSG}\n{SEPARATOR}\nMSG: geometry_msgs/TransformStamped\n'
            + schema_text('geometry_msgs/msg/TransformStamped'))


def decode_pose_stamped(raw: bytes) -> tuple[int, int, str, tuple[float, ...]]:
    """sec, nanosec, frame_id and the 7 doubles (position x, y, z, orientation x, y, z, w).

    Raises:
        ValueError: not the CDR of a PoseStamped.
    """
    try:
        order = '<' if raw[1] & 1 else '>'
        sec, nanosec, length = struct.unpack_from(order + 'iII', raw, 4)
        frame_id = raw[16:16 + length].rstrip(b'\0').decode()
        start = 4 + (12 + length + 7) // 8 * 8  # the pose: 8-aligned after the header
        return sec, nanosec, frame_id, struct.unpack_from(order + '7d', raw, start)
    except (IndexError, struct.error) as err:
        raise ValueError(f'not a PoseStamped: {err}') from err


def _string(text: bytes, at: int) -> bytes:
    """A CDR string at offset ``at`` of the body: 4-aligned length (with the NUL), bytes, NUL."""
    return b'\0' * (-at % 4) + struct.pack('<I', len(text) + 1) + text + b'\0'


class PoseToTf:
    """The /tf message (CDR) of one PoseStamped (CDR): header.frame_id → ``child_frame_id``."""

    def __init__(self, child_frame_id: str) -> None:
        self.child_frame_id = child_frame_id.encode()

    def __call__(self, raw: bytes) -> bytes:
        """The TFMessage of the pose ``raw`` (one transform, the pose's stamp and frames)."""
        sec, nanosec, frame_id, pose = decode_pose_stamped(raw)
        body = struct.pack('<IiI', 1, sec, nanosec)  # one transform; its header's stamp
        body += _string(frame_id.encode(), len(body))
        body += _string(self.child_frame_id, len(body))
        body += b'\0' * (-len(body) % 8) + struct.pack('<7d', *pose)
        return b'\0\x01\0\0' + body  # CDR_LE
