# The example plugin's task (src/noisy_rastrigin.cpp): minus the Rastrigin function of `dofs`
# genes in [-bound, bound], descriptor = the first two genes mapped to [0, 1], Gaussian noise on the
# fitness. `plugin` names the library (libeqd_task_plugin_example.so) that extract_qd loads.
task:
  name: noisy_rastrigin
  plugin: eqd_task_plugin_example
  dofs: 6                    # genes
  bound: 5.12                # genes in [-bound, bound] (the usual Rastrigin domain)
  fitness_noise: 1.0         # sd of the Gaussian noise on each fitness sample
  cells_per_dimension: 16    # 16 x 16 cells over the two descriptor dimensions
