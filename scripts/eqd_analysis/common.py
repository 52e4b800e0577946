"""Labels, constants and small formatting helpers shared by the analysis modules (and the
third-party imports, with the hint to use /usr/bin/python3 when one is missing)."""
import json
import math
import os
import sys

HERE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))   # scripts/
REPO = os.path.dirname(HERE)

# The third-party modules: the other modules import np, pd, plt and (scipy's) stats from here, so that a
# missing one stops with the hint below.
try:
    import numpy as np  # noqa: F401
    import pandas as pd  # noqa: F401
    import tabulate  # noqa: F401  (DataFrame.to_markdown)
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt  # noqa: F401
    from scipy import stats  # noqa: F401
except ImportError as e:  # pragma: no cover - depends on the interpreter
    sys.exit('analyse.py: %s; install python3-numpy python3-scipy python3-matplotlib python3-pandas '
             'python3-tabulate (scripts/install_deps.sh) and run it with /usr/bin/python3' % e)


METHOD_LABELS = {
    'me': 'ME', 'me_sampling': 'ME-Sampling', 'as': 'AS', 'deep_grid': 'Deep-Grid', 'adapt_me': 'Adapt-ME',
    'adapt_me_parallel': 'Adapt-ME (parallel)', 'eme': 'EME', 'me_reprod': 'ME-Reprod',
    'me_weighted': 'ME-Weighted', 'as_weighted': 'AS-Weighted', 'me_low_spread': 'ME-Low-Spread',
    'me_delta': 'ME-Delta', 'as_delta': 'AS-Delta', 'mome_x': 'MOME-X', 'aria': 'ARIA', 'pga_me': 'PGA-ME',
    'epga': 'EPGA', 'eme_gated': 'EME-Gated', 'eme_gated_uncertainty': 'EME-Gated-Unc.',
    'eme_gated_waiting': 'EME-Gated-Wait.',
}
TASK_LABELS = {
    'arm_fitness_noise': 'Arm (fitness noise)', 'arm_descriptor_noise': 'Arm (descriptor noise)',
    'arm_descriptor_noise_005': 'Arm (descriptor noise 0.05)', 'hexapod': 'Hexapod', 'walker': 'Walker',
    'ant': 'Ant', 'qdrl_walker': 'QD-RL Walker', 'qdrl_cheetah': 'QD-RL Cheetah', 'qdrl_ant': 'QD-RL Ant',
    'hexapod_sensor_noise': 'Hexapod (sensor noise)', 'walker_sensor_noise': 'Walker (sensor noise)',
    'ant_sensor_noise': 'Ant (sensor noise)',
}
METRICS = (('corrected_qd_score', 'corrected QD-score'),
           ('average_samples', 'average samples'),
           ('average_samples_received', 'average samples received'))
METRIC_NOTES = {
    'average_samples': 'the paper\'s metric: mean over the final top-layer elites of the samples stored in '
                       'each elite\'s buffer (capped at the buffer size, as in the authors\' code)',
    'average_samples_received': 'mean over the final top-layer elites of every sample each elite received '
                                '(uncapped; "not recorded" for runs written before summary.json had it)',
}
ALPHA = 0.05
EXACT_LIMIT = 200000   # ties: exact permutation test while C(n1 + n2, n1) <= this (10 vs 10 seeds: 184756)
EXACT_MAX_SEEDS = 50   # no ties: scipy's exact Mann-Whitney distribution up to this many seeds per method
SUMMARY_KEYS = ('corrected_qd_score', 'average_samples', 'task', 'seed')
METRICS_COLUMNS = ('generation', 'illusory_qd_score', 'average_samples', 'coverage', 'evaluations', 'extracted',
                   'offspring')
OPTIONAL_METRICS_COLUMNS = ('average_samples_received',)
RESULTS_FIELDS = ['task', 'method', 'seed', 'status', 'corrected_qd_score', 'corrected_coverage',
                  'corrected_max_fitness', 'illusory_qd_score', 'average_samples', 'average_samples_received',
                  'reevaluation_share', 'generations', 'evaluations', 'optimisation_s', 'problem']
PVALUE_FIELDS = ['task', 'metric', 'reference', 'method', 'state', 'n_ref', 'n_other', 'median_ref',
                 'median_other', 'U', 'test', 'p', 'p_holm', 'family', 'min_p', 'min_p_holm', 'significant',
                 'direction', 'sign']
# The paper's main study: its methods, its tasks, and the task groups its results section names.
PAPER_METHODS = ('me', 'me_sampling', 'as', 'deep_grid', 'adapt_me', 'eme')
PAPER_TASKS = ('arm_fitness_noise', 'arm_descriptor_noise', 'hexapod', 'walker', 'ant')
ARM_TASKS = ('arm_fitness_noise', 'arm_descriptor_noise')
HIGH_DIMENSIONAL_TASKS = ('hexapod', 'walker', 'ant')
LIMITED_DESCRIPTOR_NOISE = ('arm_fitness_noise', 'hexapod', 'walker')
LARGE_DESCRIPTOR_NOISE = ('arm_descriptor_noise', 'arm_descriptor_noise_005', 'ant')
QDRL_METHODS = ('me', 'pga_me', 'epga')
THRESHOLD_EME_ANT = 1e-3    # "outperforming all other approaches on Ant (p < 10^-3)"
THRESHOLD_EME_AS = 1e-3     # "significantly more samples than AS ... (p < 10^-3)"
THRESHOLD_EPGA_PGA = 5e-3   # "outperforms the PGA algorithm across all tasks (p < 5.10^-3)"


def label(method):
    return METHOD_LABELS.get(method, method)


def task_label(task):
    return TASK_LABELS.get(task, task)


def metric_label(metric):
    return dict(METRICS).get(metric, metric)


def ordered(items):
    """Unique items in first-seen order."""
    return list(dict.fromkeys(items))


def read_json(path):
    with open(path) as f:
        return json.load(f)


def fmt_p(p):
    if p is None or (isinstance(p, float) and math.isnan(p)):
        return 'n/a'
    if p < 1e-3:
        return '%.1e' % p
    return '%.3f' % p


def fmt_threshold(t):
    return '%g' % t


def fmt_range(values, fmt=fmt_p):
    lo, hi = min(values), max(values)
    return fmt(lo) if fmt(lo) == fmt(hi) else '%s to %s' % (fmt(lo), fmt(hi))
