"""The simulator's caches: compiled plant steps, fused loops, output maps, faulted and fail-safe plants.

They are keyed by what a plant *is* (its class, parameters, tyre contact and fault), not by the plant
object, so every plant built for the same car (a Design builds a fresh one per evaluation) shares its
entries.  The compiled functions themselves take the car's parameters as a run-time input
(:mod:`hasctl.model.parametric`) and are kept per *model* (:meth:`SimulationCache.model`): every car of a
sweep runs the one compiled plant step.  Nothing is stored on plant objects.  The cache holds the most recently used
``maxsize`` cars; :meth:`SimulationCache.clear` empties it.

Examples
--------
>>> import hasctl
>>> a = hasctl.PassiveSuspension(hasctl.parameters.thesis())
>>> b = hasctl.PassiveSuspension(hasctl.parameters.thesis())
>>> CACHE.entry(a) is CACHE.entry(b)
True
"""

from __future__ import annotations

from collections import OrderedDict

__all__ = ["SimulationCache", "CACHE", "plant_key"]


def plant_key(plant) -> tuple:
    """What makes two plants the same car: class, parameters, tyre contact, fault, fail-safe valve."""
    return (type(plant).__module__, type(plant).__qualname__, plant.params, plant.tyre_contact, plant.fault,
            plant.safe_valve)


class SimulationCache:
    """Per-car dictionaries of compiled functions, least recently used car evicted beyond ``maxsize``."""

    def __init__(self, maxsize: int = 32) -> None:
        self.maxsize = int(maxsize)
        self._cars: OrderedDict = OrderedDict()
        self._models: dict = {}

    def model(self, plant) -> dict:
        """The cache dictionary of ``plant``'s *model* (class, tyre contact, fault; any parameter values):
        the compiled parametric functions every car of the model shares."""
        from ..model.parametric import model_key

        return self._models.setdefault(model_key(plant), {})

    def entry(self, plant) -> dict:
        """The cache dictionary of ``plant``'s car (created empty on first use)."""
        key = plant_key(plant)
        d = self._cars.get(key)
        if d is None:
            d = self._cars[key] = {}
            while len(self._cars) > self.maxsize:
                self._cars.popitem(last=False)
        else:
            self._cars.move_to_end(key)
        return d

    def faulted(self, plant, fault):
        """``plant.faulted(fault)``, built once per car and fault."""
        d = self.entry(plant).setdefault("faulted", {})
        if fault not in d:
            d[fault] = plant.faulted(fault)
        return d[fault]

    def fail_safe(self, plant):
        """``plant.fail_safe()``, built once per car (and fault)."""
        d = self.entry(plant)
        if "fail_safe" not in d:
            d["fail_safe"] = plant.fail_safe()
        return d["fail_safe"]

    def clear(self) -> None:
        self._cars.clear()
        self._models.clear()

    def __len__(self) -> int:
        return len(self._cars)


#: the simulator's cache (:func:`hasctl.simulate` uses it)
CACHE = SimulationCache()
