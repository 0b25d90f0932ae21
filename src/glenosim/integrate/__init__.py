"""Runge-Kutta integration: checked Butcher tableaus, compiled steppers, fixed-step and adaptive drivers with
continuous or zero-order-hold control.

The paper's method is :data:`RKF45` (Fehlberg 4(5), propagating the 4th-order solution) with a fixed step;
:data:`DOPRI54` (Dormand-Prince 5(4), propagating 5th order) is the default of the adaptive driver.
"""

from glenosim.integrate.solve import Counters, IntegrationResult, Status, integrate_adaptive, integrate_fixed
from glenosim.integrate.tableau import (
    DOPRI54,
    RKF45,
    RKF54,
    Tableau,
    TableauError,
    check_tableau,
    dormand_prince54,
    fehlberg45,
)

__all__ = [
    "DOPRI54",
    "RKF45",
    "RKF54",
    "Counters",
    "IntegrationResult",
    "Status",
    "Tableau",
    "TableauError",
    "check_tableau",
    "dormand_prince54",
    "fehlberg45",
    "integrate_adaptive",
    "integrate_fixed",
]
