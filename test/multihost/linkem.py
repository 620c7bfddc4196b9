"""A user-space network link emulator: an Ethernet bridge between two interfaces that delays,
jitters and drops frames, for kernels without ``sch_netem`` (``tc netem``).

    python linkem.py IF_A IF_B --control FILE

bridges IF_A and IF_B (raw AF_PACKET sockets, every frame both ways) and reads its settings
from the JSON file FILE whenever it changes: ``{"delay_ms": 20, "jitter_ms": 5, "loss": 0.02,
"cut": false, "seed": 1}``. Each frame is held for delay + N(0, jitter) (never less than 0,
never overtaking the frame before it, as netem without reordering), dropped with probability
``loss``, and every frame is dropped while ``cut`` is true. IPv4 UDP checksums are cleared
(veth leaves them to offload). On SIGTERM or SIGINT it writes its
counts (frames forwarded and dropped per direction) as JSON to ``FILE.stats`` and exits.

Run it inside a network namespace that holds both interfaces (the test's "link" namespace).
"""

from __future__ import annotations

import argparse
import heapq
import json
import os
import random
import select
import signal
import socket
import sys
import time
from pathlib import Path

ETH_P_ALL = 0x0003
PACKET_OUTGOING = 4


def _no_udp_checksum(frame: bytes) -> bytes:
    """IPv4 UDP frames leave a veth with the checksum still to be filled in (offloaded); sent
    on as they are, the receiver would drop them. Zero means "no checksum" in IPv4 UDP."""
    if len(frame) < 42 or frame[12:14] != b'\x08\x00':
        return frame
    ihl = (frame[14] & 0x0F) * 4
    if frame[23] != 17 or (int.from_bytes(frame[20:22], 'big') & 0x1FFF) != 0:
        return frame  # not UDP, or a later fragment (no UDP header)
    off = 14 + ihl + 6
    return frame[:off] + b'\x00\x00' + frame[off + 2:]


def _open(ifname: str) -> socket.socket:
    s = socket.socket(socket.AF_PACKET, socket.SOCK_RAW, socket.htons(ETH_P_ALL))
    s.bind((ifname, 0))
    s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 8 << 20)
    s.setsockopt(socket.SOL_SOCKET, socket.SO_SNDBUF, 8 << 20)
    s.setblocking(False)
    return s


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('if_a')
    ap.add_argument('if_b')
    ap.add_argument('--control', type=Path, required=True)
    args = ap.parse_args(argv)
    socks = {args.if_a: _open(args.if_a), args.if_b: _open(args.if_b)}
    other = {args.if_a: args.if_b, args.if_b: args.if_a}
    settings = {'delay_ms': 0.0, 'jitter_ms': 0.0, 'loss': 0.0, 'cut': False, 'seed': 1}
    mtime = 0.0
    rng = random.Random(1)
    queue: list[tuple[float, int, str, bytes]] = []
    last_release = {args.if_a: 0.0, args.if_b: 0.0}
    stats = {f'{a}->{b}': {'forwarded': 0, 'dropped_loss': 0, 'dropped_cut': 0}
             for a, b in other.items()}
    seq = 0
    stop = False

    def on_signal(signum: int, frame: object) -> None:
        nonlocal stop
        stop = True

    signal.signal(signal.SIGTERM, on_signal)
    signal.signal(signal.SIGINT, on_signal)
    ready = args.control.with_suffix('.ready')
    ready.write_text(str(os.getpid()))
    next_check = 0.0
    while not stop:
        now = time.monotonic()
        if now >= next_check:
            next_check = now + 0.01
            try:
                m = args.control.stat().st_mtime
                if m != mtime:
                    mtime = m
                    new = json.loads(args.control.read_text())
                    if new.get('seed', 1) != settings.get('seed'):
                        rng.seed(new.get('seed', 1))
                    settings.update(new)
            except (OSError, ValueError):
                pass
        timeout = 0.01
        if queue:
            timeout = max(0.0, min(timeout, queue[0][0] - now))
        readable, _, _ = select.select(list(socks.values()), [], [], timeout)
        now = time.monotonic()
        for s in readable:
            src = next(k for k, v in socks.items() if v is s)
            while True:
                try:
                    data, addr = s.recvfrom(65536)
                except BlockingIOError:
                    break
                if addr[2] == PACKET_OUTGOING:  # our own transmissions on this interface
                    continue
                key = f'{src}->{other[src]}'
                if settings['cut']:
                    stats[key]['dropped_cut'] += 1
                    continue
                if settings['loss'] > 0 and rng.random() < settings['loss']:
                    stats[key]['dropped_loss'] += 1
                    continue
                hold = max(0.0, rng.gauss(settings['delay_ms'], settings['jitter_ms'])) * 1e-3
                release = max(now + hold, last_release[src])  # no overtaking
                last_release[src] = release
                seq += 1
                heapq.heappush(queue, (release, seq, src, _no_udp_checksum(data)))
        now = time.monotonic()
        while queue and queue[0][0] <= now:
            _, _, src, data = heapq.heappop(queue)
            try:
                socks[other[src]].send(data)
                stats[f'{src}->{other[src]}']['forwarded'] += 1
            except OSError:
                stats[f'{src}->{other[src]}']['dropped_loss'] += 1
    args.control.with_suffix('.stats').write_text(json.dumps(stats))
    return 0


if __name__ == '__main__':
    sys.exit(main())
