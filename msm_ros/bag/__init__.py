# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Bags: MCAP writing as rosbag2 does it, reading, vectorized CDR decoding and analysis.

Pure modules (no rclpy): :mod:`.schema` (ros2msg schema text), :mod:`.qos` (offered QoS
YAML), :mod:`.writer` (chunked, split MCAP files), :mod:`.cdr` (numpy decoding of Imu and
WrenchStamped), :mod:`.reader` (MCAP and rosbag2 SQLite3 storage), :mod:`.recover` (a cut
or damaged MCAP rewritten into a valid indexed file, ``msm_analyze IN --recover OUT``),
:mod:`.analysis` and
:mod:`.plots` (matplotlib, not imported here); ``msm_analyze`` is :mod:`msm_ros.apps.analyze`.
The recording node is :mod:`msm_ros.nodes.logger`, a shell around :mod:`.recorder` (which topics,
the drains, the first write error).

The public API is re-exported here::

    from msm_ros.bag import read_bag
    bag = read_bag('run.mcap', topics=['/imu'])
    omega = bag.imu('/imu').angular_velocity  # (N, 3) rad/s, body frame
"""

from msm_ros.bag import analysis as _analysis
from msm_ros.bag.analysis import *  # noqa: F403 - its __all__, whatever it is (see below)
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
    # analysis: whatever msm_ros.bag.analysis exports (its names may move, e.g. to a
    # replay module, without this list going stale)
    *_analysis.__all__,
]
