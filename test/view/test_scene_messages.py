# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The nodes' pose and markers bytes: what rclpy deserializes equals the scene's arrays."""

from __future__ import annotations

import numpy as np
from geometry_msgs.msg import PoseStamped
from rclpy.serialization import deserialize_message
from visualization_msgs.msg import Marker, MarkerArray

from msm_ros.nodes.conversions import SceneMessages
from msm_ros.physics.rigid_body import InertiaTensor
from msm_ros.view.scene import INERTIAL_FRAME, Scene


def _xyz(point) -> list[float]:
    return [point.x, point.y, point.z]


def test_patched_bytes_deserialize_to_each_scene_exactly():
    inertia = InertiaTensor.from_values([10.0, 5.0, 1.0])
    messages = SceneMessages(Scene(inertia, np.array([1.0, 0.1, 0.1]), inertia.paper_axes[0]))
    rng = np.random.default_rng(2)
    for stamp_ns in (0, 1_500_000_000, 2 ** 40 + 7):
        quaternion = rng.normal(size=4)
        frame = messages.scene.frame(quaternion / np.linalg.norm(quaternion),
                                     rng.normal(size=3), rng.normal(size=3))
        pose_bytes, marker_bytes = messages.update(stamp_ns, frame)
        pose = deserialize_message(pose_bytes, PoseStamped)
        markers = deserialize_message(marker_bytes, MarkerArray).markers
        o = pose.pose.orientation
        assert [o.x, o.y, o.z, o.w] == frame.quaternion.tolist()
        assert pose.header.frame_id == INERTIAL_FRAME
        for message in (pose, *markers):
            stamp = message.header.stamp
            assert stamp.sec * 10 ** 9 + stamp.nanosec == stamp_ns
        body, *arrows, axis, label = markers
        assert body.type == Marker.SPHERE  # the paper's σ: its inertia ellipsoid
        b = body.pose.orientation
        assert [b.x, b.y, b.z, b.w] == frame.shape_quaternion.tolist()
        assert [_xyz(a.points[1]) for a in arrows] == frame.arrows.tolist()
        assert [_xyz(p) for p in axis.points] == [(-frame.axis).tolist(), frame.axis.tolist()]
        assert 'triangle inequality' in label.text


def test_without_a_target_no_axis_marker_is_sent():
    inertia = InertiaTensor.from_values([3.0, 2.0, 1.5])
    messages = SceneMessages(Scene(inertia, np.array([1.0, 0.1, 0.1])))
    frame = messages.scene.frame(np.array([0.0, 0.0, 0.0, 1.0]), np.ones(3), np.zeros(3))
    markers = deserialize_message(messages.update(5, frame)[1], MarkerArray).markers
    assert [m.type for m in markers] == [Marker.CUBE, *[Marker.ARROW] * 3,
                                         Marker.TEXT_VIEW_FACING]
    assert [_xyz(a.points[1]) for a in markers[1:4]] == frame.arrows.tolist()
