"""Worked solutions of lesson 11's exercises."""

SOLUTIONS = {
    "11.1": '''
# The score of the Gaussian, each component scaled by sigma^2 (the lesson's update):
advantage = R0 - b
my_mu = mu + alpha * advantage * (x - mu)
my_sigma = sig + alpha_sigma * advantage * ((x - mu) ** 2 - sig**2) / sig
# Component 0 drew exactly one sigma from mu: its sigma does not move; component 1 drew
# half a sigma away with a good return: sigma shrinks.
''',
}
