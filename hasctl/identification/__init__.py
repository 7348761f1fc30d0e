"""Grey-box identification: the nonlinear model's parameters fitted to measured records.

``load_record`` reads a rig's CSV or NPZ (:mod:`~hasctl.identification.record`); :func:`identify` fits
chosen fields of a :class:`~hasctl.model.parameters.Parameters` to one or more records by multiple
shooting on the full nonlinear plant (:mod:`~hasctl.identification.shooting`,
:mod:`~hasctl.identification.fit`); :mod:`~hasctl.identification.experiments` designs the excitations and
says which parameters each one identifies.
"""

from . import experiments
from .fit import FITTABLE, Identification, identify
from .record import Record, load_record, record_from_arrays, write_record

__all__ = ["experiments", "identify", "Identification", "FITTABLE", "Record", "load_record", "record_from_arrays",
           "write_record"]
