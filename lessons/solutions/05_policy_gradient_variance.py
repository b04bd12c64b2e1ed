"""Worked solutions of lesson 05's exercises."""

SOLUTIONS = {
    "05.1": '''
# G_t backwards: G_t = r_t + gamma G_{t+1}, then the weight Psi_t = G_t times gamma^t.
G = np.zeros(len(rewards))
running = 0.0
for t in reversed(range(len(rewards))):
    running = rewards[t] + gamma * running
    G[t] = running
my_factors = gamma ** np.arange(len(rewards)) * G
''',
    "05.2": '''
G = np.zeros(len(rewards))
running = 0.0
for t in reversed(range(len(rewards))):
    running = rewards[t] + gamma * running
    G[t] = running
# The baseline is subtracted from the return, inside the gamma^t:
factors = gamma ** np.arange(len(rewards)) * (G - baseline)
my_gradient = scores.T @ factors          # sum_t factors[t] * scores[t]
''',
}
