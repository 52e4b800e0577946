#!/usr/bin/env python3
"""Runs a campaign: every (preset, task, seed) of a YAML campaign file, one output folder per run.

    /usr/bin/python3 scripts/campaign.py config/campaigns/arm_quick.yaml --output out/arm_quick --jobs 2

Use Debian's /usr/bin/python3 (it has python3-yaml; a pyenv python3 earlier on PATH may not).
Each run goes to OUTPUT/<task>/<preset>/seed_<n>/ with the files eqd_run writes (metrics.csv,
summary.json, corrected_archive.csv, archive.csv) plus run.json (what this tool ran) and run.log
(the runner's output). OUTPUT/campaign.json lists the planned runs and their status; analyse.py
reads it.

Resuming: a run is finished when its summary.json parses, names the expected task, seed,
generations and sampling size, and its run.json carries the fingerprint of the run's configuration
(preset, task, run defaults and overlay files as parsed YAML, the --set overrides, the seed). Any
other folder (a crash, a kill, a changed configuration) is deleted and run again. Running the same
command again therefore only does what is missing.

An `as` run on a task whose container is too large for the sampling size (eqd_run exits 3, its
code for a budget that cannot be met) is recorded as undefined (undefined.json), like the paper's blank entries;
it is not a failure. Any other failing run is reported with its log path, the campaign goes on, and
the exit code is 1 at the end. A campaign naming an unknown preset or task is refused before any
run (exit 2) with the known names; --skip-unavailable runs the available tasks and records the
others as not run.

Backends: `local` (the default) runs --jobs runs at a time on this machine. `slurm` (--backend
slurm, or `backend: slurm` in the campaign) submits the runs still to do as ONE Slurm array job,
one run per array task; each task calls `campaign.py --run-one INDEX --spec SPEC`, which runs the
same eqd_run command into the same run folder (run.json, run.log, undefined.json) as the local
backend. The submission is kept in OUTPUT/slurm/<submitted>/ (spec.json, job.sh, job.json, every
task's Slurm output task_<i>.out and exit file task_<i>.json). campaign.py follows the job with
squeue; the state of an ended task is read from its run folder and exit file (sacct, when the
cluster has accounting, only adds the Slurm state of a task that ended without one). Running the
command again submits only the runs that are neither finished nor queued or running; --no-wait
submits and returns, --collect reports (and records in campaign.json) without submitting.

Exit codes: 0 every selected run finished or is undefined, 1 some run failed, 2 bad campaign or
arguments (or sbatch refused the job), 3 (slurm) some runs are still queued or running (whatever
the others did): check again later, 130 interrupted. With --collect, a run never submitted counts
as failed (1).
"""
import argparse
import concurrent.futures
import copy
import hashlib
import json
import os
import queue
import re
import shlex
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time

try:
    import yaml
except ImportError:  # pragma: no cover - depends on the interpreter
    sys.exit('campaign.py: needs PyYAML (Debian: python3-yaml); run it with /usr/bin/python3')

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
BUDGET_EXIT = 3  # eqd_run's exit code when the budget cannot be met (its --help, README)
BUDGET_MESSAGE = 'budget cannot be met'  # what the optimizer node logs then (the roslaunch runner)
CAMPAIGN_KEYS = {'name', 'description', 'runner', 'output', 'presets', 'tasks', 'seeds', 'set', 'threads',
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


# ---------------------------------------------------------------------------------------------
# Configuration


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


class Run:
    def __init__(self, task, preset, seed, directory, overlay, overrides, merged, fp, expected=None):
        self.task, self.preset, self.seed = task, preset, seed
        self.directory = directory
        self.overlay = overlay        # absolute path or None
        self.overrides = overrides    # [(key, value)] in order
        self.merged = merged          # the merged configuration tree as eqd_run will see it
        self.fingerprint = fp
        self.status = 'pending'
        self.message = ''
        self.duration = None
        self.slot = None
        self.runner = 'eqd_run'       # set by start()
        self.started = None           # time.time() when the runner started (or the array task was seen running)
        self.process = None
        self.log_file = None
        self._expected = expected     # what summary.json must say, when there is no merged tree (--run-one)

    @property
    def label(self):
        return '%s/%s/seed_%d' % (self.task, self.preset, self.seed)

    @property
    def log(self):
        return os.path.join(self.directory, 'run.log')

    def expected(self):
        if self._expected is not None:
            return dict(self._expected)
        return {
            'task': get_dotted(self.merged, 'task.name', self.task),
            'seed': self.seed,
            'generations': get_dotted(self.merged, 'run.generations'),
            'sampling_size': get_dotted(self.merged, 'algorithm.sampling_size'),
        }

    def to_spec(self, command):
        """The run as one entry of a Slurm submission's spec.json (what --run-one needs)."""
        return {'label': self.label, 'task': self.task, 'preset': self.preset, 'seed': self.seed,
                'directory': self.directory, 'overlay': self.overlay,
                'overrides': [[key, value] for key, value in self.overrides],
                'fingerprint': self.fingerprint, 'expected': self.expected(), 'command': command}

    @classmethod
    def from_spec(cls, entry):
        return cls(entry['task'], entry['preset'], entry['seed'], entry['directory'], entry['overlay'],
                   [tuple(kv) for kv in entry['overrides']], None, entry['fingerprint'], entry['expected'])


def read_campaign(path):
    try:
        campaign = load_yaml(path)
    except (OSError, yaml.YAMLError) as e:
        raise CampaignError('cannot read campaign %s: %s' % (path, e))
    if not isinstance(campaign, dict):
        raise CampaignError('%s: a campaign is a YAML map' % path)
    unknown = sorted(set(campaign) - CAMPAIGN_KEYS)
    if unknown:
        raise CampaignError('%s: unknown keys %s (known: %s)' % (path, ', '.join(unknown), ', '.join(sorted(CAMPAIGN_KEYS))))
    return campaign


def campaign_presets_and_tasks(path, campaign):
    """(presets, {task: spec}) as the campaign names them."""
    presets = campaign.get('presets')
    if not isinstance(presets, list) or not presets or not all(isinstance(p, str) for p in presets):
        raise CampaignError('%s: presets must be a non-empty list of preset names' % path)
    tasks = campaign.get('tasks')
    if isinstance(tasks, list):
        tasks = {t: {} for t in tasks}
    if not isinstance(tasks, dict) or not tasks:
        raise CampaignError('%s: tasks must be a non-empty list or map of task names' % path)
    return presets, tasks


def check_presets(presets, tasks, presets_known, cdir):
    bad_presets = [p for p in presets if p not in presets_known]
    for task, spec in tasks.items():
        for p in (spec or {}).get('presets', []) or [] if isinstance(spec, dict) else []:
            if p not in presets_known and p not in bad_presets:
                bad_presets.append(p)
    if bad_presets:
        raise CampaignError('unknown preset(s) %s; known presets (%s/algorithms): %s' %
                            (', '.join(bad_presets), cdir, ', '.join(presets_known)))


def subset(option, value, allowed, what):
    """The names of a comma-separated --tasks or --presets, each of them in allowed; None without one."""
    if not value:
        return None
    chosen = [x.strip() for x in value.split(',') if x.strip()]
    not_in = [x for x in chosen if x not in allowed]
    if not_in:
        raise CampaignError('%s: %s not in the campaign (its %s: %s)' % (option, ', '.join(not_in), what, ', '.join(allowed)))
    return chosen


def plan_task(path, task, spec, common):
    """(the task's plan entry, why it cannot run or '', its overlay path, its --set list)."""
    spec = spec or {}
    if not isinstance(spec, dict):
        raise CampaignError('%s: tasks.%s must be a map' % (path, task))
    unknown = sorted(set(spec) - TASK_KEYS)
    if unknown:
        raise CampaignError('%s: tasks.%s: unknown keys %s (known: %s)' % (path, task, ', '.join(unknown), ', '.join(sorted(TASK_KEYS))))
    seeds = seed_list(spec['seeds'], '%s: tasks.%s.seeds' % (path, task)) if 'seeds' in spec else common['seeds']
    overlay = resolve_path(spec['config']) if spec.get('config') else None
    reasons = []
    if task not in common['tasks_known']:
        reasons.append('no task config %s/tasks/%s.yaml on this checkout (known tasks: %s)' % (
            shown_path(common['cdir']), task, ', '.join(common['tasks_known'])))
    if overlay and not os.path.exists(overlay):
        reasons.append('overlay %s does not exist' % os.path.relpath(overlay, REPO))
    task_set = set_mapping(spec.get('set'), '%s: tasks.%s.set' % (path, task))
    entry = {'presets': list(spec.get('presets') or common['presets']), 'seeds': seeds,
             'config': os.path.relpath(overlay, REPO) if overlay else None, 'set': dict(task_set),
             'selected': common['selected_tasks'] is None or task in common['selected_tasks'],
             'available': not reasons, 'reason': '; '.join(reasons), 'notes': spec.get('notes', '')}
    return entry, '; '.join(reasons), overlay, common['set'] + task_set


def task_runs(task, entry, overlay, task_set, common, args):
    """The selected runs of one available task, each with its merged configuration and fingerprint."""
    cdir = common['cdir']
    overlay_tree = load_yaml(overlay) if overlay else {}
    task_tree = load_yaml(os.path.join(cdir, 'tasks', task + '.yaml'))
    runs = []
    for preset in entry['presets']:
        if common['selected_presets'] is not None and preset not in common['selected_presets']:
            continue
        preset_tree = load_yaml(os.path.join(cdir, 'algorithms', preset + '.yaml'))
        for seed in entry['seeds']:
            if args.seeds and seed not in args.seeds:
                continue
            merged = {}
            for tree in (common['run_defaults'], preset_tree, task_tree, overlay_tree):
                deep_merge(merged, tree)
            for key, value in task_set:
                set_dotted(merged, key, value)
            set_dotted(merged, 'run.seed', seed)
            fp = fingerprint({'preset': preset_tree, 'task': task_tree, 'run_defaults': common['run_defaults'],
                              'overlay': overlay_tree, 'set': task_set, 'seed': seed,
                              'preset_name': preset, 'task_name': task})
            directory = os.path.join(common['output'], task, preset, 'seed_%d' % seed)
            runs.append(Run(task, preset, seed, directory, overlay, task_set, merged, fp))
    return runs


def load_campaign(path, args):
    """Parses and validates the campaign; returns (campaign dict, plan dict, runs, unavailable, output)."""
    campaign = read_campaign(path)
    cdir = config_dir(args.config_dir)
    presets_known = known_names(os.path.join(cdir, 'algorithms'))
    presets, tasks = campaign_presets_and_tasks(path, campaign)
    common = {'cdir': cdir, 'presets': presets, 'tasks_known': known_names(os.path.join(cdir, 'tasks')),
              'seeds': seed_list(campaign.get('seeds', 10), '%s: seeds' % path),
              'set': set_mapping(campaign.get('set'), '%s: set' % path) + parse_set_list(args.set, '--set')}
    check_presets(presets, tasks, presets_known, cdir)
    common['selected_tasks'] = subset('--tasks', args.tasks, list(tasks), 'tasks')
    common['selected_presets'] = subset('--presets', args.presets, presets, 'presets')
    run_defaults_path = os.path.join(cdir, 'run_defaults.yaml')
    common['run_defaults'] = load_yaml(run_defaults_path) if os.path.exists(run_defaults_path) else {}
    output = os.path.abspath(args.output or resolve_path(campaign.get('output') or os.path.join('output', 'campaigns', campaign.get('name', 'campaign'))))
    common['output'] = output

    plan, runs, unavailable = {}, [], {}
    for task, spec in tasks.items():
        plan[task], reason, overlay, task_set = plan_task(path, task, spec, common)
        if not plan[task]['selected']:
            continue
        if reason:
            unavailable[task] = reason
            continue
        runs += task_runs(task, plan[task], overlay, task_set, common, args)
    if unavailable and not args.skip_unavailable:
        lines = ['task %s: %s' % (t, r) for t, r in unavailable.items()]
        raise CampaignError('tasks not available on this checkout:\n  ' + '\n  '.join(lines) +
                            '\nrun the others with --skip-unavailable, or choose tasks with --tasks')
    return campaign, plan, runs, unavailable, output


# ---------------------------------------------------------------------------------------------
# Run state


def read_json(path):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def finished_state(run):
    """'ok' or 'undefined' when the folder holds a finished run of this configuration, else None."""
    meta = read_json(os.path.join(run.directory, 'run.json'))
    if not meta or meta.get('fingerprint') != run.fingerprint:
        return None
    undefined = read_json(os.path.join(run.directory, 'undefined.json'))
    if undefined and undefined.get('fingerprint') == run.fingerprint:
        return 'undefined'
    summary = read_json(os.path.join(run.directory, 'summary.json'))
    if not isinstance(summary, dict) or 'corrected_qd_score' not in summary:
        return None
    for key, value in run.expected().items():
        if value is not None and summary.get(key) != value:
            return None
    if not os.path.exists(os.path.join(run.directory, 'metrics.csv')):
        return None
    return 'ok'


def clear_folder(run, output):
    """Deletes a partial run folder (only ever below the campaign output)."""
    real = os.path.realpath(run.directory)
    if not real.startswith(os.path.realpath(output) + os.sep):
        raise RuntimeError('refusing to delete %s: outside %s' % (real, output))
    if os.path.isdir(real):
        shutil.rmtree(real)


# ---------------------------------------------------------------------------------------------
# Runners


def find_eqd_run(explicit=None):
    """eqd_run of a built catkin workspace: --eqd-run, $EQD_RUN, $EQD_WORKSPACE/devel, every devel or
    install space on $CMAKE_PREFIX_PATH (a sourced setup.bash), the repository's .workspace/, PATH."""
    candidates = []
    if explicit:
        candidates.append(explicit)
    if os.environ.get('EQD_RUN'):
        candidates.append(os.environ['EQD_RUN'])
    if os.environ.get('EQD_WORKSPACE'):
        candidates.append(os.path.join(os.environ['EQD_WORKSPACE'], 'devel', 'lib', 'extract_qd', 'eqd_run'))
    for prefix in os.environ.get('CMAKE_PREFIX_PATH', '').split(os.pathsep):
        if prefix:
            candidates.append(os.path.join(prefix, 'lib', 'extract_qd', 'eqd_run'))
    candidates.append(os.path.join(REPO, '.workspace', 'devel', 'lib', 'extract_qd', 'eqd_run'))
    on_path = shutil.which('eqd_run')
    if on_path:
        candidates.append(on_path)
    for c in candidates:
        if os.path.isfile(c) and os.access(c, os.X_OK):
            return os.path.abspath(c)
    raise CampaignError('cannot find eqd_run; build the workspace (bash scripts/build.sh) and source its '
                        'devel/setup.bash, or pass --eqd-run PATH. Looked in:\n  ' + '\n  '.join(candidates))


def eqd_run_command(run, eqd_run, threads):
    cmd = [eqd_run, '--task', run.task, '--algorithm', run.preset]
    if run.overlay:
        cmd += ['--config', run.overlay]
    for key, value in run.overrides:
        cmd += ['--set', '%s=%s' % (key, yaml_value_text(value))]
    cmd += ['--seed', str(run.seed), '--threads', str(threads), '--output', run.directory]
    return cmd


LAUNCH_ARGS = {'run.generations': 'generations', 'algorithm.sampling_size': 'sampling_size',
               'run.reevaluations': 'reevaluations', 'run.checkpoint_every': 'checkpoint_every'}


def roslaunch_command(run, options, slot):
    """roslaunch of experiment.launch in its own namespace (and by default its own master): the
    overlay file and --set keys become one overlay YAML; keys the launch file sets itself after the
    overlay become launch arguments."""
    overlay = {}
    if run.overlay:
        deep_merge(overlay, load_yaml(run.overlay))
    for key, value in run.overrides:
        set_dotted(overlay, key, value)
    args = {}
    for key, arg in LAUNCH_ARGS.items():
        value = get_dotted(run.merged, key)
        if value is not None:
            args[arg] = value
    # Drop what the launch file would overwrite anyway (it sets these params after the overlay).
    for key in list(LAUNCH_ARGS) + ['run.seed', 'run.output', 'run.threads']:
        section, _, name = key.partition('.')
        if isinstance(overlay.get(section), dict):
            overlay[section].pop(name, None)
    overlay_path = os.path.join(run.directory, 'campaign_overlay.yaml')
    with open(overlay_path, 'w') as f:
        yaml.safe_dump(overlay, f, default_flow_style=False)
    port = int(options.get('base_port', 11611)) + slot
    cmd = ['rosrun', 'extract_qd', 'run_experiment']  # roslaunch, exiting with the optimizer's status
    if options.get('own_master', True):
        cmd += ['-p', str(port)]
    cmd += ['task:=' + run.task, 'algorithm:=' + run.preset,
            'seed:=%d' % run.seed, 'output_dir:=' + run.directory, 'config:=' + overlay_path,
            'workers:=%d' % int(options.get('workers', 2)),
            'worker_threads:=%d' % int(options.get('worker_threads', 1)),
            'exit_when_done:=true', 'image_every:=0']
    cmd += ['%s:=%s' % (arg, value) for arg, value in sorted(args.items())]
    env = dict(os.environ)
    env['ROS_NAMESPACE'] = '/campaign_%s_%s_s%d' % (run.task, run.preset, run.seed)
    env['ROS_LOG_DIR'] = os.path.join(run.directory, 'ros_log')
    if options.get('own_master', True):
        env['ROS_MASTER_URI'] = 'http://localhost:%d' % port
    return cmd, env


def check_roslaunch():
    if not shutil.which('roslaunch'):
        raise CampaignError('runner roslaunch: roslaunch is not on PATH; source the workspace\'s devel/setup.bash')
    try:
        out = subprocess.run(['rospack', 'find', 'extract_qd'], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             universal_newlines=True, timeout=30)
    except OSError as e:
        raise CampaignError('runner roslaunch: rospack failed: %s' % e)
    if out.returncode != 0:
        raise CampaignError('runner roslaunch: the package extract_qd is not on ROS_PACKAGE_PATH; source the '
                            'workspace\'s devel/setup.bash')


# ---------------------------------------------------------------------------------------------
# Progress


def hms(seconds):
    seconds = int(round(max(0.0, seconds)))
    h, rest = divmod(seconds, 3600)
    m, s = divmod(rest, 60)
    return '%d:%02d:%02d' % (h, m, s) if h else '%d:%02d' % (m, s)


class Progress:
    def __init__(self, total_to_run, jobs, quiet=False):
        self.total = total_to_run
        self.jobs = jobs
        self.done = 0
        self.start = time.time()
        self.durations = {}
        self.quiet = quiet

    def estimate(self, run):
        for key in ((run.task, run.preset), (run.task,), ()):
            values = [d for k, ds in self.durations.items() for d in ds if k[:len(key)] == key]
            if values:
                return sum(values) / len(values)
        return None

    def eta(self, pending, running):
        estimates = [self.estimate(r) for r in pending]
        now = time.time()
        left = 0.0
        for r in running:
            e = self.estimate(r)
            if e is None:
                return None
            left += max(0.0, e - (now - (r.started or now)))
        if any(e is None for e in estimates):
            return None
        return (sum(estimates) + left) / max(1, self.jobs)

    def record(self, run):
        self.done += 1
        self.durations.setdefault((run.task, run.preset), []).append(run.duration)

    def line(self, run, pending, running):
        eta = self.eta(pending, running)
        detail = run.message
        print('[%*d/%d] %-9s %-45s %6.1f s  %s| elapsed %s, ETA %s' % (
            len(str(self.total)), self.done, self.total, run.status, run.label, run.duration,
            (detail + '  ') if detail else '', hms(time.time() - self.start),
            hms(eta) if eta is not None else '?'), flush=True)


# ---------------------------------------------------------------------------------------------
# Options


class Context:
    """One invocation: its arguments, the campaign and its runs, and the options taken from both."""

    def __init__(self, args, argv):
        self.args, self.argv = args, argv
        self.campaign, self.plan, self.runs, self.unavailable, self.output = load_campaign(args.campaign, args)
        self.name = self.campaign.get('name', args.campaign)
        self.manifest = os.path.join(self.output, 'campaign.json')
        self.eqd_run = None
        self.slurm = None


def int_option(value, name, minimum):
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise CampaignError('%s must be an integer >= %d, not %r' % (name, minimum, value))
    return value


def choice(value, allowed, name):
    if value not in allowed:
        raise CampaignError('%s must be one of %s, not %s' % (name, ', '.join(allowed), value))
    return value


def setup(args, argv):
    """The Context of this invocation, every option checked (CampaignError names the wrong one)."""
    ctx = Context(args, argv)
    campaign = ctx.campaign
    ctx.runner = choice(args.runner or campaign.get('runner', 'eqd_run'), RUNNERS, 'runner')
    ctx.backend = choice(args.backend or campaign.get('backend', 'local'), BACKENDS,
                         '--backend' if args.backend else 'backend')
    ctx.jobs = args.jobs if args.jobs is not None else int_option(campaign.get('jobs', 1), 'jobs', 1)
    ctx.threads = args.threads if args.threads is not None else int_option(campaign.get('threads', 1), 'threads', 0)
    if ctx.jobs < 1 or ctx.threads < 0:
        raise CampaignError('--jobs must be >= 1 and --threads >= 0')
    ctx.ros_options = campaign.get('roslaunch') or {}
    if not isinstance(ctx.ros_options, dict):
        raise CampaignError('roslaunch must be a map (keys: %s)' % ', '.join(sorted(ROSLAUNCH_KEYS)))
    unknown = sorted(set(ctx.ros_options) - ROSLAUNCH_KEYS)
    if unknown:
        raise CampaignError('roslaunch: unknown keys %s (known: %s)' % (', '.join(unknown), ', '.join(sorted(ROSLAUNCH_KEYS))))
    if ctx.backend == 'slurm':
        ctx.slurm = slurm_options(ctx)
    else:
        refuse_slurm_flags(args)
    return ctx


def refuse_slurm_flags(args):
    used = [flag for attr, flag in SLURM_OPTIONS.values() if getattr(args, attr) is not None]
    used += [flag for flag, on in (('--sbatch-arg', args.sbatch_arg), ('--no-wait', args.no_wait),
                                   ('--collect', args.collect)) if on]
    if used:
        raise CampaignError('%s: only with --backend slurm (or backend: slurm in the campaign); this campaign '
                            'runs on the local backend' % ', '.join(used))


def slurm_options(ctx):
    """The slurm settings: the campaign's slurm map, overridden by the command-line options."""
    args, given = ctx.args, ctx.campaign.get('slurm')
    given = {} if given is None else given
    if not isinstance(given, dict):
        raise CampaignError('slurm must be a map (keys: %s)' % ', '.join(sorted(SLURM_KEYS)))
    unknown = sorted(set(given) - SLURM_KEYS)
    if unknown:
        raise CampaignError('slurm: unknown keys %s (known: %s)' % (', '.join(unknown), ', '.join(sorted(SLURM_KEYS))))
    opts, where = {'poll_s': 10.0}, {'poll_s': 'slurm.poll_s'}
    for key, (attr, flag) in SLURM_OPTIONS.items():
        if getattr(args, attr) is not None:
            opts[key], where[key] = getattr(args, attr), flag
        elif key in given:
            opts[key], where[key] = given[key], 'slurm.' + key
    extra = given.get('sbatch_args') or []
    if not isinstance(extra, list) or not all(isinstance(a, str) for a in extra):
        raise CampaignError('slurm.sbatch_args must be a list of strings, e.g. ["--account=abc", "--qos=short"]')
    opts['sbatch_args'] = list(extra) + list(args.sbatch_arg or [])
    check_slurm_values(opts, where)
    if args.jobs is not None:
        raise CampaignError('--jobs is for the local backend; with --backend slurm every run is an array task '
                            '(--max-running limits how many run at once)')
    if ctx.threads < 1:
        raise CampaignError('threads 0 ("every core") is no Slurm request; give the CPUs per run with --threads N '
                            '(N >= 1, or threads: N in the campaign)')
    if ctx.runner != 'eqd_run':
        raise CampaignError('runner %s: the slurm backend runs eqd_run only (a roslaunch run needs its own ROS '
                            'master and simulator nodes); use --runner eqd_run' % ctx.runner)
    return opts


def check_slurm_values(opts, where):
    value = opts.get('partition')
    if value is not None and (not isinstance(value, str) or not value or re.search(r'[\s,]', value)):
        raise CampaignError('%s: %r is not a partition name' % (where['partition'], value))
    value = opts.get('time')
    if value is not None and (not isinstance(value, str) or not SLURM_TIME.match(value)):
        raise CampaignError('%s: %r is not a Slurm time limit per run: minutes ("30"), "MM:SS", "HH:MM:SS", '
                            '"D-HH", "D-HH:MM" or "D-HH:MM:SS" (quote it in YAML: unquoted 2:00:00 is the number '
                            '7200)' % (where['time'], value))
    value = opts.get('mem')
    if isinstance(value, int) and not isinstance(value, bool):
        value = opts['mem'] = str(value)
    if value is not None and (not isinstance(value, str) or not SLURM_MEM.match(value)):
        raise CampaignError('%s: %r is not a memory size per run (MB as a number, or 500M, 4G)' % (where['mem'], value))
    if opts.get('max_running') is not None:
        int_option(opts['max_running'], where['max_running'], 1)
    value = opts['poll_s']
    if isinstance(value, bool) or not isinstance(value, (int, float)) or value <= 0:
        raise CampaignError('%s must be a number of seconds > 0, not %r' % (where['poll_s'], value))


# ---------------------------------------------------------------------------------------------
# Manifest, progress lines and the closing summary (both backends)


def write_json(path, data):
    tmp = '%s.tmp%d' % (path, os.getpid())
    with open(tmp, 'w') as f:
        json.dump(data, f, indent=1)
    os.replace(tmp, path)


def write_manifest(ctx, invocation):
    previous = read_json(ctx.manifest) or {}
    history = [h for h in previous.get('invocations', [])
               if h.get('started') != invocation['started'] and (h.get('runs_done') or h.get('slurm_job'))]
    history.append(invocation)
    campaign, output = ctx.campaign, ctx.output
    write_json(ctx.manifest, {
        'invocations': history,
        'campaign': campaign.get('name', os.path.splitext(os.path.basename(ctx.args.campaign))[0]),
        'campaign_file': os.path.abspath(ctx.args.campaign),
        'description': campaign.get('description', ''),
        'runner': ctx.runner,
        'backend': ctx.backend,
        'updated': time.strftime('%Y-%m-%dT%H:%M:%S'),
        'output': output,
        'set': dict(set_mapping(campaign.get('set'), 'set')),
        'tasks': ctx.plan,
        'unavailable': ctx.unavailable,
        'runs': [{'task': r.task, 'preset': r.preset, 'seed': r.seed,
                  'folder': os.path.relpath(r.directory, output), 'status': r.status,
                  'message': r.message, 'seconds': r.duration} for r in ctx.runs],
    })


def tail(path, lines=6):
    try:
        with open(path, errors='replace') as f:
            return ''.join(f.readlines()[-lines:])
    except OSError:
        return ''


def unfinished_runs(runs):
    """Marks the runs whose folders hold a finished run as such ('finished before'); returns the others."""
    todo = []
    for r in runs:
        state = finished_state(r)
        if state:
            r.status, r.message = state, 'finished before'
        else:
            todo.append(r)
    return todo


def report_run(ctx, run, progress, pending, running, invocation):
    """One ended run: its progress line (failures with the end of the log, on stderr), the manifest."""
    progress.record(run)
    invocation['runs_done'] = progress.done
    invocation['seconds'] = round(time.time() - progress.start, 1)
    if run.status == 'FAILED':
        print('campaign.py: run %s FAILED (%s)\n%s' % (
            run.label, run.message, ''.join('    ' + l + '\n' for l in tail(run.log, 5).splitlines())),
            file=sys.stderr, flush=True)
    if not ctx.args.quiet or run.status == 'FAILED':
        progress.line(run, pending, running)
    write_manifest(ctx, invocation)


def closing(ctx, started, interrupted=False):
    """Prints the closing summary; returns the exit code."""
    counts = {}
    for r in ctx.runs:
        counts[r.status] = counts.get(r.status, 0) + 1
    print('campaign %s: %s in %s; manifest %s' % (
        ctx.name, ', '.join('%d %s' % (n, s) for s, n in sorted(counts.items())),
        hms(time.time() - started), ctx.manifest), flush=True)
    failed = [r for r in ctx.runs if r.status == 'FAILED']
    for r in failed:
        print('  FAILED %s: %s' % (r.label, r.message), file=sys.stderr)
    for task, reason in ctx.unavailable.items():
        print('  NOT RUN task %s: %s' % (task, reason))
    if interrupted:
        return 130
    if any(r.status in ACTIVE for r in ctx.runs):
        return NOT_DONE_EXIT
    return 1 if failed or counts.get('not submitted') else 0


def raise_interrupt(sig=None, frame=None):
    raise KeyboardInterrupt


# ---------------------------------------------------------------------------------------------
# Running one run (the local pool's workers and every Slurm array task)


def start(run, runner, eqd_run, threads, ros_options, slot, output, command=None):
    """Clears the run folder, writes run.json and starts the runner, its output going to run.log.
    command (a Slurm array task's) replaces the eqd_run command built here; it is the same one."""
    clear_folder(run, output)
    os.makedirs(run.directory)
    if runner == 'eqd_run':
        cmd = list(command) if command else eqd_run_command(run, eqd_run, threads)
        env = dict(os.environ)
        env['EXTRACT_QD_CONFIG_DIR'] = config_dir(None)
    else:
        cmd, env = roslaunch_command(run, ros_options, slot)
    meta = {'fingerprint': run.fingerprint, 'task': run.task, 'preset': run.preset, 'seed': run.seed,
            'runner': runner, 'command': cmd, 'overlay': run.overlay, 'set': run.overrides,
            'expected': run.expected(), 'started': time.strftime('%Y-%m-%dT%H:%M:%S')}
    with open(os.path.join(run.directory, 'run.json'), 'w') as f:
        json.dump(meta, f, indent=1)
    log = open(run.log, 'w')
    log.write('$ %s\n' % ' '.join(cmd))
    log.flush()
    run.log_file = log
    run.started = time.time()
    run.slot = slot
    run.status = 'running'
    run.runner = runner
    run.process = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=env, cwd=run.directory,
                                   start_new_session=True)


def wait_run(run, timeout=0.0):
    """The runner's exit code; a runner still going after timeout seconds (if > 0) is stopped first."""
    try:
        return run.process.wait(timeout=timeout if timeout > 0 else None)
    except subprocess.TimeoutExpired:
        os.killpg(run.process.pid, signal.SIGTERM)
        returncode = run.process.wait()
        with open(run.log, 'a') as f:
            f.write('\ncampaign.py: killed after timeout_s = %.0f s\n' % timeout)
        return returncode


def stop_run(run):
    """Stops a started runner and its children: SIGTERM, SIGKILL after 10 s."""
    if run.process is None or run.process.poll() is not None:
        return
    try:
        os.killpg(run.process.pid, signal.SIGTERM)
        run.process.wait(timeout=10)
    except subprocess.TimeoutExpired:
        os.killpg(run.process.pid, signal.SIGKILL)
        run.process.wait()
    except OSError:
        pass


def ok_message(run):
    summary = read_json(os.path.join(run.directory, 'summary.json')) or {}
    return 'corrected QD %.2f, samples %.1f' % (summary.get('corrected_qd_score') or 0, summary.get('average_samples') or 0)


def finish(run, returncode):
    run.duration = time.time() - run.started
    run.log_file.close()
    text = tail(run.log, 400)
    state = finished_state(run)
    if state == 'ok' and returncode == 0:
        run.status = 'ok'
        run.message = ok_message(run)
        return
    by_eqd_run = run.runner == 'eqd_run'
    if (by_eqd_run and returncode == BUDGET_EXIT) or (not by_eqd_run and BUDGET_MESSAGE in text):
        reason = next((re.sub(r'\x1b\[[0-9;]*m', '', l).strip() for l in text.splitlines() if BUDGET_MESSAGE in l),
                      'eqd_run exit %d: the budget cannot be met' % BUDGET_EXIT)
        with open(os.path.join(run.directory, 'undefined.json'), 'w') as f:
            json.dump({'fingerprint': run.fingerprint, 'reason': reason}, f, indent=1)
        run.status = 'undefined'
        run.message = 'budget cannot be met'
        return
    run.status = 'FAILED'
    run.message = 'exit %s; log %s' % (returncode, run.log)


# ---------------------------------------------------------------------------------------------
# Local backend: --jobs runs at a time on this machine


class LocalPool:
    """A thread per slot (concurrent.futures), each starting a run and waiting for its runner."""

    def __init__(self, ctx):
        self.ctx = ctx
        self.slots = queue.Queue()
        for slot in range(ctx.jobs):
            self.slots.put(slot)
        self.lock = threading.Lock()
        self.stopping = False
        self.timeout = float(ctx.ros_options.get('timeout_s', 0)) if ctx.runner == 'roslaunch' else 0.0

    def work(self, run):
        """Runs one run to its end; False when the pool was stopped before or while it ran."""
        ctx = self.ctx
        slot = self.slots.get()
        try:
            with self.lock:
                if self.stopping:
                    return False
                start(run, ctx.runner, ctx.eqd_run, ctx.threads, ctx.ros_options, slot, ctx.output)
            finish(run, wait_run(run, self.timeout))
            if self.stopping and run.status == 'FAILED':
                run.status, run.message = 'interrupted', 'stopped by Ctrl-C or SIGTERM'
                return False
            return True
        finally:
            self.slots.put(slot)

    def stop(self, runs):
        with self.lock:
            self.stopping = True
        started = [r for r in runs if r.process is not None]
        for r in started:
            if r.process.poll() is None:
                try:
                    os.killpg(r.process.pid, signal.SIGTERM)
                except OSError:
                    pass
        for r in started:
            stop_run(r)


def run_local(ctx, todo, progress, invocation):
    """Runs todo on the local pool, a line per ended run and a status line every 30 s of silence.
    True when interrupted (Ctrl-C, SIGTERM): the running runs are stopped."""
    pool = LocalPool(ctx)
    executor = concurrent.futures.ThreadPoolExecutor(max_workers=ctx.jobs)
    futures = {executor.submit(pool.work, r): r for r in todo}
    waiting = set(futures)
    old = signal.signal(signal.SIGTERM, raise_interrupt)
    try:
        while waiting:
            done, waiting = concurrent.futures.wait(waiting, timeout=30,
                                                    return_when=concurrent.futures.FIRST_COMPLETED)
            for f in done:
                if f.result():
                    report_run(ctx, futures[f], progress, [r for r in todo if r.started is None],
                               [r for r in todo if r.status == 'running'], invocation)
            running = [r for r in todo if r.status == 'running']
            if not done and running and not ctx.args.quiet:
                eta = progress.eta([r for r in todo if r.started is None], running)
                print('  ... running %s; %d/%d done, elapsed %s, ETA %s' % (
                    ', '.join(r.label for r in running), progress.done, progress.total,
                    hms(time.time() - progress.start), hms(eta) if eta is not None else '?'), flush=True)
        return False
    except KeyboardInterrupt:
        pool.stop(todo)
        return True
    except BaseException:
        pool.stop(todo)
        raise
    finally:
        executor.shutdown(wait=True, cancel_futures=True)
        signal.signal(signal.SIGTERM, old)


def local_main(ctx):
    args = ctx.args
    todo = unfinished_runs(ctx.runs)
    if todo and not args.dry_run:
        if ctx.runner == 'eqd_run':
            ctx.eqd_run = find_eqd_run(args.eqd_run)
        else:
            check_roslaunch()
    print('campaign %s: %d runs (%d finished before, %d to run) -> %s; runner %s, %d job(s)%s' % (
        ctx.name, len(ctx.runs), len(ctx.runs) - len(todo), len(todo), ctx.output, ctx.runner, ctx.jobs,
        (', eqd_run ' + ctx.eqd_run) if ctx.eqd_run else ''), flush=True)
    if args.dry_run:
        for r in todo:
            print('  would run %s' % r.label)
        return 0
    os.makedirs(ctx.output, exist_ok=True)
    invocation = {'started': time.strftime('%Y-%m-%dT%H:%M:%S'), 'backend': 'local', 'jobs': ctx.jobs,
                  'threads_per_run': ctx.threads, 'runs_done': 0, 'seconds': 0.0, 'host_cpus': os.cpu_count()}
    write_manifest(ctx, invocation)
    progress = Progress(len(todo), ctx.jobs, args.quiet)
    interrupted = run_local(ctx, todo, progress, invocation)
    for r in todo:
        if interrupted and r.status == 'running':
            r.status = 'interrupted'
    invocation['seconds'] = round(time.time() - progress.start, 1)
    write_manifest(ctx, invocation)
    code = closing(ctx, progress.start, interrupted)
    if interrupted:
        print('campaign.py: interrupted; run the same command again to resume', file=sys.stderr)
    return code


# ---------------------------------------------------------------------------------------------
# Slurm backend: one array job per submission, OUTPUT/slurm/<submitted>/


class SlurmError(Exception):
    """A Slurm command that is missing or failed."""


def require_tool(name):
    if not shutil.which(name):
        raise SlurmError('backend slurm: %s is not on PATH (install the Slurm client, e.g. Debian\'s slurm-client, '
                         'or load the cluster\'s Slurm module)' % name)


def slurm_call(cmd, timeout=60):
    require_tool(cmd[0])
    try:
        return subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, universal_newlines=True,
                              timeout=timeout)
    except (OSError, subprocess.TimeoutExpired) as e:
        raise SlurmError('%s: %s' % (' '.join(cmd), e))


def array_indexes(text):
    """The indexes of an array range as squeue prints it: 3, 0-4, 0-9%2, [1,3,5-7] (N/A: none)."""
    out = []
    for part in text.split('%')[0].strip('[]').split(','):
        low, _, high = part.partition('-')
        if low.isdigit() and (not high or high.isdigit()):
            out += range(int(low), int(high or low) + 1)
    return out


def squeue_tasks(job_ids):
    """{(job id, array index): (state, reason)} of the array tasks squeue still lists (not ended)."""
    if not job_ids:
        return {}
    cmd = ['squeue', '--noheader', '--array', '--jobs=' + ','.join(sorted(job_ids)), '--format=%F|%K|%T|%r']
    proc = slurm_call(cmd)
    if proc.returncode != 0:
        if 'Invalid job id' in proc.stderr:   # every one of them ended long enough ago to be forgotten
            return {}
        raise SlurmError('%s failed (exit %d): %s' % (' '.join(cmd), proc.returncode, proc.stderr.strip()))
    tasks = {}
    for line in proc.stdout.splitlines():
        parts = line.strip().split('|')
        if len(parts) == 4:
            for index in array_indexes(parts[1]):
                tasks[(parts[0], index)] = (parts[2], parts[3])
    return tasks


def sacct_note(where):
    """'; Slurm state S, exit code C' of an ended array task from sacct, '' without accounting."""
    name = '%s_%d' % (where[0]['job_id'], where[1])
    try:
        proc = slurm_call(['sacct', '--noheader', '--parsable2', '--jobs=' + name, '--format=State,ExitCode'])
    except SlurmError:
        return ''
    lines = [l for l in proc.stdout.splitlines() if l.strip()]
    if proc.returncode != 0 or not lines or 'disabled' in proc.stdout + proc.stderr:
        return ''
    state, _, code = lines[0].partition('|')
    return '; Slurm state %s, exit code %s' % (state, code)


def task_files(submission_dir, index):
    """(Slurm output, exit file) of array task index."""
    return (os.path.join(submission_dir, 'task_%d.out' % index), os.path.join(submission_dir, 'task_%d.json' % index))


def load_submissions(output):
    """The earlier submissions into this campaign folder, oldest first: {'dir', 'job_id', 'submitted', 'runs'}."""
    root = os.path.join(output, 'slurm')
    found = []
    for name in sorted(os.listdir(root)) if os.path.isdir(root) else []:
        directory = os.path.join(root, name)
        job, spec = read_json(os.path.join(directory, 'job.json')), read_json(os.path.join(directory, 'spec.json'))
        if isinstance(job, dict) and isinstance(spec, dict) and job.get('job_id'):
            found.append({'dir': directory, 'job_id': str(job['job_id']), 'submitted': job.get('submitted', 0),
                          'runs': spec.get('runs', [])})
    return sorted(found, key=lambda s: s['submitted'])


def task_state(run, where, tasks):
    """(status, message, seconds) of a run submitted as array task where = (submission, index): from
    its run folder, else squeue's tasks, else the task's exit file; 'gone' when none of them says."""
    sub, index = where
    out, exit_path = task_files(sub['dir'], index)
    record = read_json(exit_path)
    record = record if isinstance(record, dict) else None
    seconds = record.get('seconds') if record else None
    state = finished_state(run)
    if state:
        return state, ok_message(run) if state == 'ok' else 'budget cannot be met', seconds
    name = '%s_%d' % (sub['job_id'], index)
    if (sub['job_id'], index) in tasks:
        state, reason = tasks[(sub['job_id'], index)]
        detail = ' (%s)' % reason if reason not in ('', 'None') else ''
        return 'queued' if state == 'PENDING' else 'running', 'job %s %s%s' % (name, state, detail), None
    if record and record.get('status') in ('ok', 'undefined'):
        return 'FAILED', ('array task %s ended %s, but its run folder no longer holds a finished run; log %s' %
                          (name, record['status'], run.log)), seconds
    if record:
        return 'FAILED', '%s; Slurm output %s' % (record.get('message') or 'exit %s' % record.get('returncode'), out), seconds
    return 'gone', ('array task %s ended without an exit file (stopped by Slurm: time limit, memory, node failure '
                    'or scancel?); log %s, Slurm output %s' % (name, run.log, out)), None


def classify(ctx, unfinished):
    """Each unfinished run's state from its newest submission. Returns (tracked {run: (submission,
    index)} of the runs queued or running, the others: failed before or never submitted)."""
    latest = {}
    for sub in load_submissions(ctx.output):
        for index, entry in enumerate(sub['runs']):
            latest[entry.get('directory')] = (sub, index)
    wheres = {r: latest.get(r.directory) for r in unfinished}
    tasks = squeue_tasks({w[0]['job_id'] for w in wheres.values() if w})
    tracked, rest = {}, []
    for r, where in wheres.items():
        if where is None:
            r.status, r.message = 'not submitted', ''
        elif where[0]['runs'][where[1]].get('fingerprint') != r.fingerprint:
            name = '%s_%d' % (where[0]['job_id'], where[1])
            if (where[0]['job_id'], where[1]) in tasks:
                raise CampaignError('run %s is queued or running as array task %s with another configuration; '
                                    'wait for it to end or scancel %s, then run again' % (r.label, name, name))
            r.status, r.message = 'not submitted', 'submitted before (%s) with another configuration' % name
        else:
            r.status, r.message, _ = task_state(r, where, tasks)
            if r.status == 'gone':
                r.status, r.message = 'FAILED', r.message + sacct_note(where)
        if r.status == 'running':
            r.started = time.time()
        if r.status in ACTIVE:
            tracked[r] = where
        else:
            rest.append(r)
    return tracked, rest


def new_submission_dir(output):
    stamp = time.strftime('%Y%m%d-%H%M%S')
    for n in range(1, 1000):
        path = os.path.join(output, 'slurm', stamp if n == 1 else '%s_%d' % (stamp, n))
        try:
            os.makedirs(path)
            return path
        except FileExistsError:
            continue
    raise CampaignError('cannot make a new submission folder in %s' % os.path.join(output, 'slurm'))


def sbatch_command(ctx, directory, count):
    """The sbatch command of an array job of count runs, its files in directory."""
    opts = ctx.slurm
    array = '0-%d' % (count - 1) + ('%%%d' % opts['max_running'] if opts.get('max_running') else '')
    cmd = ['sbatch', '--parsable', '--job-name=eqd_' + re.sub(r'[^A-Za-z0-9_.-]', '_', str(ctx.name)),
           '--array=' + array, '--output=' + os.path.join(directory, 'task_%a.out'), '--chdir=' + ctx.output,
           '--cpus-per-task=%d' % ctx.threads]
    for key in ('partition', 'time', 'mem'):
        if opts.get(key) is not None:
            cmd.append('--%s=%s' % (key, opts[key]))
    return cmd + opts['sbatch_args'] + [os.path.join(directory, 'job.sh')]


def job_script(ctx, spec_path):
    return '\n'.join([
        '#!/bin/bash',
        '# Array job of campaign %s, written by scripts/campaign.py on %s (sbatch command: job.json).' % (
            ctx.name, time.strftime('%Y-%m-%d %H:%M:%S')),
        '# Array task i runs run i of spec.json with the same eqd_run command, run folder, run.json and',
        '# run.log as the local backend, and writes task_<i>.json when it ends.',
        'exec %s %s --run-one "$SLURM_ARRAY_TASK_ID" --spec %s' % (
            shlex.quote(sys.executable), shlex.quote(os.path.abspath(__file__)), shlex.quote(spec_path)), ''])


def submit(ctx, todo):
    """Writes a submission (spec.json, job.sh), submits todo as one array job with sbatch and writes
    job.json; returns the submission. sbatch refusing the job is a CampaignError (exit 2)."""
    directory = new_submission_dir(ctx.output)
    entries = [r.to_spec(eqd_run_command(r, ctx.eqd_run, ctx.threads)) for r in todo]
    spec_path = os.path.join(directory, 'spec.json')
    write_json(spec_path, {'campaign': ctx.name, 'campaign_file': os.path.abspath(ctx.args.campaign),
                           'output': ctx.output, 'config_dir': config_dir(None), 'eqd_run': ctx.eqd_run,
                           'threads': ctx.threads, 'runs': entries})
    with open(os.path.join(directory, 'job.sh'), 'w') as f:
        f.write(job_script(ctx, spec_path))
    os.chmod(os.path.join(directory, 'job.sh'), 0o755)
    cmd = sbatch_command(ctx, directory, len(todo))
    try:
        proc = slurm_call(cmd)
    except SlurmError:
        shutil.rmtree(directory, ignore_errors=True)
        raise
    job_id = proc.stdout.strip().split(';')[0]
    if proc.returncode != 0 or not job_id.isdigit():
        shutil.rmtree(directory, ignore_errors=True)
        raise CampaignError('sbatch refused the array job (exit %d): %s\n  command: %s' % (
            proc.returncode, (proc.stderr or proc.stdout).strip(), ' '.join(shlex.quote(c) for c in cmd)))
    write_json(os.path.join(directory, 'job.json'), {
        'job_id': job_id, 'submitted': time.time(), 'submitted_at': time.strftime('%Y-%m-%dT%H:%M:%S'),
        'command': cmd, 'runs': len(entries)})
    sub = {'dir': directory, 'job_id': job_id, 'runs': entries}
    for index, r in enumerate(todo):
        r.status, r.message = 'queued', 'job %s_%d submitted' % (job_id, index)
    return sub


def update_runs(ctx, tracked, progress, invocation, gone_since=None, grace=0.0):
    """Takes every queued or running run's new state and reports the ended ones. A task gone from
    squeue without an exit file is failed once that lasts grace seconds (the exit file may be late on
    a network filesystem). Returns True when a run ended."""
    active = [r for r in tracked if r.status in ACTIVE]
    tasks = squeue_tasks({tracked[r][0]['job_id'] for r in active})
    ended = changed = False
    for r in active:
        status, message, seconds = task_state(r, tracked[r], tasks)
        if status == 'gone':
            if gone_since is not None and time.time() - gone_since.setdefault(r, time.time()) < grace:
                continue
            status, message = 'FAILED', message + sacct_note(tracked[r])
        if status == 'running' and r.started is None:
            r.started = time.time()
        changed = changed or (status, message) != (r.status, r.message)
        r.status, r.message = status, message
        if status not in ACTIVE:
            r.duration = float(seconds if seconds is not None else time.time() - (r.started or time.time()))
            report_run(ctx, r, progress, [q for q in tracked if q.status == 'queued'],
                       [q for q in tracked if q.status == 'running'], invocation)
            ended = True
    if changed and not ended:
        write_manifest(ctx, invocation)
    return ended


def follow(ctx, tracked, progress, invocation):
    """Polls squeue every poll_s seconds until every tracked run's array task ended; a status line
    after a minute without news. SlurmError after 10 failed polls in a row."""
    poll = float(ctx.slurm['poll_s'])
    gone_since, errors, last_news = {}, 0, time.time()
    while any(r.status in ACTIVE for r in tracked):
        time.sleep(poll)
        try:
            news = update_runs(ctx, tracked, progress, invocation, gone_since, grace=max(3 * poll, 5.0))
            errors = 0
        except SlurmError as e:
            errors += 1
            print('campaign.py: %s (%d failed polls in a row)' % (e, errors), file=sys.stderr, flush=True)
            if errors >= 10:
                raise
            continue
        if news:
            last_news = time.time()
        elif time.time() - last_news > 60 and not ctx.args.quiet:
            last_news = time.time()
            queued = sum(r.status == 'queued' for r in tracked)
            running = [r.label for r in tracked if r.status == 'running']
            print('  ... %d queued, %d running%s; %d/%d done, elapsed %s' % (
                queued, len(running), (' (%s)' % ', '.join(running[:4]) + (', ...' if len(running) > 4 else ''))
                if running else '', progress.done, progress.total, hms(time.time() - progress.start)), flush=True)


def collect_hint(ctx):
    """The command that checks this campaign later: this one with --collect instead of --no-wait."""
    argv = [a for a in ctx.argv if a != '--no-wait']
    if '--collect' not in argv:
        argv.append('--collect')
    if '--backend' not in argv and not any(a.startswith('--backend=') for a in argv):
        argv += ['--backend', 'slurm']
    return ' '.join(shlex.quote(a) for a in [sys.executable, os.path.abspath(__file__)] + argv)


def slurm_main(ctx):
    args = ctx.args
    unfinished = unfinished_runs(ctx.runs)
    tracked, rest = classify(ctx, unfinished)
    todo = [] if args.collect else rest
    if todo and not args.dry_run:
        require_tool('sbatch')
        ctx.eqd_run = find_eqd_run(args.eqd_run)
    print('campaign %s: %d runs (%d finished before, %d queued or running, %d to submit%s) -> %s; backend slurm, '
          '%d CPU(s) per run%s' % (ctx.name, len(ctx.runs), len(ctx.runs) - len(unfinished), len(tracked), len(rest),
                                   ', not with --collect' if args.collect and rest else '', ctx.output, ctx.threads,
                                   (', eqd_run ' + ctx.eqd_run) if ctx.eqd_run else ''), flush=True)
    if args.dry_run:
        if todo:
            print('  would submit %d runs as one array job: %s' % (len(todo), ' '.join(
                sbatch_command(ctx, os.path.join(ctx.output, 'slurm', '<submitted>'), len(todo)))))
        for r in todo:
            print('  would run %s' % r.label)
        return 0
    os.makedirs(ctx.output, exist_ok=True)
    invocation = {'started': time.strftime('%Y-%m-%dT%H:%M:%S'), 'backend': 'slurm', 'threads_per_run': ctx.threads,
                  'slurm_job': None, 'runs_submitted': len(todo), 'runs_done': 0, 'seconds': 0.0}
    if todo:
        sub = submit(ctx, todo)
        invocation['slurm_job'] = sub['job_id']
        tracked.update({r: (sub, index) for index, r in enumerate(todo)})
        print('submitted array job %s: %d runs (%s)' % (sub['job_id'], len(todo), sub['dir']), flush=True)
    write_manifest(ctx, invocation)
    progress = Progress(len(tracked), ctx.slurm.get('max_running') or max(1, len(tracked)), args.quiet)
    return slurm_follow(ctx, tracked, progress, invocation)


def slurm_follow(ctx, tracked, progress, invocation):
    """Waits for the tracked runs (unless --no-wait or --collect), then the closing summary."""
    args, interrupted = ctx.args, False
    old = signal.signal(signal.SIGTERM, raise_interrupt)
    try:
        if args.collect:
            update_runs(ctx, tracked, progress, invocation)
        elif not args.no_wait:
            follow(ctx, tracked, progress, invocation)
    except KeyboardInterrupt:
        interrupted = True
    except SlurmError as e:
        print('campaign.py: lost contact with Slurm: %s' % e, file=sys.stderr)
    finally:
        signal.signal(signal.SIGTERM, old)
    invocation['seconds'] = round(time.time() - progress.start, 1)
    write_manifest(ctx, invocation)
    code = closing(ctx, progress.start, interrupted)
    active = [r for r in tracked if r.status in ACTIVE]
    if active:
        jobs = sorted({tracked[r][0]['job_id'] for r in active})
        print('campaign.py: %s%d runs queued or running in job %s; they go on without this command. Check and '
              'record them with\n  %s\ncancel them with: scancel %s' % (
                  'stopped following; ' if interrupted else '', len(active), ', '.join(jobs), collect_hint(ctx),
                  ' '.join(jobs)), file=sys.stderr if interrupted else sys.stdout, flush=True)
    elif args.collect and any(r.status in ('FAILED', 'not submitted') for r in ctx.runs):
        print('campaign.py: run the command without --collect to submit the failed and missing runs', flush=True)
    return code


# ---------------------------------------------------------------------------------------------
# campaign.py --run-one INDEX --spec SPEC: one Slurm array task


def execute_spec_entry(run, spec, entry):
    """Runs one spec.json entry the way the local backend runs it (unless it is finished already);
    the run's status and message say how it ended. Returns the runner's exit code or None."""
    if finished_state(run):
        run.status, run.message = finished_state(run), 'finished before'
        return None
    eqd_run = spec['eqd_run']
    if not (os.path.isfile(eqd_run) and os.access(eqd_run, os.X_OK)):
        run.status = 'FAILED'
        run.message = 'eqd_run %s is not on node %s (build on a filesystem every node shares)' % (
            eqd_run, socket.gethostname())
        return None
    old = signal.signal(signal.SIGTERM, raise_interrupt)
    try:
        start(run, 'eqd_run', eqd_run, spec['threads'], {}, 0, spec['output'], command=entry['command'])
        returncode = wait_run(run)
    except KeyboardInterrupt:
        stop_run(run)
        if run.log_file:
            run.log_file.close()
        run.status = 'FAILED'
        run.message = 'stopped by SIGTERM or SIGINT (Slurm time limit, memory limit, scancel or node shutdown); log %s' % run.log
        return None
    finally:
        signal.signal(signal.SIGTERM, old)
    finish(run, returncode)
    return returncode


def run_one_main(argv):
    """An array task: runs run INDEX of the submission's spec.json and writes its exit file.
    Exit 0 finished or undefined, 1 failed, 2 bad call."""
    parser = argparse.ArgumentParser(prog='campaign.py --run-one', description=run_one_main.__doc__)
    parser.add_argument('--run-one', dest='index', type=int, required=True, metavar='INDEX')
    parser.add_argument('--spec', required=True, help='spec.json of a submission (OUTPUT/slurm/<submitted>/)')
    args = parser.parse_args(argv)
    spec = read_json(args.spec)
    if not isinstance(spec, dict) or not 0 <= args.index < len(spec.get('runs') or []):
        print('campaign.py --run-one: %s is no submission spec with a run %d' % (args.spec, args.index), file=sys.stderr)
        return 2
    entry = spec['runs'][args.index]
    run = Run.from_spec(entry)
    exit_path = task_files(os.path.dirname(os.path.abspath(args.spec)), args.index)[1]
    if os.path.exists(exit_path):
        os.remove(exit_path)   # of an earlier attempt (a requeued task)
    os.environ['EXTRACT_QD_CONFIG_DIR'] = spec['config_dir']
    job = '%s_%s' % (os.environ.get('SLURM_ARRAY_JOB_ID', '?'), os.environ.get('SLURM_ARRAY_TASK_ID', args.index))
    print('campaign.py --run-one %d: %s on %s (job %s)' % (args.index, run.label, socket.gethostname(), job), flush=True)
    started = time.time()
    returncode = execute_spec_entry(run, spec, entry)
    write_json(exit_path, {'index': args.index, 'label': run.label, 'directory': run.directory,
                           'fingerprint': run.fingerprint, 'status': run.status, 'message': run.message,
                           'returncode': returncode, 'seconds': round(time.time() - started, 3),
                           'host': socket.gethostname(), 'job': job, 'ended': time.strftime('%Y-%m-%dT%H:%M:%S')})
    print('campaign.py --run-one %d: %s %s' % (args.index, run.status, run.message), flush=True)
    return 0 if run.status in ('ok', 'undefined') else 1


# ---------------------------------------------------------------------------------------------


def parse_args(argv):
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter,
                                     epilog='See README.md, section "Campaigns" (and "Campaigns on a Slurm cluster").')
    parser.add_argument('campaign', help='campaign YAML (config/campaigns/*.yaml)')
    parser.add_argument('--output', help='campaign output folder (default: the campaign\'s output key, '
                                         'else output/campaigns/NAME)')
    parser.add_argument('--jobs', type=int, help='local backend: runs in parallel (default: the campaign\'s jobs, else 1)')
    parser.add_argument('--threads', type=int, help='eqd_run --threads per run, with slurm also its --cpus-per-task '
                                                    '(default: the campaign\'s threads, else 1)')
    parser.add_argument('--runner', choices=RUNNERS, help='override the campaign\'s runner')
    parser.add_argument('--tasks', help='comma-separated subset of the campaign\'s tasks')
    parser.add_argument('--presets', help='comma-separated subset of the campaign\'s presets')
    parser.add_argument('--seeds', type=lambda s: [int(x) for x in s.split(',') if x], help='comma-separated subset of seeds')
    parser.add_argument('--set', action='append', default=[], metavar='KEY=VALUE',
                        help='extra eqd_run --set override for every run (after the campaign\'s)')
    parser.add_argument('--skip-unavailable', action='store_true',
                        help='run the tasks this checkout has and record the others as not run')
    parser.add_argument('--eqd-run', help='path of eqd_run (default: found in the catkin workspace)')
    parser.add_argument('--config-dir', help='config folder (default: $EXTRACT_QD_CONFIG_DIR, else the repository\'s config/)')
    parser.add_argument('--dry-run', action='store_true', help='print what would run and exit')
    parser.add_argument('--quiet', action='store_true', help='only print failures and the closing summary')
    parser.add_argument('--backend', choices=BACKENDS,
                        help='local: this machine, --jobs at a time; slurm: one array job (default: the campaign\'s backend, '
                             'else local)')
    slurm = parser.add_argument_group('slurm backend (override the campaign\'s slurm map)')
    slurm.add_argument('--partition', metavar='NAME', help='sbatch --partition')
    slurm.add_argument('--time', metavar='LIMIT', help='time limit per run (sbatch --time: minutes, HH:MM:SS, D-HH:MM:SS)')
    slurm.add_argument('--mem', metavar='SIZE', help='memory per run (sbatch --mem: MB, or 500M, 4G)')
    slurm.add_argument('--max-running', type=int, metavar='N', help='at most N array tasks at once (sbatch --array=0-K%%N)')
    slurm.add_argument('--sbatch-arg', action='append', metavar='ARG',
                       help='extra sbatch argument, repeatable (e.g. --sbatch-arg=--account=abc)')
    slurm.add_argument('--poll', type=float, metavar='SECONDS', help='seconds between two squeue polls (default 10)')
    slurm.add_argument('--no-wait', action='store_true', help='submit and return (exit 3 while runs are queued)')
    slurm.add_argument('--collect', action='store_true',
                       help='submit nothing: report the runs\' states and record them in campaign.json')
    return parser.parse_args(argv)


def main(argv=None):
    argv = list(sys.argv[1:] if argv is None else argv)
    if '--run-one' in argv:
        return run_one_main(argv)
    args = parse_args(argv)
    if args.config_dir:
        os.environ['EXTRACT_QD_CONFIG_DIR'] = os.path.abspath(args.config_dir)
    try:
        ctx = setup(args, argv)
        for task, reason in ctx.unavailable.items():
            print('campaign.py: NOT RUN task %s: %s' % (task, reason), flush=True)
        return slurm_main(ctx) if ctx.backend == 'slurm' else local_main(ctx)
    except (CampaignError, SlurmError) as e:
        print('campaign.py: %s' % e, file=sys.stderr)
        return 2


if __name__ == '__main__':
    sys.exit(main())
