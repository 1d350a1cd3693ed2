"""Structural physics and model frames: beams (Euler-Bernoulli and Timoshenko FE, closed
forms), spring-mass systems, modal analysis, modal data and its files, measured FRFs and
their modal extraction, and the paper's model spaces built on frames/."""

from .beam import Attachment, Beam, FEModel, Segment, assemble, fe_modal_data
from .exact import exact_modal_data, frequencies, mode_shape
from .measured.ema import ExtractionError, extract, extract_modes
from .measured.frf import FRFs, read_frf, write_frf
from .measured.io import read_modal, write_modal
from .modal import (
    ModalData,
    ModalDataError,
    comac,
    corrupt,
    mac,
    modal_analysis,
    normalize_shapes,
    pair_modes,
)
from .space import beam_space
from .spring_mass import appendix_space, chain_matrices, spring_mass_space

__all__ = [
    "FRFs", "Attachment", "Beam", "ExtractionError", "FEModel", "ModalData", "ModalDataError",
    "Segment", "appendix_space", "assemble", "beam_space", "chain_matrices", "comac",
    "corrupt", "exact_modal_data", "extract", "extract_modes", "fe_modal_data", "frequencies",
    "mac", "modal_analysis", "mode_shape", "normalize_shapes", "pair_modes", "read_frf",
    "read_modal", "spring_mass_space", "write_frf", "write_modal",
]
