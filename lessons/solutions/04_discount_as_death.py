"""Worked solutions of lesson 04's exercises."""

SOLUTIONS = {
    "04.1": '''
# Taking: near_reward every step, for ever (or until death): sum_t gamma^t r = r / (1 - gamma).
my_v_take = near_reward / (1 - gamma)
# Walking: d = 4 walks out, the 5th step collects far_reward (at t = d) and goes home; the cycle
# repeats every d + 1 steps: gamma^d r_far (1 + gamma^(d+1) + gamma^(2(d+1)) + ...).
my_v_walk = gamma**distance * far_reward / (1 - gamma ** (distance + 1))
''',
}
