"""Discrimination nets over model frames and best-first / hill-climb / exhaustive search
(filled by issue 4; see DESIGN.md)."""
