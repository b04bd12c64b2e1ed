"""Worked solutions of lesson 08's exercises."""

SOLUTIONS = {
    "08.1": '''
# y_t = r_t + gamma V̂(s_{t+1}); after the termination at t = 2 there is no next value (mask 0);
# at the truncation at t = 5 the pole was still up, so the target bootstraps from V̂(s_6) = v_next[5].
mask = 1.0 - terminated           # 0 after a termination, 1 elsewhere (truncations included)
my_targets = r + gamma * mask * v_next
''',
    "08.2": '''
# y_t = r_t + gamma r_{t+1} + gamma^2 V̂(s_{t+2}) while neither step t nor step t + 1 ends an episode;
# a window that reaches an end stops there: no bootstrap after the termination (t = 2),
# a bootstrap from v_next[5] = V̂(s_6) after the truncation (t = 5).
end = terminated | truncated
my_two_step = np.zeros(6)
for t in range(6):
    if end[t]:                    # one reward, then the episode's end
        my_two_step[t] = r[t] + (0.0 if terminated[t] else gamma * v_next[t])
    elif end[t + 1]:              # two rewards, then the end
        my_two_step[t] = r[t] + gamma * r[t + 1] + (0.0 if terminated[t + 1] else gamma**2 * v_next[t + 1])
    else:                         # two rewards, then V̂(s_{t+2}) = v_next[t + 1]
        my_two_step[t] = r[t] + gamma * r[t + 1] + gamma**2 * v_next[t + 1]
''',
}
