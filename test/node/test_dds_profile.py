"""The Fast DDS defaults every node applies (teleop_ros/fastdds_profile.xml): a reliable
writer's heartbeat of 50 ms, so that waiting for a run's last samples to be acknowledged
takes a heartbeat, not Fast DDS's default 3 s; NACKs suppressed for 5 ms after a sample;
participant announcements every 250 ms; a profile file the user names wins."""

from __future__ import annotations

import subprocess
import sys
import xml.etree.ElementTree as ET

from teleop_ros import runner

NS = '{http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles}'


def test_the_profile_sets_a_50_ms_heartbeat_and_no_qos():
    root = ET.parse(runner.DDS_PROFILE).getroot()
    pubs = root.findall(f'{NS}publisher')
    assert len(pubs) == 1 and pubs[0].get('is_default_profile') == 'true'
    hb = pubs[0].find(f'{NS}times/{NS}heartbeatPeriod')
    assert (int(hb.find(f'{NS}sec').text), int(hb.find(f'{NS}nanosec').text)) == (0, 50_000_000)
    assert pubs[0].find(f'{NS}qos') is None  # every QoS policy stays the node's


def test_the_profile_suppresses_nacks_for_5_ms():
    """A nack suppression duration of 5 ms (Fast DDS's default 0 re-arms a timer, and wakes
    the event thread, on every publish; the profile's comment and the bench row say more)."""
    root = ET.parse(runner.DDS_PROFILE).getroot()
    d = root.find(f'{NS}publisher/{NS}times/{NS}nackSupressionDuration')
    assert (int(d.find(f'{NS}sec').text), int(d.find(f'{NS}nanosec').text)) == (0, 5_000_000)


def test_the_profile_announces_participants_every_250_ms():
    """SPDP every 250 ms, not every 3 s: processes of one launch that missed each other's
    first announcements meet within 250 ms (the launch-phases row of make bench)."""
    root = ET.parse(runner.DDS_PROFILE).getroot()
    parts = root.findall(f'{NS}participant')
    assert len(parts) == 1 and parts[0].get('is_default_profile') == 'true'
    lease = parts[0].find(f'{NS}rtps/{NS}builtin/{NS}discovery_config/{NS}leaseAnnouncement')
    assert (int(lease.find(f'{NS}sec').text), int(lease.find(f'{NS}nanosec').text)) == \
        (0, 250_000_000)
    assert parts[0].find(f'{NS}rtps/{NS}builtin/{NS}discovery_config/{NS}leaseDuration') is None


def _env_after_defaults(env):
    code = ('import os; from teleop_ros.runner import dds_defaults; dds_defaults(); '
            'print(os.environ.get("FASTRTPS_DEFAULT_PROFILES_FILE", ""))')
    return subprocess.run([sys.executable, '-c', code], env=env, capture_output=True,
                          text=True, check=True).stdout.strip()


def test_dds_defaults_applies_the_file_unless_one_is_named(tmp_path):
    import os
    base = {k: v for k, v in os.environ.items()
            if k not in ('FASTRTPS_DEFAULT_PROFILES_FILE', 'FASTDDS_DEFAULT_PROFILES_FILE')}
    assert _env_after_defaults(base) == runner.DDS_PROFILE
    mine = tmp_path / 'mine.xml'
    assert _env_after_defaults({**base, 'FASTRTPS_DEFAULT_PROFILES_FILE': str(mine)}) == str(mine)
    assert _env_after_defaults({**base, 'FASTDDS_DEFAULT_PROFILES_FILE': str(mine)}) == ''


def _start_a_publisher(env):
    code = ('import rclpy; from std_msgs.msg import String; '
            'from teleop_ros.runner import init_quietly; init_quietly(); '
            'n = rclpy.create_node("profile_check"); n.create_publisher(String, "t", 10); '
            'n.destroy_node(); rclpy.shutdown(); print("started")')
    return subprocess.run([sys.executable, '-c', code], env=env, capture_output=True,
                          text=True, timeout=60)


def test_fast_dds_parses_it(tmp_path, domain_id):
    """A node's participant loads the profile without an XML error (Fast DDS names a bad
    one: checked with a broken copy)."""
    import os
    env = {k: v for k, v in os.environ.items()
           if k not in ('FASTRTPS_DEFAULT_PROFILES_FILE', 'FASTDDS_DEFAULT_PROFILES_FILE')}
    env['ROS_DOMAIN_ID'] = str(domain_id)
    good = _start_a_publisher(env)
    assert good.returncode == 0 and 'started' in good.stdout, good.stderr
    assert 'XMLPARSER' not in good.stdout + good.stderr, good.stdout + good.stderr
    bad = tmp_path / 'bad.xml'
    bad.write_text(open(runner.DDS_PROFILE).read().replace('<sec>0</sec>', '<sec>zz</sec>'))
    broken = _start_a_publisher({**env, 'FASTRTPS_DEFAULT_PROFILES_FILE': str(bad)})
    assert 'XMLPARSER' in broken.stdout + broken.stderr  # (Fast DDS logs to stdout)
