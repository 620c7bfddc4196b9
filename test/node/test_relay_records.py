"""The relay's delay records (channel/delays/to_<side>) in lock-step: with an observer
expected (graph.expected_observers), every step's record is sent, even before the relay's
writer has matched the observer's reader (with lookahead the first L records go out with the
first state; plant_sim waits only for its own writers' matches); with none expected and none
matched, none is built."""

from __future__ import annotations

import pytest
from rclpy.parameter import Parameter

from delay_channel.relay_node import Relay
from teleop_core.scenario import load_scenario
from teleop_ros.params import scenario_params
from teleop_ros.wire import encode_joint_state


class _Unmatched:
    """A writer no reader has matched yet, that keeps what it is given."""

    def __init__(self) -> None:
        self.sent: list[bytes] = []

    def get_subscription_count(self) -> int:
        return 0

    def publish(self, data: bytes) -> None:
        self.sent.append(data)


@pytest.mark.parametrize('observers', [1, 0])
def test_records_sent_for_an_expected_observer_before_it_is_matched(ctx, observers):
    scn = load_scenario('paper', ['duration_s=2', f'graph.expected_observers={observers}'])
    relay = Relay(context=ctx, parameter_overrides=[
        Parameter(k, value=v) for k, v in scenario_params(scn).items()
        if not (isinstance(v, list) and not v)])
    try:
        records = {d: _Unmatched() for d in relay.pub_delay}
        relay.pub_delay.update(records)
        answers = {d: _Unmatched() for d in relay.pub}
        relay.pub.update(answers)
        names = relay.names['master']
        relay.on_state('forward', encode_joint_state(names, 0, 0, [0.0, 0.0], [0.0, 0.0],
                                                     [0.0, 0.0]))
        # the master's state of step 0 answers steps 0 .. L (L = 200 for the paper's d_m)
        assert len(answers['forward'].sent) == relay.lookahead['forward'] + 1 == 201
        assert len(records['forward'].sent) == (201 if observers else 0)
    finally:
        relay.destroy_node()
