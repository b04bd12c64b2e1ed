"""Lesson 09's exercise: one gradient step of the critic's loss on its output layer.

The critic's loss is the lecture's :math:`\\mathcal L(\\phi) = \\frac12 \\sum_k (\\hat V_\\phi(s_k) - y_k)^2`
(:func:`rlviz.nets.value_loss`).  With the last hidden layer's activations :math:`h_k` held fixed,
:math:`\\hat V(s_k) = h_k^\\top w + b`, so :math:`\\partial\\mathcal L/\\partial w = \\sum_k (\\hat V(s_k) - y_k)\\, h_k`
and :math:`\\partial\\mathcal L/\\partial b = \\sum_k (\\hat V(s_k) - y_k)`; one step of gradient descent is
:math:`(w, b) \\leftarrow (w, b) - \\eta\\, \\nabla \\mathcal L`.  The reference is written in numpy (``import rlviz``
does not load JAX); ``tests/test_cartpole_exercises.py`` checks it against ``jax.grad`` of
:func:`rlviz.nets.value_loss`.
"""

from __future__ import annotations

import numpy as np

from rlviz.exercises.checker import Exercise, Mistake, register

# four states' last-layer activations (tanh, so in (-1, 1)), the output layer, the Monte Carlo labels
_CRITIC_STEP = dict(
    hidden=np.array([[0.2, -0.5, 0.9], [0.7, 0.1, -0.3], [-0.4, 0.8, 0.5], [0.0, -0.6, -0.8]]),
    w=np.array([1.5, -2.0, 0.5]), b=10.0, targets=np.array([14.0, 9.0, 11.0, 20.0]), eta=0.01,
)


def _step(*, sign=1.0, scale=1.0, residual=True, move_bias=True):
    p = _CRITIC_STEP
    values = p["hidden"] @ p["w"] + p["b"]
    r = values - p["targets"] if residual else p["targets"]
    grad_w, grad_b = scale * p["hidden"].T @ r, scale * r.sum()
    w = p["w"] - sign * p["eta"] * grad_w
    b = p["b"] - sign * p["eta"] * grad_b if move_bias else p["b"]
    return np.append(w, b)


def _start():
    return np.append(_CRITIC_STEP["w"], _CRITIC_STEP["b"])


register(Exercise(
    id="09.1", title="One gradient step of the critic's loss on its output layer",
    answer="the new output layer (w_0, w_1, w_2, b) after one step of gradient descent on L", shape=(4,),
    entries=("w_0", "w_1", "w_2", "b"),
    reference=_step,
    start=_start,
    mistakes=(
        Mistake("ascended", "stepped up the loss ((w, b) + eta grad)", lambda: _step(sign=-1.0),
                "The critic minimises L: the step goes against the gradient."),
        Mistake("mean_not_sum", "averaged the residuals over the states (grad / N)", lambda: _step(scale=0.25),
                "The lecture's L is a sum over the dataset, 1/2 sum_k (V(s_k) - y_k)^2, not a mean."),
        Mistake("kept_the_two", "kept a factor 2 (differentiated the square without the 1/2)",
                lambda: _step(scale=2.0), "The 1/2 in front of L cancels the 2 from the square."),
        Mistake("targets_for_residuals", "weighted by the targets y_k instead of the residuals V(s_k) - y_k",
                lambda: _step(residual=False), "The derivative of 1/2 (V - y)^2 with respect to V is V - y."),
        Mistake("bias_not_moved", "left b where it was", lambda: _step(move_bias=False),
                "b is a parameter too: dL/db = sum_k (V(s_k) - y_k), since dV/db = 1."),
    ),
    hints=("First the critic's values V-hat_k = hidden[k] @ w + b, then the residuals V-hat_k - y_k; "
           "dL/dw = hidden.T @ residuals, dL/db = residuals.sum().",
           "Here the predictions sum to less than the labels, so the step must raise b.",
           "Gradient descent: new = old - eta * gradient."),
    given=dict(_CRITIC_STEP),
))
