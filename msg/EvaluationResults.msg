# Answers of one worker to one request batch. They count only for the batch's own worker, while
# the batch is open, and (with a shared key) with a valid signature.
string run_id
string worker_id
uint64 batch_id
float64 compute_time     # seconds the worker spent evaluating the batch
JobResult[] results
uint8[] signature        # HMAC-SHA256 of the contents under the run's shared key; empty without a key
