# A decision the optimiser took from its clock rather than from a message (recorded in its bag,
# so that eqd_replay takes it at the same point).
uint8 GIVE_UP = 0   # no valid answer after max_attempts sends: a failed evaluation
uint8 WAIVE = 1     # no other worker could audit or confirm the job: its answers decide
uint8 kind
uint64 job_id
string reason
