"""Shared test settings: property tests are derandomised and the progress output does not
depend on the caller's environment, so CI runs are reproducible."""

import pytest
from hypothesis import settings

settings.register_profile("geoslope", derandomize=True, print_blob=True)
settings.load_profile("geoslope")


@pytest.fixture(autouse=True)
def _progress_from_the_terminal(monkeypatch):
    # the tests of the stage log expect the mode chosen from stderr, not a GEOSLOPE_PROGRESS
    # a developer or CI may have set
    monkeypatch.delenv("GEOSLOPE_PROGRESS", raising=False)
