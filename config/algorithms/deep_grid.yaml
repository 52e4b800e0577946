# Deep-Grid (Flageat & Cully 2020): each cell keeps its latest 32 arrivals (a newcomer always enters,
# the oldest leaves), ranked by fitness so the fittest is the top (the paper's table: "latest to
# enter, fitness ranked"); parents drawn uniformly over cells then fitness-proportionally within
# the depth. No re-evaluation. See docs/methods.md for the authors' code's variants.
algorithm:
  name: deep_grid
  sampling_size: 1024        # 1024 offspring x 1 sample
  samples: 1
  depth: 32
  depth_ordering:
    type: seniority
    replacement: oldest      # oldest (Deep-Grid, the paper) | random (a random slot: the authors' earlier code)
  selection: fitness_proportional
  fitness_estimator: mean    # authors' main.py default ("Average"); docs/methods.md
  sample_buffer_size: 500
  variation:
    type: iso_line_dd
    sigma_iso: 0.005
    sigma_line: 0.05
  extraction:
    type: none
