"""Constants, errors and the configuration helpers: YAML files, dotted keys, --set lists, seeds, paths,
the fingerprint of a run's configuration."""
import copy
import hashlib
import json
import os
import re
import sys

try:
    import yaml
except ImportError:  # pragma: no cover - depends on the interpreter
    sys.exit('campaign.py: needs PyYAML (Debian: python3-yaml); run it with /usr/bin/python3')

HERE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))   # scripts/
REPO = os.path.dirname(HERE)
CAMPAIGN_PY = os.path.join(HERE, 'campaign.py')   # what a Slurm array task and the --collect hint call


BUDGET_EXIT = 3  # eqd_run's exit code when the budget cannot be met (its --help, README)
BUDGET_MESSAGE = 'budget cannot be met'  # what the optimizer node logs then (the roslaunch runner)
CAMPAIGN_KEYS = {'name', 'description', 'task_definitions', 'runner', 'output', 'presets', 'tasks', 'seeds', 'set', 'threads',
                 'jobs', 'roslaunch', 'notes', 'backend', 'slurm'}
TASK_KEYS = {'seeds', 'set', 'config', 'presets', 'notes'}
ROSLAUNCH_KEYS = {'workers', 'worker_threads', 'base_port', 'own_master', 'timeout_s'}
RUNNERS = ('eqd_run', 'roslaunch')
BACKENDS = ('local', 'slurm')
# The campaign file's slurm keys and the options that override them: key -> (args attribute, flag).
SLURM_OPTIONS = {'partition': ('partition', '--partition'), 'time': ('time', '--time'), 'mem': ('mem', '--mem'),
                 'max_running': ('max_running', '--max-running'), 'poll_s': ('poll', '--poll')}
SLURM_KEYS = set(SLURM_OPTIONS) | {'sbatch_args'}
SLURM_TIME = re.compile(r'^(\d+-\d+(:\d+){0,2}|\d+(:\d+){0,2}|UNLIMITED|INFINITE)$')
SLURM_MEM = re.compile(r'^\d+[KMGT]?$')
ACTIVE = ('queued', 'running')   # statuses of a run whose array task has not ended
NOT_DONE_EXIT = 3


class CampaignError(Exception):
    """A campaign file or argument that cannot be run; exit code 2."""


def config_dir(override=None):
    return override or os.environ.get('EXTRACT_QD_CONFIG_DIR') or os.path.join(REPO, 'config')


def known_names(directory):
    if not os.path.isdir(directory):
        return []
    return sorted(f[:-5] for f in os.listdir(directory) if f.endswith('.yaml'))


def load_yaml(path):
    with open(path) as f:
        data = yaml.safe_load(f)
    return {} if data is None else data


def deep_merge(base, overlay):
    """Merges overlay into base the way eqd_run does: maps merge key by key, anything else replaces."""
    for key, value in (overlay or {}).items():
        if isinstance(value, dict) and isinstance(base.get(key), dict):
            deep_merge(base[key], value)
        else:
            base[key] = copy.deepcopy(value)
    return base


def set_dotted(tree, key, value):
    parts = key.split('.')
    node = tree
    for part in parts[:-1]:
        if not isinstance(node.get(part), dict):
            node[part] = {}
        node = node[part]
    node[parts[-1]] = value


def get_dotted(tree, key, default=None):
    node = tree
    for part in key.split('.'):
        if not isinstance(node, dict) or part not in node:
            return default
        node = node[part]
    return node


def yaml_value_text(value):
    """A value as eqd_run's --set parses it (YAML)."""
    if isinstance(value, str):
        try:
            if yaml.safe_load(value) == value:
                return value
        except yaml.YAMLError:
            pass
        return json.dumps(value)
    return json.dumps(value)


def parse_set_list(items, where):
    """KEY=VALUE strings (values parsed as YAML) into an ordered list of (key, value)."""
    out = []
    for item in items or []:
        if '=' not in item:
            raise CampaignError('%s: "%s" is not KEY=VALUE' % (where, item))
        key, text = item.split('=', 1)
        try:
            value = yaml.safe_load(text)
        except yaml.YAMLError as e:
            raise CampaignError('%s: value of %s is not YAML: %s' % (where, key, e))
        out.append((key.strip(), value))
    return out


def set_mapping(mapping, where):
    if mapping is None:
        return []
    if not isinstance(mapping, dict):
        raise CampaignError('%s must be a map of dotted keys (e.g. run.generations: 1000) to values' % where)
    for key in mapping:
        if not isinstance(key, str) or key.split('.')[0] not in ('algorithm', 'task', 'run'):
            raise CampaignError('%s: key "%s" must start with algorithm., task. or run.' % (where, key))
        if key in ('run.output', 'run.seed', 'run.resume_from'):
            raise CampaignError('%s: %s is set by the campaign itself' % (where, key))
    return list(mapping.items())


def seed_list(value, where):
    if isinstance(value, bool) or value is None:
        raise CampaignError('%s: seeds must be a count or a list of integers' % where)
    if isinstance(value, int):
        if value < 1:
            raise CampaignError('%s: seeds must be at least 1' % where)
        return list(range(1, value + 1))
    if isinstance(value, list) and value and all(isinstance(s, int) and not isinstance(s, bool) and s >= 0
                                                 for s in value):
        if len(set(value)) != len(value):
            raise CampaignError('%s: seeds repeat' % where)
        return list(value)
    raise CampaignError('%s: seeds must be a count (1..N) or a non-empty list of distinct integers >= 0' % where)


def resolve_path(path):
    if os.path.isabs(path):
        return path
    return os.path.join(REPO, path)


def shown_path(path):
    """A path relative to the repository when inside it (for messages and reports)."""
    path = os.path.abspath(path)
    return os.path.relpath(path, REPO) if path.startswith(REPO + os.sep) else path


def fingerprint(data):
    text = json.dumps(data, sort_keys=True, separators=(',', ':'), default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]
