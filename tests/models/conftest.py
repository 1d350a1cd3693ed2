import pytest

from models.beam import Beam


@pytest.fixture
def strip():
    """A slender aluminum strip, 1 m x 20 mm x 5 mm."""
    return Beam(length=1.0, width=0.02, height=0.005, youngs_modulus=70e9, density=2700)
