# Answers of one worker to one request batch.
string run_id
string worker_id
uint64 batch_id
float64 compute_time     # seconds the worker spent evaluating the batch
JobResult[] results
