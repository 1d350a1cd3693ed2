"""Structural physics and model frames: spring-mass systems (and, as the project grows,
beams, modal analysis and measured-data I/O)."""

from .spring_mass import spring_mass_space

__all__ = ["spring_mass_space"]
