"""The controllers, one module each, found by the registry as pytest finds plugins.

Every module of this package that defines ``CONTROLLER`` (a :class:`Controller`) is a
controller: the scenario reads its TOML table, ``simulate``, ``sweep``, ``verify`` and the
report offer it, by its ``name``. Nothing else in Python lists the controllers.

How to add a controller (e.g. ``pd_saturated.py``)
--------------------------------------------------
1. Write ``python/flexarm/controllers/<module>.py`` with:

   * a frozen dataclass, the schema of its ``[controllers.<table>]`` table: one field per key,
     declared with :func:`flexarm.schema.param` (default, docstring with units, limits). The
     scenario validates the table with it (errors name the key, the value and what is
     allowed) and fills in the defaults when a scenario file leaves the table out;
   * ``build(scenario) -> _core controller``: the C++ controller from the scenario, reading
     ``scenario.tables.controllers[<table>]`` (the dataclass instance);
   * optionally ``reference_law(model, controller)``: the law written out independently in
     NumPy, ``u(k, x, theta_history) -> float``, which ``flexarm verify`` and the report
     compare the C++ loop against on the exact zero-order-hold map;
   * ``law_type`` (the ``_core`` class of its law) and ``realize(law, linearization)``, the
     law as a linear system (:mod:`flexarm.controllers.realization`: ``hub_pd``,
     ``state_feedback``, ``delayed_hub`` or its own matrices), or ``realize=None`` where it
     has none: every closed-loop analysis (modes, radii, the pre-run divergence check) then
     covers it;
   * ``CONTROLLER = Controller(name=..., description=..., build=build, params=<dataclass>,
     table=<table>, label=..., order=...)``.
2. Add its table with the paper's (or a sensible) default to ``scenarios/paper.toml`` if the
   printed scenario should show it (optional: the dataclass defaults are used otherwise).
3. Test it in ``tests/python/test_controllers.py``.

Nothing else in Python changes: config.py, simulation.py, the command line and the report
find the module through :func:`registry`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from flexarm._discovery import discover, require_unique
from flexarm.exceptions import ScenarioError

if TYPE_CHECKING:
    from flexarm.config import Scenario

__all__ = ["Controller", "build", "get", "refresh", "registry"]

#: u(k, x, theta history) -> u: a law written out in NumPy (see reference_law above).
ReferenceLaw = Callable[[int, Any, Any], float]


@dataclass(frozen=True)
class Controller:
    """What the rest of flexarm knows about a controller.

    Attributes
    ----------
    name : str
        How the command line, the scenario's sweep table and the report call it.
    description : str
        One line, for ``--help`` and the report.
    build : callable
        ``build(scenario)`` -> the C++ controller (``_core.PdController``, ...).
    params : type or None
        The frozen dataclass that is the schema of its TOML table (None: no parameters).
    table : str or None
        The table's name under ``[controllers]`` (None: no table).
    label : str
        Its name in the report's figures and tables.
    order : int
        Where it comes in listings (then by name).
    reference_law : callable or None
        ``reference_law(model, controller)`` -> ``u(k, x, theta_history)``, independent of the
        C++ law, for the verification against the exact discretisation.
    effective : callable or None
        ``effective(scenario)`` -> values derived from its table, added to the scenario's
        effective values (e.g. the DFS delay in samples).
    validate : callable or None
        ``validate(scenario)`` raises ScenarioError for what its table cannot check alone
        (e.g. a gain's length against the number of modes). It may read its own table and
        the non-controller tables, not another controller's: a scenario made by
        ``with_overrides`` runs it again only when one of those changed.
    law_type : type or None
        The ``_core`` class ``build`` returns (several modules may share one), by which
        :func:`flexarm.controllers.realization.realize` finds ``realize`` for a law.
    realize : callable or None
        ``realize(law, linearization) -> LawLoop``: the law as a linear system at the loop's
        rate (:mod:`flexarm.controllers.realization`), from which the closed-loop modes and
        radii of every analysis come; None where the law has none.
    """

    name: str
    description: str
    build: Callable[[Scenario], Any]
    params: type | None = None
    table: str | None = None
    label: str = ""
    order: int = 100
    reference_law: Callable[[Any, Any], ReferenceLaw] | None = None
    effective: Callable[[Scenario], dict[str, Any]] | None = None
    validate: Callable[[Scenario], None] | None = None
    law_type: type | None = None
    realize: Callable[[Any, Any], Any] | None = None


_REGISTRY: dict[str, Controller] = {}


def refresh() -> dict[str, Controller]:
    """Import every module of this package (its ``__path__``) and collect their
    ``CONTROLLER``: called once at import, and again by a test that adds a module."""
    found = discover(__path__, __name__, "CONTROLLER", Controller)
    found.sort(key=lambda c: (c.order, c.name))
    require_unique("controller", "name", [c.name for c in found])
    require_unique("controller", "table", [c.table for c in found if c.table is not None])
    _REGISTRY.clear()
    _REGISTRY.update({c.name: c for c in found})
    return _REGISTRY


def registry() -> dict[str, Controller]:
    """Controller name -> :class:`Controller`, in listing order (a live view)."""
    return _REGISTRY


def get(name: str) -> Controller:
    """The controller called ``name``. @raises ScenarioError naming the allowed ones."""
    try:
        return _REGISTRY[name]
    except KeyError:
        raise ScenarioError(
            f"controller must be one of {', '.join(_REGISTRY)}; got {name!r}"
        ) from None


def build(scenario: Scenario, name: str) -> Any:
    """The C++ controller ``name`` with the scenario's parameters."""
    return get(name).build(scenario)


refresh()
