"""Worked solutions of lesson 05's exercises."""

SOLUTIONS = {
    "05.1": '''
# G_t backwards: G_t = r_t + gamma G_{t+1}, then the weight gamma^t G_t (gamma^t Psi_t with Psi_t = G_t).
G = np.zeros(len(rewards))
running = 0.0
for t in reversed(range(len(rewards))):
    running = rewards[t] + gamma * running
    G[t] = running
my_weights = gamma ** np.arange(len(rewards)) * G
''',
    "05.2": '''
G = np.zeros(len(rewards))
running = 0.0
for t in reversed(range(len(rewards))):
    running = rewards[t] + gamma * running
    G[t] = running
# The baseline is subtracted from the return, inside the gamma^t:
weights = gamma ** np.arange(len(rewards)) * (G - baseline)
my_gradient = scores.T @ weights          # sum_t weights[t] * scores[t]
''',
}
