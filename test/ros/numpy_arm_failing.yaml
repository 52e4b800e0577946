# Overlay of external_failures.test: the numpy arm evaluators raise for every genotype whose gene 0
# exceeds 0.8 (a failed evaluation each).
task:
  evaluator:
    fail_above: 0.8
