# A batch of jobs addressed to one simulator worker; other workers ignore it.
uint8 PURPOSE_WORK = 0   # jobs for the algorithm or a correction
uint8 PURPOSE_COPY = 1   # copies of jobs another worker also has (audits, second opinions on failures)
uint8 PURPOSE_PROBE = 2  # a copy for a quarantined worker: is it sound again? (its answer never counts)
string run_id          # identifies the optimiser run (workers answer with it)
string worker_id       # the addressed worker (its node name)
uint64 batch_id        # unique per run; a resent batch gets a new id
uint64 generation
string task            # task name the jobs belong to (a worker refuses another task)
uint8 purpose
EvaluationJob[] jobs
uint8[] signature      # HMAC-SHA256 of the contents under the run's shared key; empty without a key
