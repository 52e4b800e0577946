# Metrics of one closed generation (plottable with rqt_plot).
uint64 generation
uint64 evaluations        # cumulative samples spent
float64 illusory_qd_score # sum over the top layer of (fitness estimate + task offset)
float64 coverage          # filled cells / cells, in [0, 1]
float64 max_fitness       # best top-layer fitness estimate
float64 average_samples   # mean samples received by top-layer elites
uint64 extracted          # elites re-evaluated this generation
uint64 offspring          # new offspring evaluated this generation
uint64 rejected_results   # results rejected so far (malformed, unknown, duplicate, stale)
uint64 resent_jobs        # jobs sent again after a missed deadline or a dead worker, so far
uint32 live_workers       # live workers in service (neither quarantined nor banned)
uint32 quarantined_workers  # live but quarantined (missed deadlines, malformed batches, false failures)
uint32 banned_workers     # caught lying by an audit
uint64 late_batches       # batches that missed their deadline, so far
uint64 audited_jobs       # jobs checked by a second worker, so far
uint64 audit_mismatches   # jobs whose answers disagreed, so far
uint64 copy_evaluations   # samples spent on audits, second opinions and probes (not in `evaluations`)
float64 elapsed           # seconds since the run started
float64 generation_time   # seconds this generation took, wall clock
float64 critic_loss       # pga variation: TD3 critic loss of the generation's last training step; 0 otherwise
uint64 replay_transitions # pga variation: transitions in the replay buffer; 0 otherwise
