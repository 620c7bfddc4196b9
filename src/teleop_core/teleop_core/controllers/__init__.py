"""Control laws behind one interface (:class:`Controller`), selectable by name."""

from .base import CONTROLLERS, Controller, make_controller
from .case1 import Case1Controller, Case1Gains
from .case2 import Case2Controller, Case2Gains
from .case3 import Case3Controller, Case3Gains
from .fourchannel import FourChannelController, FourChannelGains
from .nuno import NunoController, NunoGains
from .tdpa import TdpaController, TdpaGains
from .wave import WaveController, WaveGains
from .proposed import KAPPA_MODES, ProposedController, ProposedGains
from . import _dispatch  # noqa: F401  (compiles the shared entry point's module)

__all__ = ['CONTROLLERS', 'Controller', 'make_controller', 'Case1Controller', 'Case1Gains',
           'Case2Controller', 'Case2Gains', 'Case3Controller', 'Case3Gains', 'NunoController',
           'NunoGains', 'FourChannelController', 'FourChannelGains', 'TdpaController',
           'TdpaGains', 'WaveController', 'WaveGains',
           'ProposedController', 'ProposedGains', 'KAPPA_MODES']
