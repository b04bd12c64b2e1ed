"""A notebook that opens each lesson viewer twice, with its data and empty, for the browser tests.

Each lesson's Rerun viewer (10's clutch sweep, 07's rollouts and training
curves, 12's training runs, 09's CartPole episodes) is shown on small data by the same functions the
lessons call, and beside it an empty viewer with the same layout.  A panel
whose pixels differ from the empty panel's has drawn data.
"""

from __future__ import annotations

import nbformat

#: (name, application id, the code that shows it with data, the code of its blueprint, tabs, columns, panels)
#: ``panels`` per tab; the code runs in the notebook's namespace (see SETUP).
SETUP = """\
import numpy as np
import rlviz
from rlviz.streams import clutch, training
from rlviz.streams import rollout_viewers
from rlviz.streams._recording import show_recording

import rerun as rr

def empty(blueprint, application_id):
    # A recording holding one entity no panel shows: the layout opens, every panel empty.
    return show_recording(lambda rec: rec.log("unshown", rr.TextLog("nothing"), static=True),
                          application_id=application_id, blueprint=blueprint)

sweep = np.stack([np.linspace(0.1, 1.0, 10), np.full(10, 0.3)], axis=1)
walk = rlviz.walk_forward_mdp(5)
theta0 = np.zeros((walk.n_states, walk.n_actions))
groups = {}
for name, seed in (("before", 1), ("after", 2)):
    batch = rlviz.sample_batch(walk, theta0, n_episodes=6, rng=np.random.default_rng(seed))
    groups[name] = (batch, rlviz.fit_critic(batch, walk.n_states, critic="bootstrapped", gamma=1.0))
curves = rlviz.learning_curves(walk, seeds=range(3), gamma=1.0, alpha=8.0, n_episodes=5, n_iterations=6)
episodes = 5 * np.arange(7)
runs = {name: rlviz.run_experiment(name, n_runs=3, n_epochs=40, seed=0, snapshot_epochs=range(0, 41, 10))
        for name in ("pg", "pgpe", "carla")}
titles = training._titles(runs)
"""

VIEWERS = [
    # name, cell showing data, cell showing the empty layout
    ("10_sweep", "v07 = clutch.show_engagement_sweep(sweep)",
     "e07 = empty(clutch.engagement_sweep_blueprint(), 'rlviz_wet_clutch_sweep')"),
    ("07_rollouts", "v06 = rollout_viewers.show_rollouts(groups, gamma=1.0)",
     "e06 = [empty(rollout_viewers.rollouts_blueprint(list(groups)), 'rlviz_rollouts')]"),
    ("07_curves", "v06c = rollout_viewers.show_training_curves(curves, episodes)",
     "e06c = empty(rollout_viewers.training_curves_blueprint(list(curves), y_range=(0, 1)), 'rlviz_training_curves')"),
    ("12_training", "v09 = training.show_training_recording(runs)",
     "e09 = empty(training.training_blueprint(list(runs), n_params=2, titles=titles), 'rlviz_clutch_learners')"),
    ("09_cartpole",
     "from rlviz.cartpole import actor_critic as cp_ac\n"
     "from rlviz.streams import cartpole as cp_stream\n"
     "cp_critic = cp_ac.initial_critic(0)\n"
     "cp_groups = {name: cp_ac.episode_traces(np.zeros((2, 5)), cp_critic, gamma=0.99, n_episodes=1, seed=seed)\n"
     "             for name, seed in ((\"before\", 1), (\"after\", 2))}\n"
     "v14 = cp_stream.show_cartpole_recording(cp_groups)",
     "e14 = empty(cp_stream.cartpole_blueprint(list(cp_groups)), 'rlviz_cartpole')"),
]


def viewer_notebook(name: str) -> nbformat.NotebookNode:
    """The notebook of one viewer (by its name in :data:`VIEWERS`): the viewer, then its empty twin."""
    (show, show_empty), = [(s, e) for n, s, e in VIEWERS if n == name]
    cells = [nbformat.v4.new_code_cell(SETUP), nbformat.v4.new_code_cell(show), nbformat.v4.new_code_cell(show_empty)]
    return nbformat.v4.new_notebook(cells=cells, metadata={"kernelspec": {"name": "python3", "display_name": "Python 3",
                                                                           "language": "python"}})


#: For each viewer notebook, the (data viewer, empty twin) pairs to compare: the kernel expressions of
#: both, the application id, the code of the blueprint with tab ``{k}`` active, and each tab's panel count.
PAIRS = {
    "10_sweep": [("v07", "e07", "rlviz_wet_clutch_sweep", "clutch.engagement_sweep_blueprint(active_tab={k})",
                  [4, 4], 2)],
    "07_rollouts": [("v06[0]", "e06[0]", "rlviz_rollouts", "rollout_viewers.rollouts_blueprint(list(groups), active_tab={k})",
                     [3, 3], 1)],
    "07_curves": [("v06c", "e06c", "rlviz_training_curves",
                   "rollout_viewers.training_curves_blueprint(list(curves), y_range=(0, 1))", [5], 2)],
    "12_training": [("v09", "e09", "rlviz_clutch_learners",
                     "training.training_blueprint(list(runs), n_params=2, titles=titles, active_tab={k})",
                     [6, 6, 6], 3)],
    "09_cartpole": [("v14", "e14", "rlviz_cartpole", "cp_stream.cartpole_blueprint(list(cp_groups), active_tab={k})",
                     [2, 2], 1)],
}


def show_tab_code(data: str, empty: str, application_id: str, blueprint: str, k: int) -> str:
    """Kernel code that shows tab ``k`` in a viewer and in its empty twin."""
    return (f"_bp = {blueprint.format(k=k)}\n"
            f"for _viewer in ({data}, {empty}):\n"
            f"    _viewer.set_application_blueprint({application_id!r}, _bp)\n")
