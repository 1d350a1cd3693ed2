"""The one rule for choosing among candidates by their evidence.

Each candidate has a criterion ``-2 ln(evidence)`` (Schwarz's BIC, or any approximation on
the same scale); its posterior probability is ``exp(-criterion / 2)`` normalised over the
candidates (equal prior odds).  Two candidates whose posterior odds are below
:data:`EQUIVALENT_ODDS` (Jeffreys' "strong" evidence starts at 10: Jeffreys, Theory of
Probability, 3rd ed., appendix B) are ones the data cannot tell apart; among such, the
simplest is the answer (Occam: fewest effects, then fewest parameters), and the others
are reported beside it.
"""

from __future__ import annotations

import math

__all__ = ["EQUIVALENT_ODDS", "probabilities", "simplest", "within_odds"]

EQUIVALENT_ODDS = 10.0


def probabilities(criteria):
    """{name: posterior probability} of {name: -2 ln evidence}."""
    low = min(criteria.values())
    weights = {n: math.exp(-0.5 * (c - low)) for n, c in criteria.items()}
    total = sum(weights.values())
    return {n: w / total for n, w in weights.items()}


def within_odds(criteria, reference):
    """The names whose evidence is within :data:`EQUIVALENT_ODDS` of ``reference``'s."""
    limit = criteria[reference] + 2 * math.log(EQUIVALENT_ODDS)
    return [n for n, c in criteria.items() if c <= limit]


def simplest(criteria, complexity):
    """The simplest of the candidates within the odds of the best: the least
    ``complexity(name)``, ties to the higher evidence."""
    best = min(criteria, key=criteria.get)
    return min(within_odds(criteria, best), key=lambda n: (complexity(n), criteria[n]))
