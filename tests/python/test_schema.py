"""The one validator: typed tables and single values, with errors naming key, value, allowed."""

from __future__ import annotations

from dataclasses import dataclass

import pytest

import flexarm
from flexarm.config import load_scenario
from flexarm.scenario_tables import SimulationTable
from flexarm.schema import check_choice, check_number, param, read_table


@dataclass(frozen=True)
class Inner:
    gain: float = param(1.0, "N m/rad", nonzero=True)


@dataclass(frozen=True)
class Table:
    count: int = param(3, "how many", lo=1, hi=10)
    rate: float = param(2.0, "Hz", lo=0.0, lo_open=True)
    mode: str = param("a", "which", choices=("a", "b"))
    values: tuple[float, ...] = param((1.0, 2.0), "SI units")
    flag: bool = param(False, "on or off")
    inner: Inner = param(Inner, "a nested table")  # noqa: RUF009 - a dataclasses.field


def test_defaults_and_values_are_read_typed():
    t = read_table(Table, {"count": 4, "rate": 5, "values": [1, 2, 3], "inner": {}}, "t")
    assert t == Table(count=4, rate=5.0, values=(1.0, 2.0, 3.0))
    assert isinstance(t.rate, float) and t.inner.gain == 1.0
    with pytest.raises(dataclasses_frozen_error()):
        t.count = 5  # type: ignore[misc]


def dataclasses_frozen_error() -> type[Exception]:
    import dataclasses

    return dataclasses.FrozenInstanceError


@pytest.mark.parametrize(
    ("data", "message"),
    [
        (
            {"cuont": 1},
            "unknown key 't.cuont' (allowed here: count, flag, inner, mode, rate, values)",
        ),
        ({"count": 0}, "t.count must be an integer in [1, 10], got 0"),
        ({"count": 2.5}, "t.count must be an integer in [1, 10], got 2.5"),
        ({"count": True}, "t.count must be an integer in [1, 10], got True"),
        ({"rate": 0.0}, "t.rate must be finite and > 0, got 0.0"),
        ({"rate": float("inf")}, "t.rate must be finite and > 0, got inf"),
        ({"rate": "fast"}, "t.rate must be a number, got 'fast'"),
        ({"mode": "c"}, "t.mode must be one of a, b; got 'c'"),
        ({"values": [1, "x"]}, "t.values must be a list of numbers, got [1, 'x']"),
        ({"values": [1, float("nan")]}, "t.values must be finite, got [1.0, nan]"),
        ({"flag": 1}, "t.flag must be a boolean (true or false), got 1"),
        ({"inner": 3}, "t.inner must be a table, got 3"),
        ({"inner": {"gain": 0}}, "t.inner.gain must be non-zero, got 0.0"),
    ],
)
def test_errors_name_the_key_the_value_and_what_is_allowed(data, message):
    with pytest.raises(flexarm.InvalidParameterError) as info:
        read_table(Table, data, "t")
    assert str(info.value) == message


def test_the_error_class_can_be_chosen():
    with pytest.raises(flexarm.ScenarioError):
        read_table(Table, {"count": 0}, "t", error=flexarm.ScenarioError)


def test_single_values():
    assert check_number("x", 3, lo=0.0) == 3.0
    assert check_number("n", 3, integer=True) == 3
    with pytest.raises(
        flexarm.InvalidParameterError, match=r"^x must be a finite number >= 0, got 'a'$"
    ):
        check_number("x", "a", lo=0.0)
    with pytest.raises(
        flexarm.InvalidParameterError, match=r"^x must be finite and <= 1, got 2.0$"
    ):
        check_number("x", 2.0, hi=1.0)
    with pytest.raises(flexarm.InvalidParameterError, match=r"^m must be one of p, q; got 'r'$"):
        check_choice("m", "r", ("p", "q"))


def test_the_scenario_tables_are_read_by_it():
    s = load_scenario(overrides={"simulation.rate_hz": 500, "simulation.duration_s": 1.0})
    assert isinstance(s.tables.simulation, SimulationTable)
    assert s.tables.simulation.rate_hz == 500.0 and isinstance(
        s.data["simulation"]["rate_hz"], float
    )
    with pytest.raises(flexarm.ScenarioError) as info:
        load_scenario(overrides={"simulation.cvode_rtol": 0.5})
    assert str(info.value) == "simulation.cvode_rtol must be finite and in [1e-14, 0.01], got 0.5"
    with pytest.raises(flexarm.ScenarioError) as info:
        load_scenario(overrides={"simulation.cvode_method": "euler"})
    assert str(info.value) == "simulation.cvode_method must be one of bdf, adams; got 'euler'"
    with pytest.raises(flexarm.ScenarioError) as info:
        load_scenario(overrides={"controllers.lqr.r": 0.0})
    assert str(info.value) == "controllers.lqr.r must be finite and > 0, got 0.0"


def test_the_options_mapping_carries_every_simulation_key():
    sim = load_scenario(overrides={"simulation.cvode_method": "adams"}).tables.simulation
    opts = sim.options()
    assert opts == {
        "rate_hz": 1000.0,
        "duration_s": 2.0,
        "substeps": 1,
        "integrator": "rk4",
        "rtol": 1e-8,
        "atol": 1e-12,
        "method": "adams",
    }


def test_strict_upper_bound():
    assert check_number("band", 0.5, lo=0.0, lo_open=True, hi=1.0, hi_open=True) == 0.5
    with pytest.raises(
        flexarm.InvalidParameterError, match=r"^band must be finite and in \(0, 1\), got 1.0$"
    ):
        check_number("band", 1.0, lo=0.0, lo_open=True, hi=1.0, hi_open=True)


@dataclass(frozen=True)
class Listing:
    names: tuple[str, ...] = param(("a",), "which ones", choices=("a", "b"))


def test_a_list_of_strings_is_checked_against_its_choices():
    assert read_table(Listing, {"names": ["b", "a"]}, "t").names == ("b", "a")
    assert read_table(Listing, {}, "t").names == ("a",)
    for data, message in (
        ({"names": "a"}, "t.names must be a list of strings, got 'a'"),
        ({"names": ["a", 1]}, "t.names must be a list of strings, got ['a', 1]"),
        ({"names": ["a", "c"]}, "t.names entries must be among a, b; got 'c'"),
    ):
        with pytest.raises(flexarm.InvalidParameterError) as info:
            read_table(Listing, data, "t")
        assert str(info.value) == message
