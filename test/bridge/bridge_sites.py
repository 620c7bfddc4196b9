"""The bridge tests' helpers: a PKI layout, deployment files, free ports on 127.0.0.1, bridge
processes, Zenoh sessions for intruders. The fixtures that use them are in conftest.py beside.

DDS domains: each module that runs bridges takes domains no other test takes (the root
conftest hands out 100..232; Fast DDS refuses domains above 232, whose port numbers would
not fit): test_bridge_node 81, 82; test_router 83, 84; test_bridge_cli 85.
"""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import rclpy
import yaml
import zenoh
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState, TimeReference

from helpers import on_path

__all__ = ['Pki', 'free_port', 'routes', 'write_deployment', 'Proc', 'stop_all', 'zenoh_session',
           'Site',
           'joint_state', 'ABORT', 'JOINT_STATE', 'TIMEOUT']

#: what a bridge's stderr must never show
ABORT = ('Traceback', 'terminate called', 'Fatal Python error')
JOINT_STATE = 'sensor_msgs/msg/JointState'
#: how long a test waits for what must happen [s] (processes start slowly on a loaded machine)
TIMEOUT = 30.0


@dataclass(frozen=True)
class Pki:
    ours: Path    # ca.pem; operator, robot and router (robot, router reached at 127.0.0.1)
    other: Path   # another CA's ca.pem and its operator.pem: the same name, the wrong issuer

    def tls(self, name: str, folder: Path | None = None, ca: Path | None = None,
            certificate: bool = True) -> dict[str, Any]:
        """The ``transport/link/tls`` block of a Zenoh session holding ``name``'s
        certificate (``certificate=False``: none)."""
        folder = folder or self.ours
        block: dict[str, Any] = {'root_ca_certificate': str(ca or self.ours / 'ca.pem')}
        if certificate:
            pem, key = str(folder / f'{name}.pem'), str(folder / f'{name}.key')
            block.update(enable_mtls=True, listen_certificate=pem, listen_private_key=key,
                         connect_certificate=pem, connect_private_key=key)
        return block


def free_port() -> int:
    """A TCP port nothing listens on at 127.0.0.1 now (the OS's pick)."""
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


def routes() -> list[dict[str, Any]]:
    """The teleoperation pair: the master's state to the robot (reliable), the slave's back
    (best effort, the newest only)."""
    return [{'topic': '/master/joint_states', 'type': JOINT_STATE, 'from': 'operator',
             'to': 'robot', 'reliability': 'reliable', 'depth': 50},
            {'topic': '/slave/joint_states', 'type': JOINT_STATE, 'from': 'robot',
             'to': 'operator', 'reliability': 'best_effort', 'depth': 1}]


def write_deployment(path: Path, pki: Pki | None, port: int, mode: str = 'peer',
                     **extra: Any) -> Path:
    """A deployment file: the robot listens on ``port`` (the router does, in router mode),
    the operator connects; TLS from ``pki``, or none (``pki=None``: plain TCP)."""
    proto = 'tls' if pki else 'tcp'
    loc = f'{proto}/127.0.0.1:{port}'

    def files(name: str) -> dict[str, str]:
        return ({'certificate': str(pki.ours / f'{name}.pem'),
                 'private_key': str(pki.ours / f'{name}.key')} if pki else {})

    if mode == 'router':
        sites = {s: {**files(s), 'connect': [loc]} for s in ('operator', 'robot')}
        extra['router'] = {'name': 'router', **files('router'), 'listen': [loc]}
    else:
        sites = {'operator': {**files('operator'), 'connect': [loc]},
                 'robot': {**files('robot'), 'listen': [loc]}}
    doc = {'namespace': '/', 'mode': mode, 'sites': sites, 'topics': routes(),
           'clock': {'period_s': 0.5}, **extra}
    if pki:
        doc['ca'] = str(pki.ours / 'ca.pem')
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


class Proc:
    """A ``teleop-bridge`` process, its output in a log file."""

    def __init__(self, args: list[str], log: Path, domain_id: int | None = None) -> None:
        env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', NO_COLOR='1')
        if domain_id is not None:
            env['ROS_DOMAIN_ID'] = str(domain_id)
        self.log = log
        self._interrupted = False
        self._out = open(log, 'w')
        self.p = subprocess.Popen([on_path('teleop_bridge', 'teleop-bridge'), *args],
                                  stdout=self._out, stderr=subprocess.STDOUT, env=env)

    def text(self) -> str:
        return self.log.read_text()

    def interrupt(self) -> None:
        """One SIGINT (as one Ctrl-C), however often called."""
        if self.p.poll() is None and not self._interrupted:
            self._interrupted = True
            self.p.send_signal(signal.SIGINT)

    def stop(self, timeout: float = 20.0) -> int:
        """SIGINT, then the exit status (killed after ``timeout`` [s]: status -9)."""
        if self.p.poll() is None:
            self.interrupt()
            try:
                self.p.wait(timeout)
            except subprocess.TimeoutExpired:
                self.p.kill()
                self.p.wait()
        self._out.close()
        return self.p.returncode


def stop_all(procs: list[Proc]) -> list[int]:
    """SIGINT to all at once, then each one's exit status."""
    for p in procs:
        p.interrupt()
    return [p.stop() for p in procs]


def zenoh_session(connect: str, tls: dict[str, Any] | None) -> Any:
    """A Zenoh peer that only connects to ``connect`` (an intruder, or a test's own
    operator): no listener, no scouting."""
    conf = {'mode': 'peer', 'listen': {'endpoints': []},
            'connect': {'endpoints': [connect], 'timeout_ms': 0, 'exit_on_failure': False},
            'scouting': {'multicast': {'enabled': False}, 'gossip': {'enabled': False}},
            'transport': {'shared_memory': {'enabled': False},
                          'link': {'tls': tls or {}}}}
    return zenoh.open(zenoh.Config.from_json5(json.dumps(conf)))


def joint_state(name: str, k: float = 0.0) -> bytes:
    m = JointState(name=[name], position=[k], velocity=[-k], effort=[0.5])
    m.header.stamp.sec, m.header.frame_id = 7, 'probe'
    return serialize_message(m)


class Site:
    """The test's node on one site's domain: publishes ``out`` at 50 Hz (name ``legit``),
    records ``inp`` raw and the bridge's diagnostics and delays."""

    def __init__(self, ctx: Any, name: str, out: str, inp: str, reliable_out: bool) -> None:
        self.node = rclpy.create_node(f'test_{name}', context=ctx)
        rel = ReliabilityPolicy.RELIABLE if reliable_out else ReliabilityPolicy.BEST_EFFORT
        self.pub = self.node.create_publisher(JointState, out,
                                              QoSProfile(depth=50, reliability=rel))
        self.got: list[bytes] = []
        self.sub = self.node.create_subscription(
            JointState, inp, self.got.append,
            QoSProfile(depth=1000, reliability=ReliabilityPolicy.BEST_EFFORT), raw=True)
        self.diag: dict[str, str] = {}
        self.node.create_subscription(DiagnosticArray, '/diagnostics', self._on_diag, 50)
        self.delays: list[TimeReference] = []
        self.node.create_subscription(TimeReference, '/teleop_bridge/delays',
                                      self.delays.append, 1000)
        self.k = 0
        self.node.create_timer(0.02, self._tick)

    def _tick(self) -> None:
        self.k += 1
        self.pub.publish(joint_state('legit', float(self.k)))

    def _on_diag(self, msg: DiagnosticArray) -> None:
        for st in msg.status:
            if st.name.startswith('teleop_bridge'):
                self.diag = {kv.key: kv.value for kv in st.values}

    def count(self, reason: str) -> int:
        return int(self.diag.get(f'refused.{reason}', 0))
