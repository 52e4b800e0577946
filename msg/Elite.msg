# One individual of an archive.
uint32 cell               # row-major cell index
uint32 depth_rank         # 0 = top of the cell's depth
uint64 id                 # id of the job that first evaluated it
uint64 parent_id          # 0 for random initial individuals
uint64 birth_generation
float64[] genotype
float64 fitness           # estimate used for ranking (median or mean over samples), or corrected value
float64[] descriptor      # mean descriptor, or corrected value
float64 descriptor_spread # RMS distance of descriptor samples to their mean (reproducibility)
uint64 samples            # samples received in total
