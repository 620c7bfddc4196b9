"""Parameter declaration from the core's schema, in one process."""

from __future__ import annotations

import pytest
from rclpy.node import Node
from rclpy.parameter import Parameter

from teleop_core.scenario import load_scenario, scenario_dict
from teleop_ros.params import ParameterError, declare_scenario, scenario_params


def test_declared_parameters_rebuild_the_scenario(ctx):
    """Every scenario key becomes a parameter with a description and unit; reading them back
    gives the same scenario."""
    scn = load_scenario('paper', ['controller.proposed.damping=[12, 8]', 'delay.scale=2'])
    node = Node('t', context=ctx, parameter_overrides=[
        Parameter(k, value=v) for k, v in scenario_params(scn).items()
        if not (isinstance(v, list) and not v)])
    got = declare_scenario(node)
    assert scenario_dict(got) == scenario_dict(scn)
    desc = node.describe_parameter('controller.proposed.damping')
    assert 'N m s/rad' in desc.description and '>= 0' in desc.additional_constraints
    dt = node.describe_parameter('plant_dt_s')
    assert dt.floating_point_range[0].from_value == 0.0 and dt.floating_point_range[0].to_value == 0.1
    node.destroy_node()


def test_integer_for_a_double_is_accepted(ctx):
    """YAML's 20 for a float key is fine (the schema converts; no type trap)."""
    node = Node('t2', context=ctx, parameter_overrides=[Parameter('duration_s', value=3)])
    assert declare_scenario(node).duration_s == 3.0
    node.destroy_node()


def test_bad_value_raises_parameter_error(ctx):
    node = Node('t3', context=ctx, parameter_overrides=[
        Parameter('controller.proposed.kappa', value='magic')])
    with pytest.raises(ParameterError, match='controller.proposed.kappa'):
        declare_scenario(node)
    node.destroy_node()
