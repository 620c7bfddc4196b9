"""``teleop-bridge``: what it refuses before opening anything, plain TCP only with the test
flag, the exit statuses (2 with one line for a file it cannot use, 0 after SIGINT)."""

from __future__ import annotations

import contextlib
import secrets
import subprocess
import time

import pytest
import rclpy
import yaml
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

from bridge_sites import (ABORT, TIMEOUT, Proc, free_port, joint_state, write_deployment,
                          zenoh_session)
from helpers import localhost_context, on_path, spinning, wait_for_text, wait_until
from teleop_bridge.header import Header, encode_header

DOMAIN = 85
FLAG = '--allow-plain-tcp-for-tests'


def _bridge(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([on_path('teleop_bridge', 'teleop-bridge'), *args],
                          capture_output=True, text=True, timeout=120)


def test_help_exits_0():
    """``--help``, of the command and of ``run``: usage on stdout, status 0."""
    for args in ([], ['run']):
        res = _bridge(*args, '--help')
        assert res.returncode == 0 and 'usage: teleop-bridge' in res.stdout, res.stderr


def test_a_link_without_tls_is_refused_unless_the_test_flag_allows_it(pki, tmp_path):
    """No TLS files: status 2 and one line naming the flag; a TLS deployment with one tcp/
    locator: the same (``config`` checks as ``run`` does). ``config`` with the flag prints
    the plain session (its access control still default deny)."""
    plain = write_deployment(tmp_path / 'plain.yaml', None, free_port())
    mixed = write_deployment(tmp_path / 'mixed.yaml', pki, free_port())
    doc = yaml.safe_load(mixed.read_text())
    doc['sites']['robot']['listen'] = ['tcp/127.0.0.1:7447']
    mixed.write_text(yaml.safe_dump(doc))
    for cmd, dep, why in (('run', plain, 'no TLS configured'),
                          ('config', mixed, 'tcp/127.0.0.1:7447 is not a TLS')):
        res = _bridge(cmd, str(dep), '--site', 'robot')
        assert res.returncode == 2, res.stderr
        assert why in res.stderr and FLAG in res.stderr
        assert len(res.stderr.strip().splitlines()) == 1, res.stderr
    res = _bridge('config', str(plain), '--site', 'robot', FLAG)
    assert res.returncode == 0 and '"default_permission": "deny"' in res.stdout


def test_an_invalid_deployment_file_is_one_line_and_status_2(pki, tmp_path):
    dep = write_deployment(tmp_path / 'bad.yaml', pki, free_port())
    doc = yaml.safe_load(dep.read_text())
    doc['topics'][0]['relability'] = 'reliable'  # misspelt: a hole if it were ignored
    dep.write_text(yaml.safe_dump(doc))
    res = _bridge('run', str(dep), '--site', 'robot')
    assert res.returncode == 2 and 'relability' in res.stderr, res.stderr
    assert len(res.stderr.strip().splitlines()) == 1


@pytest.mark.timing
def test_with_the_flag_a_plain_link_carries_messages_and_sigint_ends_it_with_0(
        tmp_path, bridge_procs):
    """The robot's bridge on plain TCP (the flag): an operator session of the test puts a
    JointState, the robot's graph gets it, bytes unchanged; SIGINT: status 0."""
    port = free_port()
    dep = write_deployment(tmp_path / 'plain.yaml', None, port)
    robot = Proc(['run', str(dep), '--site', 'robot', FLAG], tmp_path / 'robot.log', DOMAIN)
    bridge_procs.append(robot)
    with contextlib.ExitStack() as stack:
        ctx = stack.enter_context(localhost_context(DOMAIN))
        node = rclpy.create_node('test_plain', context=ctx)
        got: list[bytes] = []
        sub = node.create_subscription(JointState, '/master/joint_states', got.append,
                                       QoSProfile(depth=100,
                                                  reliability=ReliabilityPolicy.BEST_EFFORT),
                                       raw=True)
        stack.enter_context(spinning(ctx, node))
        assert wait_until(lambda: sub.get_publisher_count() > 0, TIMEOUT), robot.text()
        session = stack.enter_context(contextlib.closing(
            zenoh_session(f'tcp/127.0.0.1:{port}', None)))
        pub = session.declare_publisher('master/joint_states')
        assert wait_until(lambda: pub.matching_status.matching, TIMEOUT), robot.text()
        probe, sid, seq = joint_state('probe-plain', 1.0), secrets.randbits(64), [0]

        def put() -> None:  # until the bridge's DDS writer has matched the reader too
            seq[0] += 1
            pub.put(probe, attachment=encode_header(Header(sid, seq[0], time.time_ns())))

        assert wait_until(lambda: probe in got or put(), TIMEOUT, 0.1), robot.text()
    wait_for_text(robot.log, 'plain link', TIMEOUT)
    assert robot.stop() == 0, robot.text()
    assert not [w for w in ABORT if w in robot.text()]


@pytest.mark.timing
def test_a_site_waiting_for_its_router_ends_with_0_on_sigint(pki, tmp_path, bridge_procs):
    """In router mode a site connects out and waits for the router; SIGINT while it waits:
    status 0."""
    dep = write_deployment(tmp_path / 'deploy.yaml', pki, free_port(), mode='router')
    site = Proc(['run', str(dep), '--site', 'operator'], tmp_path / 'operator.log', DOMAIN)
    bridge_procs.append(site)
    wait_for_text(site.log, 'the router is not reachable yet', TIMEOUT)
    assert site.stop() == 0, site.text()
    assert not [w for w in ABORT if w in site.text()]
