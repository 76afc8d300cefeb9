"""Shared fixtures: every figure is closed after each test; ``@pytest.mark.cvode`` tests are
skipped, with the reason, when flexarm was built without SUNDIALS CVODE."""

from __future__ import annotations

from collections.abc import Iterator

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import pytest

import flexarm

_NO_CVODE = (
    "flexarm was built without SUNDIALS CVODE (flexarm.HAS_CVODE is False): install "
    "libsundials-dev and rebuild (`make test` does both)"
)


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Skip the ``@pytest.mark.cvode`` tests, with the reason, in a build without CVODE."""
    if flexarm.HAS_CVODE:
        return
    skip = pytest.mark.skip(reason=_NO_CVODE)
    for item in items:
        if item.get_closest_marker("cvode") is not None:
            item.add_marker(skip)


@pytest.fixture(autouse=True)
def _close_figures() -> Iterator[None]:
    yield
    plt.close("all")
