"""The paper's memory-cost formulas, eqs. (24)-(28), counted on real knowledge bases."""

from itertools import product

import pytest

from frames.spaces import model_name, regular_space

CASES = [(n, L, k) for n in (2, 3, 5) for L in (1, 2, 3) for k in (0, 1, 4, 6)]


@pytest.mark.parametrize(("n", "L", "k"), CASES)
def test_storage_formulas(n, L, k):
    N = n**L  # eq. (20)
    models = [model_name(d) for d in product(range(n), repeat=L)]
    replicated = regular_space(n, L, k, inherit="none")
    common = regular_space(n, L, k, inherit="common")
    inherited = regular_space(n, L, k, inherit="all")
    sigma = replicated.count_values()
    assert sigma == N * (k + L)  # eq. (24)
    assert common.count_values() == N * L + k  # eq. (25)
    assert common.count_values() == n**L * L + k  # eq. (26)
    sigma2 = inherited.count_values()
    assert sigma2 == N + k  # eq. (27)
    assert sigma2 == pytest.approx(sigma / L - k * (N / L - 1))  # eq. (28)
    # the flattened copy of the inherited models is the replicated storage again
    assert inherited.flattened(models).count_values() == sigma


@pytest.mark.parametrize(("n", "L", "k"), [(3, 2, 4), (2, 3, 1)])
def test_the_layouts_hold_the_same_models(n, L, k):
    layouts = [regular_space(n, L, k, inherit=x) for x in ("none", "common", "all")]
    names = [f"s{i + 1}" for i in range(k)] + [f"v{j + 1}" for j in range(L)]
    for d in product(range(n), repeat=L):
        z = [[kb[model_name(d)].get(s) for s in names] for kb in layouts]
        assert z[0] == z[1] == z[2] == [float(i + 1) for i in range(k)] + list(d)


def test_bad_space_arguments():
    with pytest.raises(ValueError, match="inherit"):
        regular_space(2, 2, 1, inherit="some")
    with pytest.raises(ValueError, match="n=0"):
        regular_space(0, 2, 1)
