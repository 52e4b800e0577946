# ARIA (Grillotti et al. 2023) as an Extract-QD configuration: no depth, no extraction; parents from
# the edge of the filled cells (a filled cell next to an empty one); each offspring is evaluated on
# N = 1024 perturbations of its genotype, and the natural-evolution-strategy variation moves a
# parent along the perturbations whose samples score best while staying in its cell (fitness
# under a reproducibility constraint). ARIA needs an order of magnitude more evaluations than the
# other methods: S = 8192 here gives 8 offspring per generation.
algorithm:
  name: aria
  sampling_size: 8192        # 8 offspring x 1024 perturbation samples
  samples: 1024              # N: perturbation samples per offspring (the paper: 1024 to 2048)
  depth: 1
  depth_ordering: fitness    # fitness estimate (the mean) over the perturbation samples
  selection: edge
  fitness_estimator: mean    # authors' main.py default ("Average"); docs/methods.md
  sample_buffer_size: 1024   # every perturbation sample is kept: the NES step reads them all
  variation:
    type: aria_nes
    perturbation: 0.02       # sigma of the perturbations, in genotype units
    learning_rate: 0.002     # NES step: learning_rate / (N sigma) * sum of centred-rank-weighted directions
  extraction:
    type: none
