"""Sim-to-real gap diagnosis (filled by issue 6; see DESIGN.md)."""
