# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The scene served live to the Foxglove app over its WebSocket protocol (``foxglove`` extra).

:class:`LiveScene` forwards the CDR bytes of ``markers``, ``pose`` and ``imu`` as they are
published, and ``/tf`` of each pose (:class:`~msm_ros.view.tf.PoseToTf`), as ros2msg channels
of a foxglove-sdk server (loopback by default); the app connects to ws://localhost:PORT and
shows them with config/foxglove_layout.json. Details: docs/visualization.md (Live).
"""

from __future__ import annotations

from msm_ros.bag.schema import schema_text
from msm_ros.errors import ConfigError
from msm_ros.view.tf import POSE_TYPE, TF_TOPIC, TF_TYPE, PoseToTf, tf_schema

__all__ = ['LiveScene', 'LIVE_TOPICS', 'DEFAULT_PORT']

#: The topics forwarded, with their types (the plots of the layout read imu).
LIVE_TOPICS = {'/markers': 'visualization_msgs/msg/MarkerArray', '/pose': POSE_TYPE,
               '/imu': 'sensor_msgs/msg/Imu'}
#: The Foxglove app's default WebSocket port.
DEFAULT_PORT = 8765


class LiveScene:
    """A foxglove-sdk WebSocket server with one channel per forwarded topic and ``/tf``.

    Raises:
        ConfigError: foxglove-sdk is not installed (``pip install msm_ros[foxglove]``).
    """

    def __init__(self, port: int = DEFAULT_PORT, *, host: str = '127.0.0.1',
                 child_frame_id: str = 'body') -> None:
        try:
            import foxglove
        except ImportError as err:
            raise ConfigError('the live Foxglove view needs foxglove-sdk: pip install '
                              "'msm_ros[foxglove]'") from err
        self._context = foxglove.Context()
        self.server = foxglove.start_server(name='msm_ros', host=host, port=port,
                                            context=self._context)
        schemas = {**{topic: (name, schema_text(name)) for topic, name in LIVE_TOPICS.items()},
                   TF_TOPIC: (TF_TYPE, tf_schema())}
        self._channels = {topic: foxglove.Channel(
            topic, schema=foxglove.Schema(name=name, encoding='ros2msg', data=text.encode()),
            message_encoding='cdr', context=self._context)
            for topic, (name, text) in schemas.items()}
        self._tf = PoseToTf(child_frame_id)

    @property
    def port(self) -> int:
        """The port served (the one asked, or the one given for 0)."""
        return int(self.server.port)

    def log(self, topic: str, data: bytes, log_time_ns: int) -> None:
        """Forward one message of ``topic`` (CDR bytes), and the /tf of a pose."""
        self._channels[topic].log(data, log_time=log_time_ns)
        if topic == '/pose':
            self._channels[TF_TOPIC].log(self._tf(data), log_time=log_time_ns)

    def close(self) -> None:
        """Stop serving."""
        self.server.stop()
