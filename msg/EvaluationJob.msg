# One evaluation: `samples` independent rollouts of `genotype`.
uint64 id              # job id, unique within a run; results refer to it
uint64 generation      # optimiser generation that issued the job
float64[] genotype     # task genotype, within the task's genotype bounds
uint32 samples         # number of independent samples (rollouts) to return
uint64 noise_seed      # every random draw of this job derives from this seed
float64 perturbation_sigma  # > 0: sample s evaluates genotype + sigma * eps_s (ARIA); 0: the genotype
bool record_transitions     # return each sample's transitions (policy-gradient variations)
bool noise_free             # return the noise-free value as one sample (ground truth of an external task)
