r"""The critic's fit: least squares of a network :math:`\hat V_\phi` on a dataset of (state, target) pairs.

The CS224R (2025) Lecture 4 summary, *Actor-Critic Methods* (section "Monte Carlo
Estimation"): "train a neural network to estimate the value function using the created
dataset" by minimising

.. math:: \mathcal L(\phi) = \tfrac12 \sum_i \bigl\lVert \hat V_\phi(s_i) - y_i \bigr\rVert^2 .

:func:`value_loss` is that line, :func:`value_loss_grad` its ``jax.grad``, and
:func:`fit_value` descends it with minibatches and optax's Adam.
"""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp
import numpy as np
import optax

from rlviz._validation import as_bounded_array, as_count, check_at_most, check_positive
from rlviz.nets.mlp import apply_mlp, as_mlp_input, check_key, init_mlp, mlp_sizes  # noqa: F401  (init_mlp: the doctest)

__all__ = ["value_loss", "value_loss_grad", "fit_value", "predict_values", "MAX_ENTRY", "MAX_EPOCHS"]

#: Largest |entry| of a state or target (documented limit: float32 squares of the residuals stay finite).
MAX_ENTRY = 1e15
#: Most epochs one fit may run (documented limit).
MAX_EPOCHS = 100_000
#: Largest learning rate accepted (documented limit; far larger than any that converges).
MAX_LEARNING_RATE = 10.0


def _values(params, states):
    return apply_mlp(params, states)[..., 0]


def value_loss(params, states, targets):
    r"""The lecture's critic loss :math:`\mathcal L(\phi) = \frac12 \sum_i (\hat V_\phi(s_i) - y_i)^2`.

    Parameters
    ----------
    params : list of (W, b)
        An MLP with one output (:func:`rlviz.nets.init_mlp` with ``sizes[-1] == 1``).
    states : (N, d) array_like
        The states :math:`s_i`.
    targets : (N,) array_like
        The labels :math:`y_i` (Monte Carlo returns, bootstrapped or n-step targets).

    Returns
    -------
    scalar jax.Array

    Notes
    -----
    CS224R Lecture 4 ("Monte Carlo Estimation"): fit :math:`\hat V_\phi` to
    :math:`\{(s_i, y_i)\}` by :math:`\min_\phi \frac12 \sum_i \lVert \hat V_\phi(s_i) - y_i\rVert^2`.
    Traceable: ``jax.grad(value_loss)`` is :func:`value_loss_grad`.  Concrete ``states`` and
    ``targets`` are checked (finite, one label per state, the network's input width), with a
    ``ValueError``/``TypeError`` naming ``params``, ``states`` or ``targets``; traced ones
    (inside ``jax.jit``) are left to the caller, as :func:`fit_value` checks them first.

    Examples
    --------
    >>> import jax, jax.numpy as jnp
    >>> params = [(jnp.zeros((2, 1)), jnp.array([1.0]))]      # V(s) = 1 everywhere
    >>> float(value_loss(params, jnp.zeros((3, 2)), jnp.array([1.0, 2.0, 3.0])))
    2.5
    """
    if not isinstance(states, jax.core.Tracer) and not isinstance(targets, jax.core.Tracer):
        states, targets = _check_dataset(params, states, targets)   # traced (inside jit), the caller checked them
    return 0.5 * jnp.sum((_values(params, states) - targets) ** 2)


_value_loss_grad = jax.grad(value_loss)


def value_loss_grad(params, states, targets):
    r"""``jax.grad(value_loss)``: :math:`\nabla_\phi \mathcal L = \sum_i (\hat V_\phi(s_i) - y_i)\, \nabla_\phi \hat V_\phi(s_i)`.

    The gradient with respect to ``params``, in its structure (a list of ``(dW, db)``).  A plain
    function around ``jax.grad`` so that it also takes its arguments by keyword; concrete
    ``states`` and ``targets`` are checked as :func:`value_loss` checks them.

    Examples
    --------
    >>> import jax.numpy as jnp
    >>> params = [(jnp.zeros((2, 1)), jnp.array([1.0]))]      # V(s) = 1 everywhere
    >>> (dw, db), = value_loss_grad(params=params, states=jnp.zeros((3, 2)), targets=jnp.array([1.0, 2.0, 3.0]))
    >>> float(db[0])                                           # sum of V - y = 0 - 1 - 2
    -3.0
    """
    return _value_loss_grad(params, states, targets)


def _check_dataset(params, states, targets):
    sizes = mlp_sizes(params)
    if sizes[-1] != 1:
        raise ValueError(f"params must end in one output (a value); its sizes are {sizes}")
    states = as_bounded_array(states, "states", MAX_ENTRY, ndim_min=2, ndim_max=2)
    if states.shape[1] != sizes[0]:
        raise ValueError(f"states must have shape (N, {sizes[0]}) for these params; got {states.shape}")
    targets = as_bounded_array(targets, "targets", MAX_ENTRY, ndim_min=1, ndim_max=1)
    if targets.shape[0] != states.shape[0]:
        raise ValueError(f"targets must hold one label per state: {targets.shape[0]} labels for "
                         f"{states.shape[0]} states")
    if states.shape[0] == 0:
        raise ValueError("states must hold at least one state")
    return states, targets


def _padded_size(n: int) -> int:
    """The next power of two >= n: datasets are padded to it, so sizes in one octave share a compilation."""
    return 1 << max(0, int(n) - 1).bit_length()


@functools.partial(jax.jit, static_argnames=("epochs", "batch_size", "learning_rate"))
def _fit(params, states, targets, n, validation_states, validation_targets, n_validation, key, *,
         epochs, batch_size, learning_rate):
    # states and targets are padded to a power of two; only their first n rows are data (the
    # same for the validation set and n_validation; with no validation set it is empty and
    # the last epoch's parameters are kept).
    optimiser = optax.adam(learning_rate)
    size = states.shape[0]
    valid = jnp.arange(size) < n
    checked = jnp.arange(validation_states.shape[0]) < n_validation
    n_batches = n // batch_size

    def half_mean_square(params, x, y, mask, count):
        residuals = jnp.where(mask, _values(params, x) - y, 0.0)
        return 0.5 * jnp.sum(residuals ** 2) / jnp.maximum(count, 1)

    def epoch(carry, epoch_key):
        params, opt_state, best, best_loss = carry
        # a uniform permutation of the n data rows, the padding sorted after them
        order = jnp.argsort(jnp.where(valid, jax.random.uniform(epoch_key, (size,)), 2.0))

        def step(i, inner):
            params, opt_state = inner
            batch = jax.lax.dynamic_slice(order, (i * batch_size,), (batch_size,))
            grads = value_loss_grad(params, states[batch], targets[batch])
            updates, opt_state = optimiser.update(grads, opt_state, params)
            return optax.apply_updates(params, updates), opt_state

        params, opt_state = jax.lax.fori_loop(0, n_batches, step, (params, opt_state))
        loss = half_mean_square(params, states, targets, valid, n)
        check = jnp.where(n_validation > 0,
                          half_mean_square(params, validation_states, validation_targets, checked, n_validation),
                          -jnp.inf)
        better = check <= best_loss
        best = jax.tree_util.tree_map(lambda new, old: jnp.where(better, new, old), params, best)
        return (params, opt_state, best, jnp.where(better, check, best_loss)), loss

    start = (params, optimiser.init(params), params, jnp.inf)
    (_, _, best, _), losses = jax.lax.scan(epoch, start, jax.random.split(key, epochs))
    return best, losses


def _padded(states, targets, dtype):
    n = states.shape[0]
    padding = _padded_size(n) - n
    return (jnp.asarray(np.concatenate([states, np.zeros((padding, states.shape[1]))]), dtype),
            jnp.asarray(np.concatenate([targets, np.zeros(padding)]), dtype))


def fit_value(params, states, targets, *, key, epochs, batch_size, learning_rate, validation=None):
    r"""Fit :math:`\hat V_\phi` to ``(states, targets)`` by minibatch Adam on :func:`value_loss`.

    Parameters
    ----------
    params : list of (W, b)
        The starting network (one output); it is not modified.
    states : (N, d) array_like
    targets : (N,) array_like
    key : JAX PRNG key
        Shuffles the minibatches; the same key, data and settings give the same result.
    epochs : int
        Passes over the data.
    batch_size : int
        States per Adam step, at most N; each epoch uses ``N // batch_size`` minibatches of a
        fresh permutation (the remainder left out that epoch).
    learning_rate : float
        Adam's step size.
    validation : (states, targets), optional
        A held-out set (early stopping): the parameters returned are those of the epoch with
        the lowest loss on it, instead of the last epoch's.

    Returns
    -------
    params : list of (W, b)
        The fitted network.
    losses : (epochs,) ndarray
        :math:`\mathcal L(\phi)/N`, half the mean squared error on the whole dataset, after each epoch.

    Notes
    -----
    One compiled function (``jax.jit`` over ``jax.lax.scan``) runs all epochs.  The dataset is
    padded (with rows no minibatch draws) to the next power of two, so datasets of different
    sizes within one octave share a compilation; new settings compile again.

    Examples
    --------
    >>> import jax, numpy as np
    >>> states = np.linspace(-1, 1, 64)[:, None]
    >>> params = init_mlp(jax.random.key(0), sizes=(1, 16, 1))
    >>> params, losses = fit_value(params, states, 3 * states[:, 0], key=jax.random.key(1),
    ...                            epochs=200, batch_size=16, learning_rate=0.01)
    >>> bool(losses[-1] < 0.01 * losses[0])
    True
    """
    states, targets = _check_dataset(params, states, targets)
    key = check_key(key)
    epochs = as_count(epochs, "epochs")
    if epochs > MAX_EPOCHS:
        raise ValueError(f"epochs must be at most {MAX_EPOCHS:_} (a documented limit); got {epochs:_}")
    batch_size = as_count(batch_size, "batch_size")
    if batch_size > states.shape[0]:
        raise ValueError(f"batch_size must be at most the number of states ({states.shape[0]}); got {batch_size}")
    learning_rate = check_at_most(check_positive(learning_rate, "learning_rate"), "learning_rate", MAX_LEARNING_RATE)
    dtype = params[0][0].dtype
    if validation is None:
        validation_states, validation_targets = np.zeros((1, states.shape[1])), np.zeros(1)
        n_validation = 0
    else:
        if not isinstance(validation, (tuple, list)) or len(validation) != 2:
            raise TypeError("validation must be a pair (states, targets)")
        validation_states, validation_targets = _check_dataset(params, *validation)
        n_validation = validation_states.shape[0]
    padded_states, padded_targets = _padded(states, targets, dtype)
    checked_states, checked_targets = _padded(validation_states, validation_targets, dtype)
    fitted, losses = _fit(params, padded_states, padded_targets, states.shape[0], checked_states, checked_targets,
                          n_validation, key, epochs=epochs, batch_size=batch_size, learning_rate=learning_rate)
    losses = np.asarray(losses, dtype=float)
    if not np.isfinite(losses).all() or not all(np.isfinite(np.asarray(a)).all() for layer in fitted for a in layer):
        raise ValueError(f"the fit diverged (a non-finite loss or parameter): lower learning_rate ({learning_rate:g})")
    return fitted, losses


#: States evaluated per call of the network in :func:`predict_values`: a million states at once would
#: hold a million rows of every hidden layer (256 MB per 64-wide layer in float32).
PREDICT_CHUNK = 65_536


def predict_values(params, states) -> np.ndarray:
    """:math:`\\hat V_\\phi(s)` for ``states`` of shape (..., d), as a float numpy array of shape (...).

    The states are evaluated :data:`PREDICT_CHUNK` rows at a time, so memory does not grow with
    their number; each row's value is the same as in one call (a row's output depends on that row only).
    """
    sizes = mlp_sizes(params)
    if sizes[-1] != 1:
        raise ValueError(f"params must end in one output (a value); its sizes are {sizes}")
    x = as_mlp_input(params, states, "states")
    rows = x.reshape(-1, x.shape[-1])
    out = [np.asarray(apply_mlp(params, rows[i:i + PREDICT_CHUNK])[:, 0], dtype=float)
           for i in range(0, len(rows), PREDICT_CHUNK)]
    return (np.concatenate(out) if out else np.zeros(0)).reshape(x.shape[:-1])
