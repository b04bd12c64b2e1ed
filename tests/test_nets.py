"""rlviz.nets: the MLP, the lecture's critic loss and its gradient, and the minibatch Adam fit."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from rlviz.nets import apply_mlp, fit_value, init_mlp, mlp_sizes, predict_values, value_loss, value_loss_grad


def _data(n=200, seed=0):
    rng = np.random.default_rng(seed)
    states = rng.normal(size=(n, 4))
    return states, np.sin(states[:, 0]) + 0.5 * states[:, 2]


@pytest.mark.slow
def test_init_shapes_and_determinism():
    a = init_mlp(jax.random.key(0), sizes=(4, 16, 8, 1))
    b = init_mlp(jax.random.key(0), sizes=(4, 16, 8, 1))
    c = init_mlp(jax.random.key(1), sizes=(4, 16, 8, 1))
    assert mlp_sizes(a) == (4, 16, 8, 1)
    assert all(np.array_equal(wa, wb) for (wa, _), (wb, _) in zip(a, b))
    assert not np.array_equal(a[0][0], c[0][0])


@pytest.mark.slow
def test_apply_is_tanh_hidden_then_linear():
    params = init_mlp(jax.random.key(0), sizes=(3, 5, 2))
    x = np.random.default_rng(0).normal(size=(7, 3))
    (w1, b1), (w2, b2) = [(np.asarray(w, float), np.asarray(b, float)) for w, b in params]
    expected = np.tanh(x @ w1 + b1) @ w2 + b2
    np.testing.assert_allclose(np.asarray(apply_mlp(params, x)), expected, rtol=1e-5, atol=1e-5)
    assert apply_mlp(params, x[None]).shape == (1, 7, 2)


@pytest.mark.slow
def test_value_loss_is_half_the_sum_of_squares():
    params = init_mlp(jax.random.key(0), sizes=(4, 8, 1))
    states, targets = _data(50)
    residuals = predict_values(params, states) - targets
    assert float(value_loss(params, states, targets)) == pytest.approx(0.5 * np.sum(residuals ** 2), rel=1e-5)


def test_value_loss_grad_matches_finite_differences():
    with jax.enable_x64(True):
        params = [(jnp.asarray(w, jnp.float64), jnp.asarray(b, jnp.float64) + 0.1)
                  for w, b in init_mlp(jax.random.key(3), sizes=(4, 6, 1))]
        states, targets = _data(30)
        grads = value_loss_grad(params, states, targets)
        loss = jax.jit(value_loss)  # one compilation for the 40 shifted evaluations below
        h = 1e-6
        for layer in range(2):
            for which in range(2):
                flat = np.asarray(params[layer][which]).ravel()
                for i in range(0, flat.size, max(1, flat.size // 5)):
                    def shifted(delta):
                        p = [list(pair) for pair in params]
                        arr = flat.copy()
                        arr[i] += delta
                        p[layer][which] = jnp.asarray(arr.reshape(params[layer][which].shape))
                        return float(loss([tuple(pair) for pair in p], states, targets))
                    numeric = (shifted(h) - shifted(-h)) / (2 * h)
                    analytic = float(np.asarray(grads[layer][which]).ravel()[i])
                    assert analytic == pytest.approx(numeric, rel=1e-5, abs=1e-6)


def test_a_wrong_gradient_fails_the_same_comparison():
    # the finite-difference check above can fail: the gradient of the loss without its 1/2 does
    with jax.enable_x64(True):
        params = [(jnp.asarray(w, jnp.float64), jnp.asarray(b, jnp.float64))
                  for w, b in init_mlp(jax.random.key(3), sizes=(4, 6, 1))]
        states, targets = _data(30)
        wrong = jax.grad(lambda p, s, y: jnp.sum((predict_values_traced(p, s) - y) ** 2))(params, states, targets)
        right = value_loss_grad(params, states, targets)
        assert not np.allclose(np.asarray(wrong[1][1]), np.asarray(right[1][1]), rtol=1e-5)


def predict_values_traced(params, states):
    return apply_mlp(params, states)[..., 0]


@pytest.mark.slow
def test_fit_reduces_the_loss_and_is_deterministic_for_a_key():
    states, targets = _data(256)
    params = init_mlp(jax.random.key(0), sizes=(4, 32, 1))
    fitted, losses = fit_value(params, states, targets, key=jax.random.key(1), epochs=60, batch_size=32,
                               learning_rate=1e-2)
    again, losses_again = fit_value(params, states, targets, key=jax.random.key(1), epochs=60, batch_size=32,
                                    learning_rate=1e-2)
    other, losses_other = fit_value(params, states, targets, key=jax.random.key(2), epochs=60, batch_size=32,
                                    learning_rate=1e-2)
    start = float(value_loss(params, states, targets)) / len(states)
    assert losses.shape == (60,) and losses[-1] < 0.05 * start
    np.testing.assert_array_equal(losses, losses_again)
    assert not np.array_equal(losses, losses_other)
    # the starting parameters are not modified
    assert float(value_loss(params, states, targets)) / len(states) == pytest.approx(start)


@pytest.mark.parametrize("kwargs, name", [
    (dict(epochs=0), "epochs"), (dict(batch_size=1000), "batch_size"), (dict(learning_rate=-1.0), "learning_rate"),
    (dict(key=3), "key"), (dict(epochs=2.5), "epochs"),
])
def test_fit_refuses_bad_settings_by_name(kwargs, name):
    states, targets = _data(64)
    params = init_mlp(jax.random.key(0), sizes=(4, 8, 1))
    settings = dict(key=jax.random.key(0), epochs=2, batch_size=16, learning_rate=1e-2) | kwargs
    with pytest.raises((ValueError, TypeError), match=name):
        fit_value(params, states, targets, **settings)


@pytest.mark.parametrize("states, targets, name", [
    (np.zeros((5, 3)), np.zeros(5), "states"), (np.zeros((5, 4)), np.zeros(4), "targets"),
    (np.full((5, 4), np.nan), np.zeros(5), "states"), (np.zeros((5, 4)), np.full(5, np.inf), "targets"),
])
def test_fit_refuses_bad_data_by_name(states, targets, name):
    params = init_mlp(jax.random.key(0), sizes=(4, 8, 1))
    with pytest.raises(ValueError, match=name):
        fit_value(params, states, targets, key=jax.random.key(0), epochs=1, batch_size=2, learning_rate=1e-2)


def test_bad_sizes_and_inputs_are_named():
    with pytest.raises(ValueError, match="sizes"):
        init_mlp(jax.random.key(0), sizes=(4,))
    with pytest.raises(ValueError, match=r"sizes\[1\]"):
        init_mlp(jax.random.key(0), sizes=(4, 0, 1))
    with pytest.raises(TypeError, match="key"):
        init_mlp(0, sizes=(4, 1))
    params = init_mlp(jax.random.key(0), sizes=(4, 1))
    with pytest.raises(ValueError, match="x"):
        apply_mlp(params, np.zeros((3, 5)))
    with pytest.raises(TypeError, match="params"):
        apply_mlp("weights", np.zeros((3, 4)))


@pytest.mark.slow
def test_import_rlviz_leaves_jax_unloaded_until_a_neural_name_is_used():
    import subprocess
    import sys
    code = ("import sys, rlviz; before = 'jax' in sys.modules or 'optax' in sys.modules; "
            "f = rlviz.fit_value; import rlviz.nets; print(before, 'jax' in sys.modules, f is rlviz.nets.fit_value)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120).stdout
    assert out.split() == ["False", "True", "True"]


@pytest.mark.slow
def test_early_stopping_returns_the_epoch_best_on_the_validation_set():
    states, targets = _data(256, seed=1)
    noisy = targets + np.random.default_rng(2).normal(0, 1.0, size=256)      # overfitting makes validation worse
    held_states, held_targets = _data(128, seed=3)
    params = init_mlp(jax.random.key(0), sizes=(4, 64, 1))
    settings = dict(key=jax.random.key(1), epochs=80, batch_size=16, learning_rate=1e-2)
    last, _ = fit_value(params, states, noisy, **settings)
    best, losses = fit_value(params, states, noisy, validation=(held_states, held_targets), **settings)
    assert losses.shape == (80,)

    def held(p):
        return float(value_loss(p, held_states, held_targets))

    assert held(best) <= held(last)
    # and it is one of the epochs' parameters: the one fitted for fewer epochs with the same key
    per_epoch = [held(fit_value(params, states, noisy, **{**settings, "epochs": e})[0]) for e in (1, 40, 80)]
    assert held(best) <= min(per_epoch) + 1e-4
    with pytest.raises(TypeError, match="validation"):
        fit_value(params, states, noisy, validation=held_states, **settings)


@pytest.mark.slow
def test_predict_values_in_chunks_is_one_call_row_by_row(monkeypatch):
    import rlviz.nets.value_fit as value_fit

    params = init_mlp(jax.random.key(3), sizes=(4, 8, 1))
    states = np.random.default_rng(0).normal(size=(2, 5, 4))
    whole = np.asarray(apply_mlp(params, states)[..., 0], dtype=float)
    monkeypatch.setattr(value_fit, "PREDICT_CHUNK", 3)        # 10 rows: chunks of 3, 3, 3 and 1
    chunked = predict_values(params, states)
    assert chunked.shape == (2, 5)
    np.testing.assert_allclose(chunked, whole, rtol=1e-6)
    assert predict_values(params, np.zeros((0, 4))).shape == (0,)
