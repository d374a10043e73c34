# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Bags (pure, no rclpy): MCAP written as rosbag2 writes it, read back, and decoded to arrays.

The public API is re-exported here: ``read_bag('run.mcap', topics=['/imu']).imu('/imu')``
gives the (N, 3) body-frame ω in rad/s. Formats and conventions: docs/recording-analysis.md.
"""

from msm_ros.bag.cdr import (
    IMU_TYPE,
    WRENCH_TYPE,
    ImuSeries,
    Packed,
    WrenchSeries,
    decode_imu,
    decode_wrench_stamped,
)
from msm_ros.bag.errors import (
    BagError,
    BagWriteError,
    MissingTopicError,
    SchemaNotFoundError,
    TopicSkippedError,
    UnknownSchemaError,
)
from msm_ros.bag.qos import QosOffer, offered_qos_yaml
from msm_ros.bag.reader import STORAGES, Bag, TopicData, bag_files, read_bag
from msm_ros.bag.recover import Recovery, recover
from msm_ros.bag.schema import schema_text
from msm_ros.bag.writer import COMPRESSIONS, BagWriter

__all__ = [
    # reading
    'read_bag', 'bag_files', 'Bag', 'TopicData', 'STORAGES',
    # recovery
    'recover', 'Recovery',
    # writing
    'BagWriter', 'COMPRESSIONS', 'schema_text', 'QosOffer', 'offered_qos_yaml',
    # decoding
    'ImuSeries', 'WrenchSeries', 'Packed', 'decode_imu', 'decode_wrench_stamped',
    'IMU_TYPE', 'WRENCH_TYPE',
    # errors
    'BagError', 'BagWriteError', 'MissingTopicError', 'SchemaNotFoundError',
    'UnknownSchemaError', 'TopicSkippedError',
]
