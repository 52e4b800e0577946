# Overlay of external_python.test: no ground truth, so the corrected archive takes R re-evaluations
# through the Python evaluators.
task:
  has_ground_truth: false
