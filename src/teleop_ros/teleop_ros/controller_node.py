"""The controller node of one side (teleop_master, teleop_slave): a thin shell over a core
:class:`~teleop_core.controllers.Controller`.

Inputs: ``<side>/joint_states`` and ``<side>/wrench`` from plant_sim, and
``channel/to_<side>/joint_states`` (the other side's state, delayed by the relay). Output:
``<side>/effort_command`` (JointState with name and effort [N m], stamped with the step it
answers), and optionally ``<side>_effort_controller/commands`` (std_msgs/Float64MultiArray, the
ros2_control JointGroupEffortController convention).

Lock-step: step k is computed once the local state and wrench stamped t_k and the relay's k-th
message have arrived (the relay sends exactly one message per step, in order). Real time: each
new local state is answered at once, with the newest remote state and wrench.
"""

from __future__ import annotations

from collections import deque

import numpy as np
from geometry_msgs.msg import WrenchStamped
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from teleop_core.scenario import build

from . import qos, topics
from .conversions import joint_names, make_joint_state, stamp_ns, step_of, wrench_force
from .params import declare_scenario

__all__ = ['ControllerNode']


class ControllerNode(Node):
    def __init__(self, side: str, **kwargs: object) -> None:
        super().__init__(f'{side}_controller', **kwargs)
        self.side, self.remote = side, topics.other(side)
        self.scenario = declare_scenario(self)
        setup = build(self.scenario)
        self.controller = setup.master_controller if side == 'master' else setup.slave_controller
        self.n = self.controller.arm.n
        self.tc = self.scenario.control_period_s
        self.mode = self.scenario.graph.mode
        self.names = joint_names(side, self.n)
        remote_cfg = getattr(self.scenario, self.remote)
        self.remote_q = np.array(remote_cfg.q0_rad, dtype=np.float64)
        self.remote_qd = np.array(remote_cfg.qd0_rad_s, dtype=np.float64)
        self.force = np.zeros(2)
        q = qos.for_mode(self.mode)
        self.pub = self.create_publisher(JointState, topics.effort_command(side), q)
        self.pub_ros2c = (self.create_publisher(Float64MultiArray,
                                                topics.ros2_control_commands(side), q)
                          if self.scenario.graph.ros2_control_commands else None)
        self.pub_diag = self.create_publisher(Float64MultiArray,
                                              topics.controller_diagnostics(side), qos.OBSERVER)
        self.states: dict[int, JointState] = {}
        self.wrenches: dict[int, WrenchStamped] = {}
        self.remotes: deque[JointState] = deque()
        self.next_step = 0
        self.rejected = 0
        qn = qos.reader_for_mode(self.mode, newest=True)
        self.create_subscription(JointState, topics.joint_states(side), self.on_state, qn)
        self.create_subscription(WrenchStamped, topics.wrench(side), self.on_wrench, qn)
        self.create_subscription(JointState, topics.to_side(side), self.on_remote, qn)
        self.get_logger().info(f'{side} controller {self.controller.name} ready ({self.mode})')

    # message -> arrays, with the checks every input gets
    def _arrays(self, msg: JointState) -> tuple[np.ndarray, np.ndarray] | None:
        if len(msg.position) != self.n or len(msg.velocity) != self.n:
            self.rejected += 1
            return None
        q, qd = np.array(msg.position), np.array(msg.velocity)
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(qd))):
            self.rejected += 1
            return None
        return q, qd

    def on_state(self, msg: JointState) -> None:
        if self.mode == 'lockstep':
            self.states[step_of(msg.header.stamp, self.tc)] = msg
            self._lockstep()
        else:
            self._answer(msg, self.force, self.remote_q, self.remote_qd)

    def on_wrench(self, msg: WrenchStamped) -> None:
        if self.mode == 'lockstep':
            self.wrenches[step_of(msg.header.stamp, self.tc)] = msg
            self._lockstep()
        else:
            f = wrench_force(msg)
            if np.all(np.isfinite(f)):
                self.force = f

    def on_remote(self, msg: JointState) -> None:
        if self.mode == 'lockstep':
            self.remotes.append(msg)
            self._lockstep()
        else:
            arr = self._arrays(msg)
            if arr is not None:
                self.remote_q, self.remote_qd = arr

    def _lockstep(self) -> None:
        while True:
            k = self.next_step
            if k not in self.states or k not in self.wrenches or not self.remotes:
                return
            state, wrench, remote = self.states.pop(k), self.wrenches.pop(k), self.remotes.popleft()
            arr = self._arrays(remote)
            if arr is not None:
                self.remote_q, self.remote_qd = arr
            self._answer(state, wrench_force(wrench), self.remote_q, self.remote_qd)
            self.next_step = k + 1

    def _answer(self, state: JointState, force: np.ndarray, q_r: np.ndarray,
                qd_r: np.ndarray) -> None:
        arr = self._arrays(state)
        if arr is None:
            return
        q, qd = arr
        norms = self.controller.estimate_norms()
        tau = self.controller.step(q, qd, q_r, qd_r, force)
        k = step_of(state.header.stamp, self.tc)
        if k % self.scenario.graph.diagnostics_every == 0:
            # [t_s, estimate norm 1, estimate norm 2, torque saturations, rejected messages]
            self.pub_diag.publish(Float64MultiArray(data=[
                stamp_ns(state.header.stamp) * 1e-9, norms[0], norms[1],
                float(self.controller.saturations), float(self.rejected)]))
        cmd = make_joint_state(self.names, 0.0, effort=tau)
        cmd.header.stamp = state.header.stamp  # the step it answers
        self.pub.publish(cmd)
        if self.pub_ros2c is not None:
            self.pub_ros2c.publish(Float64MultiArray(data=[float(v) for v in tau]))
