# The transitions of one rollout, for the policy-gradient variation's replay buffer. float32
# halves the traffic; the next observation of step t is observation t+1, so it is not repeated.
# Size: 4 x ((steps + 1) x observation_size + steps x (action_size + 1)) bytes + 13, e.g. 96 kB
# for a 1000-step qdrl_walker rollout (17 observations, 6 actions).
uint32 steps             # transitions held
float32[] observations   # (steps + 1) x observation_size, row-major
float32[] actions        # steps x action_size, the policy's outputs
float32[] rewards        # steps
bool terminated          # the last step is terminal (no bootstrap); false: cut by the time limit
