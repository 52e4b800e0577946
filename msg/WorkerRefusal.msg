# Why the optimiser gives a worker no work (published on `worker_refusals`, at most every 10 s per
# worker and reason): wrong protocol version, task, genotype or descriptor size, or a bad signature.
string worker_id
string reason
uint32 protocol_version  # the optimiser's protocol version
