"""teleop_bringup.forkstart: a node forked from a launcher that preloaded the nodes is the
same program as its executable (entry point, command line, environment, session, log, exit
status); a standby waits until released."""

from __future__ import annotations

import re
import subprocess
import sys
import textwrap
from pathlib import Path

from teleop_bringup.forkstart import ENTRY_POINTS

ROOT = Path(__file__).resolve().parents[2]


def test_entry_points_are_the_packages_console_scripts():
    scripts = {}
    for setup in (ROOT / 'src').glob('*/setup.py'):
        scripts.update(re.findall(r"'([\w-]+) = ([\w.]+:\w+)'", setup.read_text()))
    for exe, target in ENTRY_POINTS.items():
        assert scripts.get(exe) == target, (exe, scripts.get(exe))


# run in a fresh interpreter: a fork must come from a process without a ROS context
SCRIPT = textwrap.dedent('''
    import os, signal, subprocess, sys, time
    from pathlib import Path
    from teleop_bringup.forkstart import fork_node, preload, standby_node
    from teleop_bringup.launch import executable
    from teleop_core.scenario import load_scenario
    tmp = Path(sys.argv[1])
    preload(load_scenario('paper', []))
    exe = str(executable('delay_channel', 'relay'))
    # rcutils reads the log format from the environment at rclpy.init (C level)
    env = dict(os.environ, ROS_DOMAIN_ID=sys.argv[2],
               RCUTILS_CONSOLE_OUTPUT_FORMAT='forked {name}: {message}')

    def start(name, argv):
        with (tmp / f'{name}.log').open('w') as fh:
            return fork_node('relay', [exe, *argv], env, fh)

    # a standby runs nothing until released; one discarded ends with status 0, silent
    with (tmp / 'standby.log').open('w') as fh:
        standby = standby_node('relay', [exe, '--help'], env, fh)
    with (tmp / 'discarded.log').open('w') as fh:
        discarded = standby_node('relay', [exe, '--help'], env, fh)
    time.sleep(0.5)
    print('waiting', standby.proc.poll(), (tmp / 'standby.log').read_text() == '')
    print('released', standby.release().wait(60))
    discarded.discard()
    print('discarded', discarded.proc.wait(60), (tmp / 'discarded.log').read_text() == '')
    helped = start('help', ['--help'])
    print('help', helped.wait(60))
    bad = start('bad', ['--ros-args', '--params-file', str(tmp / 'nowhere.yaml')])
    print('bad', bad.wait(60))
    running = start('running', ['--ros-args', '-p', 'graph.mode:=lockstep'])
    try:
        running.wait(1.0)
        print('wait did not time out')
    except subprocess.TimeoutExpired:
        print('still running')
    print('own session', os.getsid(running.pid) == running.pid)
    time.sleep(1.0)
    os.killpg(running.pid, signal.SIGINT)
    print('stopped', running.wait(20))
    import threading
    ev = threading.Event()
    th = threading.Thread(target=ev.wait)
    th.start()
    try:
        with open(os.devnull, 'w') as fh:
            fork_node('relay', [exe, '--help'], env, fh)
        print('forked beside a thread')
    except RuntimeError:
        print('refused beside a thread')
    ev.set()
    th.join()
''')


def test_a_forked_node_runs_as_its_executable(tmp_path, domain_id):
    p = subprocess.run([sys.executable, '-c', SCRIPT, str(tmp_path), str(domain_id)],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stdout + p.stderr
    out = p.stdout.splitlines()
    assert out == ['waiting None True', 'released 0', 'discarded 0 True', 'help 0', 'bad 2',
                   'still running', 'own session True', 'stopped 0', 'refused beside a thread'], \
        p.stdout + p.stderr
    assert (tmp_path / 'standby.log').read_text().startswith('usage: relay')
    # --help printed by the node as `relay`, from its own argv[0], into its own log
    assert (tmp_path / 'help.log').read_text().startswith('usage: relay')
    assert 'nowhere.yaml' in (tmp_path / 'bad.log').read_text()
    running = (tmp_path / 'running.log').read_text()
    # the node's own log line, in the format the environment given to it says
    assert 'forked delay_channel: relay: d_m' in running and 'Traceback' not in running, running
