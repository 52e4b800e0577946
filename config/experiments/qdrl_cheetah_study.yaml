# The QD-RL study's budget on `qdrl_cheetah` (config/campaigns/qdrl_study.yaml,
# docs/report_qdrl/): ME, PGA-ME and EPGA at the paper's 128 evaluations per generation with the
# presets' own policy-gradient settings (the authors' main.py: 5000 critic steps per generation,
# critic (128, 128); QDax's 100 policy-gradient steps per child), the corrected task (ReLU
# networks, no x in the observation, 1000-step episodes), and as many generations as 5 seeds of
# the three methods fit in a few hours here. Measured: a PGA-ME generation costs about 24 s of one
# core (TD3's 5000 critic steps and 63 x 100 policy-gradient steps, plus 128 rollouts of 43 ms),
# ME's about 5.5 s. Correcting a run's archive with R = 16 (about 760 elites x 16 rollouts of
# 30-45 ms) costs 510-600 s, more than ME's whole optimisation. Measured with two runs sharing the
# two cores: 40 generations did not fit (ME runs of 880 s), and at 30 an ME run takes 165-215 s
# plus the correction and a PGA-ME run about 21 s per generation plus the correction: about 4 h of
# one core for the 15 runs, 2 h on two free cores (measured: 87 min on two cores for the last 11).
# R = 16. Re-correcting finished runs from their final checkpoints with R = 8 (`eqd_run --resume
# RUN/checkpoint.eqd --set run.reevaluations=8`, same task, preset, overlay and seed) gives a
# corrected QD-score 1.4 % and 1.5 % lower for ME (seeds 1, 2), 2.1 % lower for PGA-ME and 1.4 %
# lower for EPGA (seed 1), and coverage 0.6-1.2 points lower: the bias left at R = 16 is of that
# order, alike for the three methods, and smaller than the gaps between their medians.
#   eqd_run --task qdrl_cheetah --algorithm epga --config config/experiments/qdrl_cheetah_study.yaml
algorithm:
  sampling_size: 128         # the paper's QD-RL budget per generation
run:
  generations: 30            # including the random initial one: 3,840 evaluations
  reevaluations: 16          # R for the corrected archive (paper: 512)
  checkpoint_every: 30       # a final checkpoint, to re-correct the archive with other R
  threads: 1
