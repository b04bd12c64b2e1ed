"""rlviz: an interactive teaching library for reinforcement learning.

The package computes; the lessons in ``lessons/`` narrate.  Every public name
is importable from here.  Rerun is not imported here (it is heavy): its streams
live in :mod:`rlviz.streams`, imported on first use.
"""

__version__ = "0.1.0"

# --- returns and targets (rlviz.returns) ---

# --- finite MDPs, toy problems, value estimation (rlviz.mdp, rlviz.problems, rlviz.value_estimation) ---

# --- policies, policy gradients, walk-forward task, actor-critic ---

# --- the wet clutch (rlviz.clutch) ---

# --- the clutch learners and experiments (rlviz.learners) ---
