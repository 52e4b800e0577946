# An external task (README "Evaluate on your own robot", docs/protocol.md): the planar 8-DoF arm
# with Gaussian fitness noise, evaluated outside this package by the Python client example
# scripts/examples/numpy_arm_evaluator.py. The optimiser reads only the shapes and bounds below;
# eqd_run and simulator_node refuse the task (they have no evaluator for it).
task:
  name: numpy_arm            # evaluators must announce this name in their heartbeats
  kind: external             # evaluations come from nodes that speak docs/protocol.md
  genotype_size: 8           # genes per genotype (evaluators announce it too)
  genotype_lower: 0.0        # a number for every gene, or a list of genotype_size numbers
  genotype_upper: 1.0        # variation clips offspring to [lower, upper]
  # initial_genotype_lower / initial_genotype_upper: bounds of the random initial genotypes
  # (default: the genotype bounds)
  descriptor_size: 2         # descriptor dimensions (evaluators announce it too)
  descriptor_lower: 0.0      # a number for every dimension, or a list of descriptor_size numbers
  descriptor_upper: 1.0
  cells_per_dimension: 16    # uniform bins per dimension (a number or a list): 16 x 16 = 256 cells
  fitness_offset: 1.2        # added to every fitness in QD-scores (1 + 2 x the fitness noise)
  has_ground_truth: true     # the evaluators answer noise-free jobs: the corrected archive asks them
                             # (a real robot has none: false, and R = run.reevaluations re-evaluations)
  evaluation_deadline: 0.0   # s one sample may take at most; 0: the optimizer's own deadlines
  evaluator:                 # the evaluators' own settings, passed on in experiment_config, never read here
    fitness_noise: 0.1       # sd of the Gaussian noise on each fitness sample
    descriptor_noise: 0.0    # sd on each descriptor coordinate
    fail_above: 2.0          # tests: genotypes whose gene 0 exceeds this raise (genes lie in [0, 1]: never)
    delay: 0.0               # s to sleep per evaluation (a slow evaluator, for benchmarks)
