"""The plants, one module each, found by the registry as the controllers are.

Every module of this package that defines ``PLANT`` (a :class:`PlantKind`) is a plant: the
scenario's ``model.kind`` names it, and :attr:`flexarm.config.Scenario.plant_model` builds it.
Nothing else in flexarm branches on ``model.kind``: what differs between plants is in the
:class:`PlantModel` a module builds.

How to add a plant (e.g. ``statespace.py``)
-------------------------------------------
1. Write ``python/flexarm/plants/<module>.py`` with:

   * optionally a frozen dataclass of :func:`flexarm.schema.param` fields, the schema of its
     ``[model.<kind>]`` sub-table, added as a field of
     :class:`flexarm.scenario_tables.ModelTable`;
   * ``build(scenario) -> PlantModel``: what the loop drives (``loop_plant``, an object
     ``_core.simulate`` takes), its linearisation at rest (:class:`Linearization`, what every
     design works on), and the assumed-modes model where the plant has one;
   * optionally ``validate(scenario)``, raising ScenarioError for what its tables cannot
     check alone;
   * ``PLANT = PlantKind(kind=..., description=..., build=build, validate=...)``.
2. If the loop needs a new kind of C++ plant, the C++ recipe "Add a plant" in
   docs/architecture.md; a plant given by matrices needs none (``_core.LinearPlant``).
3. Test it in ``tests/python/test_plant_<module>.py``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Any

from flexarm import _core
from flexarm._discovery import discover, require_unique
from flexarm.exceptions import InvalidParameterError, ScenarioError
from flexarm.plants.linearization import Linearization

if TYPE_CHECKING:
    from flexarm.config import Scenario

__all__ = [
    "Linearization",
    "PlantKind",
    "PlantModel",
    "as_linearization",
    "get",
    "kinds",
    "refresh",
    "registry",
]


@dataclass(frozen=True, eq=False)
class PlantModel:
    """A scenario's plant, as the rest of flexarm uses it.

    Attributes
    ----------
    kind : str
        Its ``model.kind``.
    loop_plant : object
        What the C++ loop drives (``_core.simulate``'s ``model``): an AmmModel, a
        NonlinearModel or a LinearPlant.
    linearize : callable
        ``linearize() -> Linearization``, called once, when :attr:`linearization` is first
        read (a study that only runs the loop never needs it).
    is_linear : bool
        Whether the loop's plant is linear, so that the closed-loop modes and sampled-loop
        radii of the linearisation are those of the runs.
    amm : _core.AmmModel or None
        The assumed-modes model of the arm, where the plant is built on one (the paper's
        study, the exact beam, the mode shapes need it); None for a plant given by matrices.
    description : str
        One line for outputs ("the nonlinear model", ...).
    """

    kind: str
    loop_plant: Any
    linearize: Callable[[], Linearization] = field(repr=False)
    is_linear: bool
    amm: Any
    description: str

    @cached_property
    def linearization(self) -> Linearization:
        """The plant linearised at rest (exact for a linear plant): what the designs (LQR,
        Kalman filters, shapers, the delay and sampled-loop analyses) work on."""
        return self.linearize()


@dataclass(frozen=True)
class PlantKind:
    """What the registry knows about a plant module: its ``model.kind``, a one-line
    description, ``build(scenario) -> PlantModel``, an optional ``validate(scenario)``, and
    whether it is built on the AMM model of ``[beam]`` and ``[model]`` (``uses_amm``: then
    ``model.n_modes`` sizes its state, and ``Scenario.model`` is its model)."""

    kind: str
    description: str
    build: Callable[[Scenario], PlantModel]
    validate: Callable[[Scenario], None] | None = None
    uses_amm: bool = False
    order: int = 100


_REGISTRY: dict[str, PlantKind] = {}


def refresh() -> dict[str, PlantKind]:
    """Import every module of this package and collect their ``PLANT``."""
    found = discover(__path__, __name__, "PLANT", PlantKind)
    found.sort(key=lambda p: (p.order, p.kind))
    require_unique("plant", "kind", [p.kind for p in found])
    _REGISTRY.clear()
    _REGISTRY.update({p.kind: p for p in found})
    return _REGISTRY


def registry() -> dict[str, PlantKind]:
    """``model.kind`` -> :class:`PlantKind`, in listing order."""
    return _REGISTRY


def kinds() -> tuple[str, ...]:
    """The values ``model.kind`` takes."""
    return tuple(_REGISTRY)


def get(kind: str) -> PlantKind:
    """The plant of ``kind``. @raises ScenarioError naming the allowed ones."""
    try:
        return _REGISTRY[kind]
    except KeyError:
        raise ScenarioError(
            f"model.kind must be one of {', '.join(_REGISTRY)}; got {kind!r}"
        ) from None


def as_linearization(model: Any) -> Linearization:
    """``model`` as a :class:`Linearization`: itself, or an AmmModel's (for the functions that
    take either). @raises InvalidParameterError for anything else."""
    if isinstance(model, Linearization):
        return model
    if isinstance(model, _core.AmmModel):
        from flexarm.plants.amm import amm_linearization

        return amm_linearization(model)
    raise InvalidParameterError(
        "model must be a flexarm.AmmModel or a flexarm.plants.Linearization (e.g. "
        f"scenario.linearization), got {type(model).__name__}"
    )


refresh()
