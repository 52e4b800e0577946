# Heartbeat of a simulator worker or external evaluator, published periodically (docs/protocol.md).
time stamp
string worker_id         # node name, used to address requests
string task              # task the worker serves; must equal the optimiser's task.name
uint32 threads           # evaluation threads (or processes)
uint64 jobs_done         # jobs evaluated since start
uint64 batches_pending   # batches received but not yet answered
uint32 protocol_version  # evaluation protocol the worker speaks (docs/protocol.md); must equal the optimiser's
uint32 genotype_size     # genes per genotype the worker evaluates; must equal the task's
uint32 descriptor_size   # descriptor dimensions it returns; must equal the task's
uint64 progress_batch    # batch being evaluated now (0: none)
uint64 progress          # grows while that batch makes progress: each increase restarts its deadline
uint8[] signature        # HMAC-SHA256 under the run's shared key: with a key, unsigned workers get no work
