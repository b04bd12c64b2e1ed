"""Worked solutions of lesson 02's exercises."""

SOLUTIONS = {
    "02.1": '''
# Monte Carlo: pink is visited by tau_1 only, followed by 0 + (-1).
my_mc_pink = 0.0 + (-1.0)
# Bootstrapped: pink's label is 0 + V-hat(blue); blue is followed by -1 once and +1 twice.
v_blue = (-1.0 + 1.0 + 1.0) / 3
my_td_pink = 0.0 + v_blue
''',
}
