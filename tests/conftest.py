"""Shared fixtures."""
import pytest


@pytest.fixture(scope="session")
def sq2d_out(tmp_path_factory):
    """One --out folder for every sq2d-* reproduction of the session: their ensembles' members are
    stored in its cache once and reused by every id (as a user's runs into one --out would be)."""
    return tmp_path_factory.mktemp("sq2d")
