"""``make soak`` (``python bench/soak.py --minutes N``): a long real-time run, checked.

The paper scenario in real time for N minutes through ``teleop-launch --real-time --record BAG
--foxglove PORT``: the four nodes, the recorder, and the live Foxglove server with one WebSocket
client of this script's own that subscribes to the joint states and reads them to the end.
It prints:

- the resident memory (VmRSS) of every process of the run, a minute in and at the end, with the
  growth in %;
- per topic, the messages published (each publisher's own count: plant_sim's published steps,
  the controllers' commands, the relay's forwarded states, from their final status) against
  those recorded;
- the control periods missed and dropped, and sim time against wall time (plant_sim's rate
  summary);
- what the live client received.

It exits 1 on any loss (a topic recorded short of what was published, or a bag the recorder
says is incomplete), 0 otherwise; ``--doc`` also writes the table into docs/reliability.md's
``## Soak`` section. Traffic stays on this machine (discovery on localhost, the live server on
127.0.0.1).
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import random
import signal
import struct
import subprocess
import sys
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PAGE_MARK = '## Soak'


def rss_kib(pid: int) -> int | None:
    """A process's resident set [KiB], or None when it is gone."""
    try:
        for line in Path(f'/proc/{pid}/status').read_text().splitlines():
            if line.startswith('VmRSS:'):
                return int(line.split()[1])
    except OSError:
        return None
    return None


def run_pids(launcher: int, logs: Path) -> dict[str, int]:
    """The run's processes by name: the launcher and each node (its pid file)."""
    out = {'teleop-launch': launcher}
    for pid_file in sorted(logs.glob('*.pid')):
        try:
            out[pid_file.stem] = int(pid_file.read_text().split()[0])
        except (OSError, ValueError, IndexError):
            continue
    return out


def final_status(bag: Path) -> dict[str, dict[str, str]]:
    """Each node's last status on /diagnostics in the bag (name -> key -> value)."""
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.serialization import deserialize_message

    from teleop_bag.reader import BagReader
    out: dict[str, dict[str, str]] = {}
    for raw in BagReader(bag).raw(topics=['/diagnostics']):
        for st in deserialize_message(raw.data, DiagnosticArray).status:
            out[st.name.split(':')[0]] = {kv.key: kv.value for kv in st.values}
    return out


def published_counts(status: dict[str, dict[str, str]]) -> dict[str, tuple[int, str]]:
    """topic -> (messages its publisher says it published, who says so), where a node says."""
    out: dict[str, tuple[int, str]] = {}
    for node, values in status.items():
        for key, value in values.items():
            if not value.isdigit():
                continue
            if key.endswith(' published_steps'):
                side = key.split()[0]
                for t in (f'/{side}/joint_states', f'/{side}/wrench'):
                    out[t] = (int(value), node)
            elif key.startswith('published '):
                out[key.split(' ', 1)[1]] = (int(value), node)
    return out


async def _live_client(port: int, stop: threading.Event, got: dict) -> None:
    """One Foxglove client: subscribes to both arms' joint states, counts what it receives."""
    import websockets
    deadline = time.monotonic() + 60
    while True:
        try:
            ws = await websockets.connect(f'ws://127.0.0.1:{port}', max_size=None,
                                          subprotocols=['foxglove.sdk.v1'])
            break
        except OSError:
            if time.monotonic() > deadline:
                got['error'] = 'the live server never answered'
                return
            await asyncio.sleep(0.5)
    async with ws:
        subscribed: dict[int, str] = {}
        while not stop.is_set():
            try:
                frame = await asyncio.wait_for(ws.recv(), timeout=0.5)
            except asyncio.TimeoutError:
                continue
            except websockets.ConnectionClosed:
                break
            if isinstance(frame, str):
                msg = json.loads(frame)
                if msg.get('op') == 'advertise':
                    subs = []
                    for ch in msg['channels']:
                        got.setdefault('advertised', set()).add(ch['topic'])
                        if (ch['topic'] in ('/master/joint_states', '/slave/joint_states', '/tf')
                                and ch['topic'] not in subscribed.values()):
                            sid = len(subscribed) + 1
                            subscribed[sid] = ch['topic']
                            subs.append({'id': sid, 'channelId': ch['id']})
                    if subs:
                        await ws.send(json.dumps({'op': 'subscribe', 'subscriptions': subs}))
            elif frame and frame[0] == 0x01:
                sid = struct.unpack_from('<I', frame, 1)[0]
                topic = subscribed.get(sid, '?')
                got[topic] = got.get(topic, 0) + 1


def _pct(a: int | None, b: int | None) -> str:
    return '-' if not a or b is None else f'{100.0 * (b - a) / a:+.1f} %'


def soak(minutes: float, out: Path, port: int) -> tuple[int, str]:
    """Run it; (exit status, the report in Markdown)."""
    from teleop_bag.completeness import COMPLETENESS, RATE
    from teleop_bag.info import bag_info
    from teleop_bag.reader import BagReader

    duration = minutes * 60.0
    bag, logs = out / 'bag', out / 'logs'
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    domain = random.randint(100, 200)
    cmd = ['teleop-launch', '--real-time', '--duration', f'{duration:g}', '--record', str(bag),
           '--foxglove', str(port), '--out', str(out), '--domain-id', str(domain),
           '--no-figures']
    print('[soak] ' + ' '.join(cmd), file=sys.stderr, flush=True)
    t0 = time.monotonic()
    with open(out / 'launch.log', 'w') as log:
        proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=env)
    got: dict = {}
    stop = threading.Event()
    client = threading.Thread(target=lambda: asyncio.run(_live_client(port, stop, got)),
                              daemon=True)
    client.start()
    rss_start: dict[str, int | None] = {}
    rss_end: dict[str, int | None] = {}
    first_at = min(60.0, duration / 4)
    last_line = 0.0
    try:
        while proc.poll() is None:
            time.sleep(1.0)
            elapsed = time.monotonic() - t0
            pids = run_pids(proc.pid, logs)
            if not rss_start and elapsed >= first_at:
                rss_start = {n: rss_kib(p) for n, p in pids.items()}
            if rss_start:  # the newest sample while the processes live: the end's
                now = {n: rss_kib(p) for n, p in pids.items()}
                if all(v is not None for v in now.values()):
                    rss_end = now
            if elapsed - last_line >= 60.0:
                print(f'[soak] {elapsed / 60:5.1f} of {minutes:g} min', file=sys.stderr,
                      flush=True)
                last_line = elapsed
    except KeyboardInterrupt:
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=120)
    finally:
        stop.set()
        client.join(timeout=5)
    wall = time.monotonic() - t0
    status = 0 if proc.returncode == 0 else 1
    lines = [f'{PAGE_MARK}', '',
             f'`python bench/soak.py --minutes {minutes:g}` (`make soak MINUTES={minutes:g}`), '
             f'{time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())}: the paper scenario in real '
             f'time for {duration:g} s, recorded, served live to one Foxglove client. '
             f'teleop-launch exited {proc.returncode} after {wall:.0f} s wall.', '']
    lines += [f'| process | resident memory at {first_at:g} s [MiB] | at the end [MiB] | growth |',
              '|---|---|---|---|']
    for name in sorted(set(rss_start) | set(rss_end)):
        a, b = rss_start.get(name), rss_end.get(name)
        lines.append(f'| {name} | {"-" if a is None else f"{a / 1024:.1f}"} | '
                     f'{"-" if b is None else f"{b / 1024:.1f}"} | {_pct(a, b)} |')
    if not (bag / 'metadata.yaml').exists():
        lines += ['', 'No bag: the run did not finish (see launch.log).']
        return 1, '\n'.join(lines)
    info = bag_info(bag)
    held = {t['topic']: t['count'] for t in info['topics']}
    published = published_counts(final_status(bag))
    expected = {t: int(n) for t, n in BagReader(bag).teleop_metadata(COMPLETENESS).items()}
    lines += ['', '| topic | published | recorded | lost |', '|---|---|---|---|']
    lost_total = 0
    for topic in sorted(held):
        pub = published.get(topic, (expected.get(topic), ''))[0]
        lost = None if pub is None else pub - held[topic]
        lost_total += max(lost or 0, 0)
        lines.append(f'| `{topic}` | {"-" if pub is None else f"{pub:,}"} | {held[topic]:,} | '
                     f'{"-" if lost is None else f"{lost:,}"} |')
    if lost_total or any(ln.startswith('INCOMPLETE') for ln in info['completeness']):
        status = 1
    lines += ['', f'Lost: {lost_total:,} messages. ' + ' '.join(info['completeness'])]
    for name, values in BagReader(bag).metadata_records(RATE):
        due = max(int(values.get('periods_due', '1')), 1)
        missed, intervals = values.get('missed_periods', '?'), values.get('tick_intervals', '?')
        lines += ['', f"{name.split(' ', 1)[1]}: {values.get('sim_s')} s simulated in "
                  f"{values.get('wall_s')} s wall; {values.get('ticks')} ticks "
                  f"({values.get('ticks_per_s')} per second); {values.get('periods_caught_up')} "
                  f"periods caught up by late ticks; {missed} of {intervals} tick intervals "
                  f"over 2 ms; {values.get('periods_dropped')} of {due} periods dropped "
                  f"({values.get('time_lost_s')} s)."]
    shown = ', '.join(f'{t} {n:,}' for t, n in sorted(got.items()) if t.startswith('/'))
    lines += ['', f"Live client ({len(got.get('advertised', ()))} topics advertised), messages "
              f"received: {shown or 'none'}"
              + (f" ({got['error']})" if 'error' in got else '') + '.']
    if not shown:
        status = 1
    return status, '\n'.join(lines) + '\n'


def write_section(page: Path, section: str) -> None:
    """Put ``section`` in place of the page's soak section (at its end)."""
    text = page.read_text() if page.exists() else '# Reliability report\n'
    at = text.find('\n' + PAGE_MARK)
    head = text if at < 0 else text[:at + 1]
    page.write_text(head.rstrip('\n') + '\n\n' + section)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--minutes', type=float, default=30.0, help='how long [min] (default 30)')
    ap.add_argument('--out', type=Path, default=ROOT / 'runs' / 'soak',
                    help='folder for the bag, logs and report (default runs/soak)')
    ap.add_argument('--port', type=int, default=8799, help='the live server\'s port')
    ap.add_argument('--doc', action='store_true',
                    help='also write the table into docs/reliability.md (## Soak)')
    args = ap.parse_args(argv)
    if not args.minutes > 0:
        print(f'soak: --minutes must be > 0, got {args.minutes}', file=sys.stderr)
        return 2
    stamp = time.strftime('%Y%m%d-%H%M%S')
    out = args.out / stamp
    out.mkdir(parents=True)
    status, report = soak(args.minutes, out, args.port)
    (out / 'soak.md').write_text(report)
    print(report)
    print(f'[soak] {"no loss" if status == 0 else "FAILED: see above"}; {out}/soak.md',
          file=sys.stderr)
    if args.doc:
        write_section(ROOT / 'docs' / 'reliability.md', report)
    return status


if __name__ == '__main__':
    sys.exit(main())
