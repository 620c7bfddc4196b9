"""Robot descriptions as text: a generated URDF for a planar arm, and a URDF with every link and
joint renamed under a prefix (``<side>/``), as both arms of one graph need (the slave and the
master may be the same robot) and as plant_sim publishes them on ``<side>/robot_description``."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from typing import Iterable

from .errors import ScenarioError

__all__ = ['planar_urdf', 'prefixed_urdf']


def planar_urdf(lengths: Iterable[float], name: str = 'planar_arm') -> str:
    """A URDF of a planar arm: revolute joints about z, link i a box of its length [m]."""
    lengths = [float(v) for v in lengths]
    out = [f'<?xml version="1.0"?>', f'<robot name="{name}">', '  <link name="base"/>']
    parent, offset = 'base', 0.0
    for i, length in enumerate(lengths, start=1):
        out += [f'  <link name="link{i}">',
                '    <visual>',
                f'      <origin xyz="{length / 2:.9g} 0 0" rpy="0 0 0"/>',
                f'      <geometry><box size="{length:.9g} 0.05 0.05"/></geometry>',
                '    </visual>',
                '  </link>',
                f'  <joint name="joint{i}" type="revolute">',
                f'    <parent link="{parent}"/>',
                f'    <child link="link{i}"/>',
                f'    <origin xyz="{offset:.9g} 0 0" rpy="0 0 0"/>',
                '    <axis xyz="0 0 1"/>',
                '    <limit lower="-6.2832" upper="6.2832" effort="100" velocity="10"/>',
                '  </joint>']
        parent, offset = f'link{i}', length
    out += ['  <link name="tip"/>', '  <joint name="tip_joint" type="fixed">',
            f'    <parent link="{parent}"/>', '    <child link="tip"/>',
            f'    <origin xyz="{offset:.9g} 0 0" rpy="0 0 0"/>', '  </joint>', '</robot>']
    return '\n'.join(out) + '\n'


def prefixed_urdf(text: str, prefix: str) -> str:
    """The URDF with every link (and each joint's parent and child) named ``prefix + name``."""
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise ScenarioError('robot description', text[:40], f'a URDF ({exc})') from None
    for link in root.iter('link'):
        link.set('name', prefix + link.get('name', ''))
    for joint in root.iter('joint'):
        joint.set('name', prefix + joint.get('name', ''))
        for tag in ('parent', 'child'):
            el = joint.find(tag)
            if el is not None:
                el.set('link', prefix + el.get('link', ''))
    return ET.tostring(root, encoding='unicode')
