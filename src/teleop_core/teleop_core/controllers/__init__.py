"""Control laws behind one interface (:class:`Controller`), selectable by name."""

from .base import CONTROLLERS, Controller, make_controller
from .nuno import NunoController, NunoGains
from .proposed import KAPPA_MODES, ProposedController, ProposedGains
from . import _dispatch  # noqa: F401  (compiles the shared entry point's module)

__all__ = ['CONTROLLERS', 'Controller', 'make_controller', 'NunoController', 'NunoGains',
           'ProposedController', 'ProposedGains', 'KAPPA_MODES']
