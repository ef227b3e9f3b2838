import pathlib

import pytest

DATA = pathlib.Path(__file__).parent / "data"


@pytest.fixture(scope="session")
def replication_path():
    return DATA / "replication_instance.npz"
