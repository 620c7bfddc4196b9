"""Robot models: the joint-space quantities a law and an engine need (:class:`ArmModel`).

``planar``: the paper's point-mass chains, compiled. ``urdf``: any serial arm from a URDF,
through Pinocchio (imported on first use: it is a large library).
"""

from .base import ArmModel, JointLimits
from .planar import ArmParams, PlanarArm

__all__ = ['ArmModel', 'JointLimits', 'ArmParams', 'PlanarArm']
