import warnings

import pytest

warnings.filterwarnings("ignore", category=DeprecationWarning)


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """A test that starts a PostgreSQL server is marked `postgres` by the fixture it uses."""
    for item in items:
        if "postgres_url" in getattr(item, "fixturenames", ()):
            item.add_marker(pytest.mark.postgres)


@pytest.fixture
def results_dir(tmp_path):
    return tmp_path / "results"


@pytest.fixture(scope="session")
def _reference_speed_cache(tmp_path_factory):
    """A machine-speed cache that holds the reference machine's own calibration for this machine."""
    from reachbench.execution.machine_speed import remember
    from reachbench.execution.reference_rates import shipped

    root = tmp_path_factory.mktemp("cache")
    rates = shipped()
    if rates is not None:
        remember(rates.calibration, root / "reachbench" / "machine-speed.json")
    return root


@pytest.fixture(autouse=True)
def machine_as_fast_as_the_reference(_reference_speed_cache, monkeypatch):
    """No test times this machine, in this process or in a `reachbench` it starts: the
    reference's rates price runs at machine speed 1 (tests that need another speed inject it)."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(_reference_speed_cache))
