"""Discrimination nets over model frames, objectives J, and best-first / hill-climb /
exhaustive search with the paper's convergence and cost theory."""

from .net import GraphNet, LazyNet, discrimination_net, frame_net, tree_net
from .objectives import ModalObjective, modal_objective
from .strategies import SearchResult, best_first, exhaustive, hill_climb, search

__all__ = ["GraphNet", "LazyNet", "ModalObjective", "SearchResult", "best_first",
           "discrimination_net", "exhaustive", "frame_net", "hill_climb", "modal_objective",
           "search", "tree_net"]
