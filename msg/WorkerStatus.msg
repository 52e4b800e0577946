# Heartbeat of a simulator worker, published periodically.
time stamp
string worker_id         # node name, used to address requests
string task              # task backend the worker runs
uint32 threads           # evaluation threads
uint64 jobs_done         # jobs evaluated since start
uint64 batches_pending   # batches received but not yet answered
uint8[] signature        # HMAC-SHA256 under the run's shared key: with a key, unsigned workers get no work
