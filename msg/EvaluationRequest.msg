# A batch of jobs addressed to one simulator worker; other workers ignore it.
string run_id          # identifies the optimiser run (workers answer with it)
string worker_id       # the addressed worker (its node name)
uint64 batch_id        # unique per run; a resent batch gets a new id
uint64 generation
string task            # task name the jobs belong to (a worker refuses another task)
EvaluationJob[] jobs
