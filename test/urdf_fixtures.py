"""URDFs the tests write themselves."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence


def point_mass_chain(masses: Sequence[float], lengths: Sequence[float],
                     rotational_inertia: float = 0.0) -> str:
    """The paper's planar arm as a URDF: link a is a point mass m_a at its far end (an optional
    small rotational inertia [kg m^2] about its centre), joint a rotates about -y, so that in
    the x-z plane, with gravity along -z, angles are measured from the horizontal, upwards, as
    in the planar model (its y is the URDF's z)."""
    lines = ['<?xml version="1.0"?>', '<robot name="point_mass_chain">', '  <link name="base"/>']
    parent = 'base'
    offset = 0.0
    i = float(rotational_inertia)
    for a, (m, l) in enumerate(zip(map(float, masses), map(float, lengths)), start=1):
        lines += [
            f'  <joint name="joint{a}" type="revolute">',
            f'    <parent link="{parent}"/><child link="link{a}"/>',
            f'    <origin xyz="{offset!r} 0 0" rpy="0 0 0"/><axis xyz="0 -1 0"/>',
            '    <limit lower="-6.3" upper="6.3" velocity="100" effort="1000"/>',
            '  </joint>',
            f'  <link name="link{a}"><inertial><origin xyz="{l!r} 0 0" rpy="0 0 0"/>',
            f'    <mass value="{m!r}"/><inertia ixx="{i!r}" ixy="0" ixz="0" iyy="{i!r}" '
            f'iyz="0" izz="{i!r}"/></inertial></link>',
        ]
        parent, offset = f'link{a}', l
    lines += [f'  <joint name="tip_joint" type="fixed"><parent link="{parent}"/>'
              '<child link="tip"/>', f'    <origin xyz="{offset!r} 0 0" rpy="0 0 0"/></joint>',
              '  <link name="tip"/>', '</robot>']
    return '\n'.join(lines) + '\n'


def write_point_mass_chain(path: Path, masses: Sequence[float], lengths: Sequence[float],
                           rotational_inertia: float = 0.0) -> Path:
    path.write_text(point_mass_chain(masses, lengths, rotational_inertia))
    return path
