"""Discrimination nets from knowledge bases, lazy nets, and the objectives J."""

from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from frames import KnowledgeBase
from models.modal import ModalData
from models.space import beam_space
from search.net import discrimination_net, frame_net, tree_net
from search.objectives import modal_objective
from search.strategies import best_first, exhaustive, hill_climb

PARAMS = [("left", "right"), "added_mass"]


def test_the_beam_space_net_has_the_levels_of_fig7():
    net = discrimination_net(beam_space(), PARAMS, root="structure")
    g = net.graph
    assert set(g.successors("structure")) == {"cantilever", "supported", "clamped_supported"}
    assert list(g.successors("cantilever")) == ["cantilever_tip_mass"]
    assert "clamped_spring_supported" not in g  # outside R
    # eq. (19): LA = C(v) - C(v_j)
    assert {n: g.nodes[n]["LA"] for n in g} == {
        "structure": 2, "cantilever": 1, "supported": 1, "clamped_supported": 1,
        "cantilever_tip_mass": 0, "supported_added_mass": 0}
    # the paper's variant: each prototype reappears among its own children
    assert net.children("cantilever", 1) == ["cantilever", "cantilever_tip_mass"]
    assert net.children("cantilever", 2) == [] and net.children("clamped_supported", 1) == []
    conventional = discrimination_net(beam_space(), PARAMS, root="structure",
                                      self_children=False)
    assert conventional.children("cantilever", 1) == ["cantilever_tip_mass"]


def test_nets_with_parameters_skipped_use_edge_parameters():
    kb = KnowledgeBase()
    kb.create("root")
    kb.create("a", ["root"], slots={"v1": 1})
    kb.create("a_v3", ["a"], slots={"v3": 2})  # v2 left at its default
    kb.create("a_v2", ["a"], slots={"v2": 5})
    net = discrimination_net(kb, ["v1", "v2", "v3"], root="root")
    assert net.children("a", 1) == ["a", "a_v2"]  # v2 at level 2, self first
    assert net.children("a", 2) == ["a", "a_v3"]  # v3 one level further down
    assert net.graph.nodes["a_v3"]["LA"] == 1


def test_a_frame_placed_nowhere_is_an_error():
    kb = KnowledgeBase()
    kb.create("root")
    kb.create("lost", ["root"], slots={"colour": "red"})
    with pytest.raises(ValueError, match="'lost' specifies none"):
        discrimination_net(kb, ["v1"], root="root")


def test_frame_net_makes_only_the_frames_it_visits():
    kb = KnowledgeBase()
    made = []

    def children(frame, slot):
        depth = frame.get("depth")
        if depth == 6:
            return []
        out = [frame]  # the prototype first: self children
        for v in range(1, 10):
            name = f"{frame.name}.{v}"
            made.append(name)
            out.append(kb.create(name, [frame], slots={"depth": depth + 1, f"v{depth}": v}))
        return out

    root = kb.create("r", slots={"depth": 0})
    root.define("children", if_needed=children)
    target = (3, 1, 4, 1, 5, 9)

    def J(frame):
        digits = [frame.get(f"v{i}") if f"v{i}" in frame.slot_names() else 0 for i in range(6)]
        pairs = enumerate(zip(digits, target, strict=True))
        return 1 + sum((d != t) * 10.0 ** (6 - i) for i, (d, t) in pairs)

    result = best_first(frame_net(kb, "r"), J)
    assert result.J == 1 and result.evaluations == 10 + 5 * 9  # eq. (22), of 10^6 models
    assert len(made) < 10 * 6 * 9 + 1  # only the visited branches were ever created


def test_objective_equations_by_hand():
    x = np.array([0.0, 0.5, 1.0])
    phi = np.array([[0.0, 0.0], [0.7, 1.0], [1.0, -0.4]])
    measured = ModalData([2.0, 10.0], phi, x)
    model = ModalData([2.2, 9.0], phi, x)
    absolute = modal_objective(measured, kind="absolute")  # eq. (49)
    assert absolute(model) == pytest.approx(0.2**2 + 1.0**2)
    relative = modal_objective(measured, kind="relative", a=2.0, b=3.0)  # eq. (29)
    assert relative(model) == pytest.approx(2 * (0.04 / 4 + 1.0 / 100))
    weighted = modal_objective(measured, kind="absolute", a=[1.0, 0.0])  # eq. (8) a_i
    assert weighted(model) == pytest.approx(0.04)
    # a shape error enters through 1 - MAC
    bent = ModalData([2.0, 10.0], phi + np.array([[0, 0], [0.3, 0], [0, 0]]), x)
    mac_only = modal_objective(measured, kind="mac")
    e_m = (phi[:, 0] @ bent.shapes[:, 0]) ** 2 / (phi[:, 0] @ phi[:, 0]) / (
        bent.shapes[:, 0] @ bent.shapes[:, 0])
    assert mac_only(bent) == pytest.approx(1 - e_m)
    assert modal_objective(measured, n_modes=1, kind="absolute")(model) == pytest.approx(0.04)


def test_modes_are_paired_by_mac_not_by_index():
    x = np.linspace(0, 1, 7)
    s1, s2 = np.sin(np.pi * x), np.sin(2 * np.pi * x) + 0.01
    measured = ModalData([5.0, 6.0], np.column_stack([s1, s2]), x)
    model = ModalData([5.1, 5.9], np.column_stack([s2, s1]), x)  # the modes trade places
    by_mac = modal_objective(measured, kind="absolute")
    assert [(i, j) for i, j, _, _ in by_mac.terms(model)] == [(0, 1), (1, 0)]
    assert by_mac(model) == pytest.approx(0.9**2 + 0.9**2, abs=1e-6)  # MAC terms ~0
    by_index = modal_objective(measured, kind="absolute", pairing="index")
    assert [t[3] for t in by_index.terms(model)] == pytest.approx([1, 1], abs=1e-3)
    freq_only = modal_objective(measured.without_shapes(), kind="absolute")
    assert freq_only(model.without_shapes()) == pytest.approx(0.1**2 + 0.1**2)


@pytest.mark.parametrize("strategy", [best_first, hill_climb])
def test_previous_model_kept_and_nothing_counted_twice(strategy):
    tree = {"A": (0.5, {"A1": (0.2, {})}), "B": (3.0, {})}
    net = tree_net(tree)
    calls = []

    def J(key):
        calls.append(key)
        return net.graph.nodes[key]["J"]

    kept = strategy(net, J, threshold=0.3, previous="A1")
    assert not kept.searched and kept.name == "A1" and kept.evaluations == 1
    calls.clear()
    again = strategy(net, J, threshold=0.1, previous="A1")  # no longer good enough
    assert again.searched and again.name == "A1" and not again.exact
    assert sorted(calls) == ["A", "A1", "B"] and again.evaluations == 3  # A1 once


def test_executor_gives_the_serial_result():
    net = discrimination_net(beam_space(), PARAMS, root="structure")
    measured = beam_space()["supported_added_mass"].get("response")
    serial = exhaustive(net, modal_objective(measured))
    with ThreadPoolExecutor(3) as pool:
        parallel = exhaustive(discrimination_net(beam_space(), PARAMS, root="structure"),
                              modal_objective(measured), executor=pool)
    assert (parallel.name, parallel.J, parallel.evaluations) == (
        serial.name, serial.J, serial.evaluations)


def test_nan_objective_is_an_error():
    net = tree_net({"A": (1.0, {})})
    with pytest.raises(ValueError, match="'A' is NaN"):
        best_first(net, lambda key: float("nan"))
