"""Control laws behind one interface (:class:`Controller`), each one module that describes
itself and registers itself (:func:`register`); a package of its own adds laws through the
entry-point group ``teleop_testbed.laws`` (:func:`load_plugins`, run here after the built-ins).
Everything that lists laws (the scenario schema, the CLIs' choices, the benchmark's families,
the tuner's constraints, the docs' table) reads :data:`CONTROLLERS`."""

# the built-ins in the order the schema and the tables show them
from .proposed import KAPPA_MODES, ProposedController, ProposedGains
from .nuno import NunoController, NunoGains
from .case1 import Case1Controller, Case1Gains
from .case2 import Case2Controller, Case2Gains
from .case3 import Case3Controller, Case3Gains
from .wave import WaveController, WaveGains
from .tdpa import TdpaController, TdpaGains
from .fourchannel import FourChannelController, FourChannelGains
from .base import (CERTIFICATES, CONTROLLERS, ENTRY_POINT_GROUP, Controller, compiled,
                   load_plugins, make_controller, register)
from . import _dispatch  # noqa: F401  (compiles the shared entry point's module)

PLUGINS = load_plugins()

__all__ = ['CONTROLLERS', 'CERTIFICATES', 'ENTRY_POINT_GROUP', 'PLUGINS', 'Controller',
           'compiled', 'load_plugins', 'make_controller', 'register', 'Case1Controller',
           'Case1Gains', 'Case2Controller', 'Case2Gains', 'Case3Controller', 'Case3Gains',
           'NunoController', 'NunoGains', 'FourChannelController', 'FourChannelGains',
           'TdpaController', 'TdpaGains', 'WaveController', 'WaveGains',
           'ProposedController', 'ProposedGains', 'KAPPA_MODES']
