import pytest

from tests.frames import helpers


@pytest.fixture(autouse=True)
def _clear_calls():
    helpers.CALLS.clear()
    yield
    helpers.CALLS.clear()
