"""The identification pipeline: model ID (search) -> heuristic estimates -> the model's FE
matrices as the a priori model -> equation-error parameter ID; and parameter ID alone.

All models of a space are put on one set of DOFs so their matrices compare entry by
entry (EF, eq. 62): a free-free Euler-Bernoulli FE model with a node at every sensor,
each support replaced by a stiff spring (``PENALTY`` times the largest stiffness entry
of the unsupported beam).  For the paper's six sensors (at multiples of L/21) that is a
uniform mesh of 21 elements, 44 DOFs.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from gap import diagnose
from models.beam import assemble
from models.measured.bending import set_aside
from paramid import EquationError, ParamIdError, ef, guyan

from .modelid import (
    ALPHA,
    DEFAULT_THRESHOLD,
    ModelIdentification,
    apriori_beam,
    identify_model,
    objective_for,
)

__all__ = ["PENALTY", "Identification", "ParameterEstimate", "apriori_beam", "common_fe",
           "errors", "identify", "parameter_only"]

PENALTY = 1e3
# the gap diagnosis's noise under the paper's threshold objective, which knows none
DIAGNOSIS_NOISE = (0.005, 0.05)


def _nodes(beams, positions, *, max_elements=40, min_elements=10):
    """Nodes at every sensor and at the segment ends of each of ``beams`` (attachments may
    sit inside elements: the assembly puts them there through the shape functions, so
    models with masses in different places still share one set of DOFs): the coarsest
    uniform mesh of at least ``min_elements`` that has a node at each (21 elements for the
    paper's sensors at multiples of L/21), else those points and the midpoints between
    them.  Uniform elements keep the entries that cancel between equal neighbours exactly
    zero, so EF never divides by round-off.  (A diagnosed local stiffness loss is a
    segment: without nodes at its ends the a priori model could not be assembled.)"""
    L = beams[0].length
    ends = [x for b in beams for sg in b.segments for x in (sg.start, sg.end)]
    points = np.concatenate([np.asarray(positions, dtype=float), ends])
    x = points / L
    for n in range(min_elements, max_elements + 1):
        if np.all(abs(x * n - np.round(x * n)) < 1e-3):
            nodes = np.linspace(0.0, L, n + 1)
            for p in ends:  # exactly on the segment's end
                nodes[int(np.argmin(abs(nodes - p)))] = p
            return nodes
    x = np.unique(np.concatenate([[0.0, L], points]))
    x = x[(x >= 0) & (x <= L)]
    keep = np.concatenate([[True], np.diff(x) > 1e-9 * L])
    x = x[keep]
    return np.unique(np.concatenate([x, 0.5 * (x[:-1] + x[1:])]))


def physical_basis(fe, beam):
    """The a priori model's own parameters, for :class:`paramid.EquationError`: a bending
    stiffness factor per element and every spring of ``beam`` in K; every point mass in M.
    The beam's own element masses stay fixed (its material and section are known), and
    so do the stiff springs standing for ideal supports (no data can tell 10^7 N/m from
    10^8)."""
    K = [(f"EI factor of element {e + 1}", fe.element_matrix(e, "K"), 1.0)
         for e in range(len(fe.nodes) - 1)]
    M = []
    physical = fe.extra["attachments"][:len(beam.attachments)]  # the penalties come after
    for a, n_w, n_t in physical:
        x = f"{a.position:.4g} m"
        # an attachment's value comes from a heuristic or a gap fit, not a handbook:
        # trusted ten times less than the beam's section and material
        w = ESTIMATE_WEIGHT
        if a.translational:
            K.append((f"translational spring at {x}", np.outer(n_w, n_w), a.translational, w))
        if a.rotational:
            K.append((f"rotational spring at {x}", np.outer(n_t, n_t), a.rotational, w))
        if a.mass:
            M.append((f"mass at {x}", np.outer(n_w, n_w), a.mass, w))
        if a.rotary_inertia:
            M.append((f"rotary inertia at {x}", np.outer(n_t, n_t), a.rotary_inertia, w))
    return {"K": K, "M": M} if M else {"K": K}


def common_fe(beam, positions, *, also=(), nodes=None):
    """(FEModel, indices of the measured deflection DOFs) on the common DOF set; the
    segment ends of the beams ``also`` (a truth to compare with) are nodes too, or the
    ``nodes`` given are used (another model's, to compare with it entry by entry)."""
    nodes = _nodes([beam, *also], positions) if nodes is None else nodes
    plain = assemble(beam.bare().with_ends("free", "free"), nodes=nodes)
    kt = PENALTY * np.max(np.diag(plain.K)[0::2])
    kr = PENALTY * np.max(np.diag(plain.K)[1::2])
    fe = assemble(beam.supports_as_springs(kt, kr), nodes=nodes)
    dofs = np.array([2 * int(np.argmin(abs(nodes - x))) for x in positions])
    # a sensor a little off its node (paper positions are rounded to 4 digits) is read
    # at the node
    return fe, dofs


def _paramid(measured, beam, identifier, also=()):
    if measured.shapes is None or measured.positions is None:
        raise ParamIdError(f"{measured.source}: parameter identification needs mode shapes "
                           f"at known positions")
    fe, dofs = common_fe(beam, measured.positions, also=also)
    basis = physical_basis(fe, beam)
    if identifier is None:
        identifier = EquationError(fix="none" if "M" in basis else "mass",
                                   regularization=REGULARIZATION)
    est = identifier.fit_modal(measured, fe.M, fe.K, dofs=dofs, basis=basis)
    return fe, est


# relative weight of staying near the a priori parameters (EquationError's regularization):
# at 10% noise on five modes, 0.3 keeps the element factors of a correct model within a
# few percent (tests/tvsid/test_pipeline.py, Fig. 10); estimated attachments (masses,
# springs) are held ten times more loosely, so a 30% error in an a priori added mass is
# corrected by at least half
REGULARIZATION = 0.3
ESTIMATE_WEIGHT = 0.1


@dataclass(frozen=True, eq=False)
class ParameterEstimate:
    """M and K identified (on the common DOFs of :func:`common_fe`) from an a priori
    model, the physical parameters found, the relative equation residual, and, against a
    known truth, the error measures of :func:`errors` (empty without one)."""

    M: np.ndarray
    K: np.ndarray
    apriori: object  # the a priori FEModel
    residual: float
    parameters: dict  # physical parameter label -> value
    errors: dict = field(default_factory=dict)

    @property
    def EF(self):  # noqa: N802 - the paper's name (eq. 62)
        return self.errors.get("EF")


@dataclass(frozen=True, eq=False)
class Identification(ModelIdentification):
    """A model identification, with the gap diagnosis (None when the model was exact or
    there was nothing to diagnose), the a priori beam the parameter ID started from and
    its estimate (None for frequency-only data).  ``to_dict()`` holds exactly the keys of
    ``tvsid identify --json``."""

    gap: object = None  # a gap.Diagnosis
    apriori_beam: object = field(default=None, repr=False)
    estimate: ParameterEstimate | None = field(default=None, repr=False)
    # the gap diagnosis found what the space lacks (an effect, or none explains the misfit)
    outside_space: bool = False
    # the measured modes no bending model can hold, each with its reason
    # (models.measured.bending.set_aside)
    set_aside: tuple = ()

    @classmethod
    def of(cls, model, gap, apriori_beam, estimate, set_aside=()):
        """One verdict: a model the diagnosis finds the space lacking for is not exact."""
        fields = {k: getattr(model, k) for k in (*ModelIdentification.KEYS, "result", "kb",
                                                 "judgement")}
        outside = gap is not None and gap.effect != "none"
        if outside:
            fields["exact"] = False
        return cls(**fields, gap=gap, apriori_beam=apriori_beam, estimate=estimate,
                   outside_space=outside, set_aside=tuple(set_aside))

    def to_dict(self):
        return super().to_dict() | {
            "outside_space": self.outside_space,
            "set_aside": list(self.set_aside),
            "gap": None if self.gap is None else self.gap.to_dict(),
            "parameters": None if self.estimate is None else
            {k: float(v) for k, v in self.estimate.parameters.items()}}


def parameter_only(measured, beam, *, truth=None, identifier=None):
    """Parameter ID alone from the a priori ``beam`` (held fixed in form): a
    :class:`ParameterEstimate`; with ``truth`` (a Beam) its error measures too (the
    truth's segment ends are then nodes of the common mesh as well)."""
    fe, est = _paramid(measured, beam, identifier, also=() if truth is None else (truth,))
    measures = {} if truth is None else errors(truth, measured.positions, fe, est.M_,
                                                est.K_, n_modes=measured.n_modes)
    return ParameterEstimate(est.M_, est.K_, fe, est.residual_, dict(est.parameters_),
                             measures)


def _relative(true, identified):
    """||identified - true||_F / ||true||_F."""
    return float(np.linalg.norm(identified - true) / np.linalg.norm(true))


def errors(truth, positions, apriori, M, K, *, n_modes=5):
    """How far the identified (M, K) are from the true structure's FE, on the a priori
    model's own DOFs (the truth is assembled on its nodes).

    Read first the modal errors ``frequency_error`` (largest relative error of the first
    ``n_modes`` frequencies of the identified model against the truth's) and ``mac_min``
    (smallest MAC of their shapes, paired by MAC): the response the matrices give.  Then
    ``M_error`` / ``K_error``: relative Frobenius errors of the condensed matrices below
    (on all DOFs the supports' penalty springs would hide every other entry); they weigh
    entries by size, and like EF miss a soft spring beside stiff element entries (a 100
    N/m tip spring missing: K off 0.4%, the first frequency 56%).  ``EF`` is eq. (62)
    for the paper's comparison: on the matrices Guyan-condensed onto the deflections at
    the sensors past the left end (the 5-DOF models of Fig. 8), where it is a sum of
    squared *relative* entry errors and so is ruled by the tiniest entries (a supported
    beam's mass at mid-span gave EF ~ 59, 93% of it one off-diagonal mass entry 0.35% of
    the diagonal that crosses zero at 0.502 L).
    ``EF_full``: eq. (62) on all DOFs; ``EF_apriori``: the a priori model's EF.
    """
    from models.modal import modal_analysis, pair_modes

    true_fe, dofs = common_fe(truth, positions, nodes=apriori.nodes)
    master = dofs[np.asarray(positions) > 1e-9 * truth.length]
    Mt, Kt = guyan(true_fe.M, true_fe.K, master)
    Mc, Kc = guyan(M, K, master)
    f_true, phi_true = true_fe.modes(n_modes)
    f_id, phi_id = modal_analysis(K, M, n_modes + 2)
    pairs = pair_modes(phi_true, phi_id, measured_hz=f_true, model_hz=f_id)  # not by index
    return {"EF": ef([Mt, Kt], [Mc, Kc]),
            "EF_apriori": ef([Mt, Kt], list(guyan(apriori.M, apriori.K, master))),
            "EF_full": ef([true_fe.M, true_fe.K], [M, K]),
            "M_error": _relative(Mt, Mc), "K_error": _relative(Kt, Kc),
            "frequency_error": float(max(abs(f_id[j] / f_true[i] - 1) for i, j, _ in pairs)),
            "mac_min": float(min(m for _, _, m in pairs))}


def identify(measured, space="beam", *, strategy="best-first", threshold=DEFAULT_THRESHOLD,
             truth=None, previous=None, kb=None, identifier=None, noise_freq=None,
             noise_shape=None, executor=None, diagnose_gap=True, kind="chi2", alpha=ALPHA,
             noise=None, objective=None, noise_prior=None):
    """Model ID then parameter ID of one measurement.

    ``noise_prior`` (a :class:`search.noise.NoisePrior`) bounds a noise level that
    nothing states (default the instrument prior).

    ``executor`` (a concurrent.futures Executor) evaluates search children and fits the
    diagnosis's candidates concurrently; the results are those of the serial run.

    Model ID by search, each model at its best fit against the noise (``kind="chi2"``:
    the file's, the stated ``noise_freq`` / ``noise_shape``, else estimated; see
    :func:`identify_model`); when the structure lies outside the space (the answer's fit
    fails at significance ``alpha``) the gap between the best model and the data is
    diagnosed (:func:`gap.diagnose`, with that noise; with a noise estimated off the answer
    itself, which leaves its fit untested, the diagnosis estimates it afresh from its
    candidates, the model as it is among them) and, when an effect explains it, the
    model is grown by that effect; its FE matrices are the a priori model of the
    parameter ID.  Returns an :class:`Identification`; frequency-only data gives the model
    alone (no matrices can be identified without shapes: ``estimate`` None).
    ``diagnose_gap=False`` leaves the diagnosis out (the paper's method alone).

    Only bending modes are identified: a mode whose sensors off the centreline move more
    than those on it (torsion; the file's ``offsets``) is set aside first, with its reason
    (``set_aside``; the model-free test of :func:`models.measured.bending.set_aside`: the
    space's models differ too much in shape for the nominal's tests).
    """
    measured, aside = set_aside(measured)  # the file's offsets: torsion
    if objective is None:
        objective = objective_for(kind, threshold=threshold, alpha=alpha,
                                  noise_freq=noise_freq, noise_shape=noise_shape, noise=noise,
                                  noise_prior=noise_prior)
    model = identify_model(measured, space, strategy=strategy, previous=previous, kb=kb,
                           executor=executor, objective=objective)
    levels = objective.gap_noise(model, noise_freq, noise_shape)
    if levels is not None:  # else the diagnosis estimates the noise afresh
        levels = tuple(d if v is None else v for v, d in zip(levels, DIAGNOSIS_NOISE,
                                                              strict=True))
    beam = apriori_beam(model.frame, model.added_mass)
    if measured.shapes is None or measured.positions is None:
        return Identification.of(model, None, beam, None, aside)
    gap = None
    if diagnose_gap and (levels is None or not model.exact) and measured.n_modes >= 3:
        noise_freq, noise_shape = levels or (None, None)
        known = None if levels is None or model.judgement is None else \
            model.judgement.noise  # the identification's own (its sources kept)
        if known is not None:
            noise_freq = noise_shape = None
        gap = diagnose(beam, measured, noise_freq=noise_freq, noise_shape=noise_shape,
                       noise=known, alpha=alpha, executor=executor,
                       noise_prior=getattr(objective, "prior", None))
        # one verdict: the model judged at the diagnosis's final noise (its discrepancy
        # included, when the noise was known and the diagnosis estimated one)
        model = objective.at_noise(model, gap.verdict.judgement.noise, measured)
        if gap.beam is not None:
            beam = gap.beam
    estimate = parameter_only(measured, beam, truth=truth, identifier=identifier)
    return Identification.of(model, gap, beam, estimate, aside)

