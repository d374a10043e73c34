# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The live scene: a WebSocket client on loopback is offered the channels and gets the scene."""

from __future__ import annotations

import json
import struct

import numpy as np
import pytest

from msm_ros.physics.rigid_body import InertiaTensor
from msm_ros.view.scene import Scene
from msm_ros.view.tf import TF_TOPIC, TF_TYPE, PoseToTf, tf_schema

pytest.importorskip('foxglove', reason='the foxglove extra (foxglove-sdk) is not installed')
client = pytest.importorskip('websockets.sync.client',
                             reason='the foxglove extra (websockets) is not installed')

from msm_ros.nodes.conversions import SceneMessages  # noqa: E402 (after the skips)
from msm_ros.view.live import LIVE_TOPICS, LiveScene  # noqa: E402

SUBPROTOCOLS = ['foxglove.sdk.v1', 'foxglove.websocket.v1']


def _advertised(ws) -> dict[str, dict]:
    """The channels the server advertises, by topic (JSON ops until every one is seen)."""
    channels: dict[str, dict] = {}
    while set(channels) < {*LIVE_TOPICS, TF_TOPIC}:
        message = ws.recv(timeout=30.0)
        if isinstance(message, str) and json.loads(message)['op'] == 'advertise':
            channels.update({c['topic']: c for c in json.loads(message)['channels']})
    return channels


def _frames(ws, send, wanted: int) -> dict[int, bytes]:
    """MessageData frames (opcode 1), payload by subscription id, until ``wanted`` ids came.

    ``send`` logs the scene again while none came: the subscription takes effect on the
    server's side some time after it was sent (bounded by 100 attempts, no timing asserted).
    """
    received: dict[int, bytes] = {}
    for _ in range(100):
        send()
        try:
            while len(received) < wanted:
                message = ws.recv(timeout=0.5)
                if isinstance(message, bytes) and message[0] == 1:
                    subscription, = struct.unpack_from('<I', message, 1)
                    received[subscription] = message[13:]  # after the id and u64 log time
        except TimeoutError:
            continue
        return received
    return received


def test_a_loopback_client_is_offered_the_scene_and_receives_it():
    inertia = InertiaTensor.from_values([10.0, 5.0, 1.0])
    messages = SceneMessages(Scene(inertia, np.array([1.0, 0.1, 0.1]), inertia.paper_axes[0]))
    pose, markers = messages.update(2_000_000_000, messages.scene.frame(
        np.array([0.0, 0.0, 0.6, 0.8]), np.array([1.0, 0.1, 0.1]), np.zeros(3)))
    live = LiveScene(0)  # any free port, 127.0.0.1
    try:
        with client.connect(f'ws://127.0.0.1:{live.port}', subprotocols=SUBPROTOCOLS) as ws:
            channels = _advertised(ws)
            tf = channels[TF_TOPIC]
            assert (tf['schemaName'], tf['schemaEncoding'], tf['encoding']) == (
                TF_TYPE, 'ros2msg', 'cdr')
            assert tf['schema'] == tf_schema()
            ws.send(json.dumps({'op': 'subscribe', 'subscriptions': [
                {'id': 1, 'channelId': channels['/markers']['id']},
                {'id': 2, 'channelId': tf['id']}]}))
            def send() -> None:
                live.log('/markers', markers, 2_000_000_000)
                live.log('/pose', pose, 2_000_000_000)
            received = _frames(ws, send, 2)
    finally:
        live.close()
    assert received == {1: markers, 2: PoseToTf('body')(pose)}
