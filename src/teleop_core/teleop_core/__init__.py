"""teleop_core: the ROS-free numerics of the bilateral teleoperation testbed.

Arm dynamics, the RBF network, control laws, delay profiles and the delay line, force models,
scenarios, the monolithic simulation, metrics and figures. Nothing here imports rclpy.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

__version__ = '0.1.0'


def _configure_kernel_cache() -> None:
    """Compiled kernels are cached on disk, in a folder named by a hash of this package's
    sources: numba's own cache does not notice when a kernel that another module calls has
    changed, so an upgraded package must never reuse an older build. NUMBA_CACHE_DIR, if set,
    wins."""
    if os.environ.get('NUMBA_CACHE_DIR'):
        return
    import numba

    root = Path(__file__).resolve().parent
    digest = hashlib.sha1()
    for path in sorted(root.rglob('*.py')):
        digest.update(path.relative_to(root).as_posix().encode())
        digest.update(path.read_bytes())
    base = os.environ.get('XDG_CACHE_HOME') or os.path.join(os.path.expanduser('~'), '.cache')
    numba.config.CACHE_DIR = os.path.join(base, 'teleop_core', f'kernels-{digest.hexdigest()[:16]}')


_configure_kernel_cache()
