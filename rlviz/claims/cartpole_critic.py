"""The claims of lesson 08 (fitting V with a network on CartPole), as checks.

Each check takes numbers the lesson computed (errors against the ground truth at held-out
states, errors over refitting rounds, targets) and raises ``AssertionError`` with a sentence
when the claim does not hold.  ``tests/test_claims_cartpole_critic.py`` runs each on the
alternative the claim rules out and watches it fail.  Plain numpy: no JAX here.
"""

from __future__ import annotations

import numpy as np

from rlviz._validation import (as_evidence, as_evidence_of_one_shape, check_at_most, check_positive,
                               check_same_shape)

#: The largest z (standard errors) a check accepts.
MAX_Z = 100.0

__all__ = [
    "check_fit_beats_its_labels",
    "check_network_lowest_at_every_seed",
    "check_bootstrap_error_shrinks",
    "check_lambda_return_is_a_mixture",
]


def _fail(sentence: str):
    raise AssertionError(sentence)


def _upper(d: np.ndarray, z: float) -> float:
    return float(d.mean() + z * d.std(ddof=1) / np.sqrt(d.size))


def check_fit_beats_its_labels(network_errors, label_errors, constant_errors, *, z: float = 1.96) -> None:
    """The network's error against the truth is below its labels' own, and below half the mean label's.

    All three are squared errors at the same held-out states (one entry per state).  The claim
    holds when the upper end of the 95 % interval (``z`` standard errors over states) of the
    mean paired difference network - labels is below 0, and the same for network - half the
    mean label's error: the network has learned how the value depends on the state (it removes
    at least half of the error a constant leaves), which a network fitted on shuffled labels
    (the counterfactual) has not, even though its error is also below the labels'.
    """
    network, labels, constant = as_evidence_of_one_shape(
        {"network_errors": network_errors, "label_errors": label_errors, "constant_errors": constant_errors},
        ndim_max=1)
    if network.size < 2:
        raise ValueError("network_errors needs at least 2 held-out states for an interval")
    z = check_at_most(check_positive(z, "z"), "z", MAX_Z)
    upper = _upper(network - labels, z)
    if not upper < 0:
        _fail(f"the network's error is not below its labels' (mean difference up to {upper:+.2f})")
    upper = _upper(network - 0.5 * constant, z)
    if not upper < 0:
        _fail(f"the network's error is not below half the mean label's (mean difference up to {upper:+.2f}): "
              "it has not learned how the value depends on the state")


def check_network_lowest_at_every_seed(errors, methods, n_episodes, *, from_episodes: int) -> None:
    """At every dataset size from ``from_episodes`` episodes on, the network's error is the lowest at every seed.

    An ordering of the seeds, not a test that the network's mean error is lower: with 3 seeds, 3 of 3 is
    weak evidence (a sign test's one-sided p is 1/8).

    ``errors`` is (methods, sizes, seeds), mean squared errors against the truth; ``methods``
    names its rows and must contain ``"network"``.
    """
    errors = as_evidence(errors, "errors", ndim_min=3, ndim_max=3)
    methods = tuple(methods)
    if len(methods) != errors.shape[0] or "network" not in methods:
        raise ValueError(f"methods must name the {errors.shape[0]} rows of errors, one of them 'network'")
    n_episodes = as_evidence(n_episodes, "n_episodes", ndim_max=1)
    if n_episodes.shape != (errors.shape[1],):
        raise ValueError(f"n_episodes must give the {errors.shape[1]} dataset sizes of errors")
    sizes = np.flatnonzero(n_episodes >= from_episodes)
    if sizes.size == 0:
        raise ValueError(f"no entry of n_episodes reaches from_episodes = {from_episodes}: no size to check")
    net = methods.index("network")
    for i in sizes:
        others = np.delete(errors[:, i, :], net, axis=0)
        if not (errors[net, i, :] < others.min(axis=0)).all():
            _fail(f"with {n_episodes[i]:g} episodes the network's error is not the lowest at every seed: "
                  f"{errors[net, i, :].round(1)} against the best other {others.min(axis=0).round(1)}")


def check_bootstrap_error_shrinks(squared_errors, *, z: float = 3.0) -> None:
    """Bootstrapping from an untrained network is wrong at first, and its error shrinks round after round.

    ``squared_errors`` is (rounds + 1, states): each held-out state's squared error
    :math:`(\\hat V^{(k)}(s_j) - V^\\pi(s_j))^2`, estimated without the truth's noise
    (:func:`rlviz.studies.cartpole_value.squared_errors`, ``BootstrapRounds.squared``), round 0 the
    untrained network.  From one fitted network per round (one seed), each entry mixes the critic's
    bias with the network's fitting variance: the check is on the error, not on the bias alone.
    The claim, on its mean over states (the mean squared error, in which errors of opposite sign
    at different states cannot cancel): round 0's is more than ``z`` standard errors (over states)
    above 0; it falls at every round; and the last round's is below the first's by more than ``z``
    standard errors of the paired difference.  A critic that is already converged (no measurable
    error at round 0) fails, and so does one whose mean error shrinks while its errors of opposite
    sign at different states grow.  It does not test the targets' end rules: from a critic that starts
    below the truth with every reward positive (CartPole's), a target that bootstraps through a
    termination climbs too.
    """
    squared = as_evidence(squared_errors, "squared_errors", ndim_min=2, ndim_max=2)
    if squared.shape[0] < 2 or squared.shape[1] < 2:
        raise ValueError(f"squared_errors must be (rounds + 1, states) with at least 2 of each; got {squared.shape}")
    z = check_at_most(check_positive(z, "z"), "z", MAX_Z)
    mean = squared.mean(axis=1)
    se = squared.std(axis=1, ddof=1) / np.sqrt(squared.shape[1])
    if not mean[0] > z * se[0]:
        _fail(f"the starting critic shows no measurable error (mean squared error {mean[0]:+.2f} ± {se[0]:.2f}): "
              "there is none to shrink")
    if not (np.diff(mean) < 0).all():
        _fail(f"the mean squared error does not fall at every round: {mean.round(2)}")
    gain = squared[0] - squared[-1]
    if not gain.mean() > z * gain.std(ddof=1) / np.sqrt(gain.size):
        _fail(f"the error after the last round is not measurably below the first (mean squared error "
              f"{mean[0]:.2f} -> {mean[-1]:.2f})")


def check_lambda_return_is_a_mixture(direct, mixture, weights, *, rtol: float = 1e-9) -> None:
    """Each lambda-return equals the mixture of n-step targets whose weights sum to 1.

    ``direct`` holds :math:`G^\\lambda` from its recursion, ``mixture`` the weighted sums of the
    n-step targets, of one shape (a value, or (lambdas, rollouts)); ``weights`` one row of weights per
    lambda (:func:`rlviz.studies.cartpole_value.lambda_mixture`).  Every entry must agree.
    """
    direct = as_evidence(direct, "direct", ndim_min=0, ndim_max=2)
    mixture = as_evidence(mixture, "mixture", ndim_min=0, ndim_max=2)
    check_same_shape(direct, "direct", mixture, "mixture")
    weights = as_evidence(weights, "weights", ndim_max=2)
    weights = weights[None] if weights.ndim == 1 else weights
    if weights.shape[0] != (direct.shape[0] if direct.ndim == 2 else 1):
        raise ValueError(f"weights must have one row per row of direct; got {weights.shape[0]} rows for "
                         f"direct of shape {direct.shape}")
    rtol = check_at_most(check_positive(rtol, "rtol"), "rtol", 1.0)
    sums = weights.sum(axis=1)
    if (weights < 0).any() or not (np.abs(sums - 1.0) < 1e-9).all():
        _fail(f"the weights are not a mixture (they sum to {sums.round(6)}, smallest {weights.min():.3g})")
    gap = np.abs(direct - mixture)
    worst = int(np.argmax(gap - rtol * np.maximum(1.0, np.abs(direct))))
    if not (gap <= rtol * np.maximum(1.0, np.abs(direct))).all():
        _fail(f"the lambda-return {direct.flat[worst]:.10f} differs from the mixture of n-step targets "
              f"{mixture.flat[worst]:.10f}")
