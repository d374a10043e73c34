# SPDX-FileCopyrightText: 2026 msm_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The command authority (pure): one publisher, the authorised one, or zero command."""

from __future__ import annotations

import pytest

from msm_ros.allocator.parameters import allocator_specs
from msm_ros.controller.parameters import controller_specs
from msm_ros.errors import ConfigError
from msm_ros.servo.authority import (
    UNKNOWN_NAME,
    UNKNOWN_NAMESPACE,
    CommandAuthority,
    Verdict,
    is_source,
    node_name,
    parse_source,
)
from msm_ros.servo.core import Level
from msm_ros.servo.spec import parse_parameters
from msm_ros.simulator.parameters import simulator_specs

CONTROLLER, ROGUE = '/msm_controller', '/test/rogue'
UNKNOWN = node_name(UNKNOWN_NAMESPACE, UNKNOWN_NAME)


def _status(authority: CommandAuthority) -> dict:
    level, message, values = authority.status()
    return {'level': level, 'message': message, **dict(values)}


def test_the_first_publisher_seen_is_latched_and_accepted():
    authority = CommandAuthority('/wrench')
    assert authority.verdict is Verdict.NONE and not authority.admit()
    assert authority.observe([CONTROLLER], matched=1)
    assert authority.verdict is Verdict.ACCEPT and authority.latched == CONTROLLER
    assert authority.admit() and authority.accepted == 1 and authority.blocked == 1
    authority.drop()  # queued while a block lasted: dropped whatever the verdict
    assert authority.blocked == 2 and authority.accepted == 1
    assert _status(authority)['level'] is Level.OK


def test_a_second_publisher_blocks_naming_both_until_it_is_gone():
    authority = CommandAuthority('/wrench')
    authority.observe([CONTROLLER], matched=1)
    assert authority.observe([ROGUE, CONTROLLER], matched=2)
    assert authority.verdict is Verdict.BLOCK and not authority.admit()
    status = _status(authority)
    assert status['level'] is Level.ERROR and status['publishers'] == f'{CONTROLLER}, {ROGUE}'
    assert CONTROLLER in status['message'] and ROGUE in status['message']
    assert not authority.observe([ROGUE, CONTROLLER], matched=2)  # no change: no new report
    assert authority.observe([CONTROLLER], matched=1)
    assert authority.verdict is Verdict.ACCEPT and authority.blocks == 1


def test_authorised_publisher_named_while_two_publish_blocks():
    """Their samples cannot be told apart (no publisher gid in rclpy Jazzy's MessageInfo)."""
    authority = CommandAuthority('/wrench', 'rogue')
    authority.observe([CONTROLLER, ROGUE], matched=2)
    assert authority.verdict is Verdict.BLOCK
    authority.observe([ROGUE], matched=1)
    assert authority.verdict is Verdict.ACCEPT


def test_lone_unauthorised_publisher_blocks_until_named():
    authority = CommandAuthority('/wrench')
    authority.observe([CONTROLLER], matched=1)
    authority.observe([ROGUE], matched=1)  # the latched controller gone, another one left
    assert authority.verdict is Verdict.BLOCK and CONTROLLER in authority.reason
    assert authority.configure(ROGUE)
    assert authority.verdict is Verdict.ACCEPT and _status(authority)['command_source'] == ROGUE
    authority.observe([CONTROLLER], matched=1)
    assert authority.verdict is Verdict.BLOCK


def test_command_source_reset_to_empty_latches_sole_publisher():
    authority = CommandAuthority('/wrench', CONTROLLER)
    authority.observe([ROGUE], matched=1)
    assert authority.verdict is Verdict.BLOCK
    authority.configure('')
    assert authority.verdict is Verdict.ACCEPT and authority.latched == ROGUE


def test_two_publishers_latch_none_until_one_is_left():
    authority = CommandAuthority('/imu')
    authority.observe([CONTROLLER, ROGUE], matched=2)
    assert authority.verdict is Verdict.BLOCK and authority.latched is None
    authority.observe([ROGUE], matched=1)
    assert authority.verdict is Verdict.ACCEPT and authority.latched == ROGUE


def test_two_nodes_of_one_name_are_two_publishers():
    """A second controller started under the same name still blocks."""
    authority = CommandAuthority('/wrench')
    authority.observe([CONTROLLER], matched=1)
    authority.observe([CONTROLLER, CONTROLLER], matched=2)
    assert authority.verdict is Verdict.BLOCK
    assert _status(authority)['publishers'] == f'{CONTROLLER}, {CONTROLLER}'


def test_unnamed_first_publisher_is_latched_once_named():
    authority = CommandAuthority('/wrench')
    authority.observe([UNKNOWN], matched=1)
    assert authority.verdict is Verdict.ACCEPT and not authority.settled
    assert authority.latched is None
    authority.observe([CONTROLLER], matched=1)
    assert authority.settled and authority.verdict is Verdict.ACCEPT
    assert authority.latched == CONTROLLER


def test_unnamed_second_publisher_is_pending_then_judged():
    authority = CommandAuthority('/wrench')
    authority.observe([CONTROLLER], matched=1)
    authority.observe([], matched=0)
    assert authority.verdict is Verdict.NONE
    authority.observe([UNKNOWN], matched=1)  # the controller restarted, or another node
    assert authority.verdict is Verdict.PENDING and not authority.admit()
    assert _status(authority)['level'] is Level.WARN
    authority.observe([ROGUE], matched=1)
    assert authority.verdict is Verdict.BLOCK


def test_an_unnamed_second_publisher_blocks():
    authority = CommandAuthority('/wrench')
    authority.observe([CONTROLLER], matched=1)
    authority.observe([CONTROLLER, UNKNOWN], matched=2)
    assert authority.verdict is Verdict.BLOCK and UNKNOWN in authority.reason


def test_a_matched_publisher_missing_from_the_graph_blocks():
    authority = CommandAuthority('/wrench')
    authority.observe([CONTROLLER], matched=1)
    authority.observe([CONTROLLER], matched=2)
    assert authority.verdict is Verdict.BLOCK and not authority.settled
    assert 'not yet in the graph' in authority.reason


@pytest.mark.parametrize(('source', 'node', 'expected'), [
    ('rogue', '/test/rogue', True), ('rogue', '/rogue', True), ('/rogue', '/test/rogue', False),
    ('/test/rogue', '/test/rogue', True), ('test/rogue', '/test/rogue', True),
    ('/other/rogue', '/test/rogue', False), ('rogu', '/test/rogue', False)])
def test_namespaced_name_is_exact_bare_name_any_namespace(source, node, expected):
    assert is_source(source, node) is expected


@pytest.mark.parametrize('bad', ['a b', 'ns/', '//x', '/', '1node', 'x-y'])
def test_command_source_must_be_empty_or_a_node_name(bad):
    with pytest.raises(ValueError, match='a node name'):
        parse_source(bad)
    with pytest.raises(ConfigError, match='command_source'):
        parse_parameters(simulator_specs(), {'command_source': bad})


def test_every_commanded_node_has_empty_command_source():
    for specs in (simulator_specs, allocator_specs, controller_specs):
        assert parse_parameters(specs())['command_source'] == ''
        assert parse_parameters(specs(), {'command_source': '/ns/ctl'})['command_source'] \
            == '/ns/ctl'
