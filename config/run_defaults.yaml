# Defaults of the `run` section, used when neither --config, --set nor a flag sets them.
run:
  seed: 0                    # run seed: selection, variation, extraction and all noise derive from it
  generations: 1000          # generations including the random initial one
  reevaluations: 512         # R: samples per elite for the corrected archive (tasks without ground truth)
  threads: 0                 # evaluation threads; 0 = every core
  output: output             # folder for metrics.csv, summary.json, corrected_archive.csv
  checkpoint_every: 0        # write OUTPUT/checkpoint.eqd every this many generations; 0 = never
  resume_from: ""            # checkpoint file to continue from (same algorithm, task and seed)
