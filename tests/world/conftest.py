import pytest

from armpa_opt.world import whitsunday_map


@pytest.fixture(scope="session")
def whitsunday():
    return whitsunday_map()
