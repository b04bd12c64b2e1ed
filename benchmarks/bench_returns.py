"""Returns and targets on 10^6 steps, against scipy.signal.lfilter doing the plain discounted sum.

The baseline is the fastest vectorised discounted sum there is (one C loop over
the reversed rewards), with no argument checks.  The rlviz functions add the
checks, the episode structure and, for n-step returns, the bootstrap.
"""

from __future__ import annotations

import numpy as np
from scipy.signal import lfilter

from benchmarks._harness import Case
from rlviz.returns import discounted_returns, gae_advantages, n_step_returns

N_STEPS = 1_000_000
GAMMA = 0.99


def cases() -> list[Case]:
    rng = np.random.default_rng(0)
    rewards = rng.normal(size=N_STEPS)
    values = rng.normal(size=N_STEPS)
    # Episodes of about 1000 steps ending in the middle of the rollout, half of
    # them cut (truncated) and half terminated.
    ends = rng.random(N_STEPS) < 1e-3
    ends[-1] = True
    truncated = ends & (rng.random(N_STEPS) < 0.5)
    terminated = ends & ~truncated
    next_values = np.append(values[1:], 0.0)
    flags = dict(terminated=terminated, truncated=truncated, next_values=next_values)

    def baseline():
        return lfilter([1.0], [1.0, -GAMMA], rewards[::-1])[::-1]

    return [
        Case("discounted_returns, 10^6 steps, one episode", lambda: discounted_returns(rewards, gamma=GAMMA),
             baseline, max_ratio=1.5),
        Case("n_step_returns n=10, 10^6 steps, one episode",
             lambda: n_step_returns(rewards, values, gamma=GAMMA, n=10), baseline, max_ratio=3.0),
        Case("discounted_returns, 10^6 steps, ~1000 episodes (terminated/truncated)",
             lambda: discounted_returns(rewards, gamma=GAMMA, **flags), baseline, max_ratio=5.0),
        Case("n_step_returns n=10, 10^6 steps, ~1000 episodes (terminated/truncated)",
             lambda: n_step_returns(rewards, values, gamma=GAMMA, n=10, **flags), baseline, max_ratio=5.0),
        Case("gae_advantages, 10^6 steps, ~1000 episodes (terminated/truncated)",
             lambda: gae_advantages(rewards, values, gamma=GAMMA, lambda_=0.95, **flags), baseline,
             max_ratio=5.0),
    ]
