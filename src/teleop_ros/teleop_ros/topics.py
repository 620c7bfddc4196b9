"""Topic names: the contract between the nodes (DESIGN.md). All relative, so ``__ns`` and
``--ros-args -r`` remapping work as usual."""

from __future__ import annotations

CLOCK = '/clock'


def joint_states(side: str) -> str:
    return f'{side}/joint_states'


def wrench(side: str) -> str:
    return f'{side}/wrench'


def lockstep_input(side: str) -> str:
    """Lock-step: a step's state and wrench in one JointState, what the side's controller
    reads (:mod:`teleop_ros.lockstep_input` documents the fields)."""
    return f'{side}/lockstep_input'


def ee_pose(side: str) -> str:
    """Task-space runs only: geometry_msgs/PoseStamped, the side's tip in its arm's base frame
    (``<side>/<base link>``) [m], its orientation a unit quaternion; one per step, stamped as
    the step's joint state (plant_sim; :mod:`plant_sim.tip`)."""
    return f'{side}/ee_pose'


def ee_twist(side: str) -> str:
    """Task-space runs only: geometry_msgs/TwistStamped, the tip's velocity in the same frame:
    linear J(q) qdot [m/s], angular from the arm's spatial Jacobian [rad/s] (zeros for an arm
    without one: a device, a planar arm); one per step, with ``ee_pose``."""
    return f'{side}/ee_twist'


def effort_command(side: str) -> str:
    return f'{side}/effort_command'


def ros2_control_commands(side: str) -> str:
    return f'{side}_effort_controller/commands'


def controller_diagnostics(side: str) -> str:
    return f'{side}/controller/diagnostics'


def controller_mode(side: str) -> str:
    """std_msgs/String, transient-local, the last 100 changes: 'normal' or 'safe' (the channel
    watchdog: armed by the first channel message, or once it is overdue), on every change."""
    return f'{side}/controller/mode'


def controller_mode_events(side: str) -> str:
    """diagnostic_msgs/DiagnosticArray, one per mode change, stamped with the switch time on
    the controller's clock (so a record places the safe period exactly, even when the message
    arrives late): status[0].message 'safe' or 'normal', level WARN or OK, values
    ``silent_for_s`` (how long the channel had been silent [s]: since its last message, or
    since the start when none had come), ``watchdog_trips`` and ``reason``: for 'safe'
    ``never connected`` (no message ever came, and the first was overdue: the start + the
    delay bound d-bar + the timeout) or ``silent`` (after messages had flowed); for 'normal'
    ``waiting`` (no message yet, none overdue) or ``receiving``."""
    return f'{side}/controller/mode_events'


def robot_description(side: str) -> str:
    """std_msgs/String, reliable, transient-local (as robot_state_publisher's): the URDF of a
    side's arm (URDF arms), published once by plant_sim."""
    return f'{side}/robot_description'


def to_side(side: str) -> str:
    """What the relay delivers to ``side``: the other side's delayed joint states (or its
    law's payload, :mod:`teleop_ros.channel`)."""
    return f'channel/to_{side}/joint_states'


def from_side(side: str) -> str:
    """What ``side``'s controller sends into the channel when its law sends more than its
    arm's state (sensor_msgs/JointState; fields in :mod:`teleop_ros.channel`)."""
    return f'channel/from_{side}'


def delays_to(side: str) -> str:
    return f'channel/delays/to_{side}'


def other(side: str) -> str:
    return 'slave' if side == 'master' else 'master'
