"""Equation-error identification of M, C, K (filled by issue 5; see DESIGN.md)."""
