"""Studies and statistics: estimators measured over many datasets, batches and seeds.

* :mod:`rlviz.studies.bias_variance` -- bias and variance of value estimates
  (:func:`bias_variance`) and of gradient estimates (:func:`gradient_bias_variance`);
* :mod:`rlviz.studies.gradient_pool` -- the variance lab's pool of per-episode
  policy-gradient contributions (:func:`gradient_pool`, :func:`batch_estimates`);
* :mod:`rlviz.studies.random_walk` -- the random-walk studies of online n-step
  TD and of batch MC against batch TD;
* :mod:`rlviz.studies.actor_critic` -- actor-critic against REINFORCE
  (:func:`learning_curves`) and the bias of a critic fitted on its own batch.

They read the estimators of the computation layer (returns, value estimation,
policy gradients, actor-critic) and draw nothing.
"""

from rlviz.studies.actor_critic import METHODS, episodes_to_reach, fitted_critic_estimates, learning_curves
from rlviz.studies.bias_variance import BiasVariance, GradientBiasVariance, bias_variance, gradient_bias_variance
from rlviz.studies.gradient_pool import GradientPool, batch_estimates, gradient_pool
from rlviz.studies.random_walk import BatchStudy, random_walk_batch_study, random_walk_rms_errors

__all__ = [
    "BiasVariance",
    "bias_variance",
    "GradientBiasVariance",
    "gradient_bias_variance",
    "GradientPool",
    "gradient_pool",
    "batch_estimates",
    "BatchStudy",
    "random_walk_batch_study",
    "random_walk_rms_errors",
    "METHODS",
    "learning_curves",
    "episodes_to_reach",
    "fitted_critic_estimates",
]
