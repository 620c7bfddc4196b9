"""``ros2 run teleop_master master_controller``: the master side's control law."""

from __future__ import annotations

import sys

from teleop_ros.controller_node import ControllerNode
from teleop_ros.runner import give_way_to_the_clock, run_node


class MasterController(ControllerNode):
    def __init__(self, **kwargs: object) -> None:
        super().__init__('master', **kwargs)


def main(args: list[str] | None = None) -> int:
    return run_node(lambda: give_way_to_the_clock(MasterController()), 'master_controller', args)


if __name__ == '__main__':
    sys.exit(main())
