"""Worked solutions of lesson 01's exercises."""

SOLUTIONS = {
    "01.1": '''
# TV earns nothing today and leads, for sure, to day 1 (still unable to play):
# Q(s_0, TV) = r(s_0, TV) + sum_s' P(s'|s_0, TV) V(s') = 0 + V(day 1).
my_q_tv = mdp.rewards[0, tv] + mdp.transitions[0, tv] @ V_half
# A = Q - V: a day lost, a little less chance of learning within the month.
my_a_tv = my_q_tv - V_half[0]
''',
}
