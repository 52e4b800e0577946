# The samples of one job.
uint8 STATUS_OK = 0
uint8 STATUS_FAILED = 1  # the evaluation failed (unstable rollout, bad genotype): see `error`
uint64 job_id
uint8 status
string error             # empty when status is STATUS_OK
float64[] fitness        # one value per sample (task units)
float64[] descriptors    # samples x descriptor dimension, row-major
Trajectory[] trajectories  # one per sample when the job set record_transitions, else empty
