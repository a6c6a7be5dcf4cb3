import warnings

import pytest

warnings.filterwarnings("ignore", category=DeprecationWarning)


@pytest.fixture
def results_dir(tmp_path):
    return tmp_path / "results"
