"""Nonlinear plants: the hydraulic active suspension, the passive car and the ideal-force car."""

from .base import Plant
from .hydraulic import HydraulicSuspension
from .passive import IdealForceSuspension, PassiveSuspension
from .quarter_car import MECH_STATES, QuarterCar

__all__ = ["Plant", "HydraulicSuspension", "PassiveSuspension", "IdealForceSuspension", "QuarterCar",
           "MECH_STATES"]
