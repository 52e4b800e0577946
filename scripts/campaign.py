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

An `as` run on a task whose container is too large for the sampling size (eqd_run exits 2 with
"budget cannot be met") is recorded as undefined (undefined.json), like the paper's blank entries;
it is not a failure. Any other failing run is reported with its log path, the campaign goes on, and
the exit code is 1 at the end. A campaign naming an unknown preset or task is refused before any
run (exit 2) with the known names; --skip-unavailable runs the available tasks and records the
others as not run.

Exit codes: 0 every selected run finished or is undefined, 1 some run failed, 2 bad campaign or
arguments.
"""
import argparse
import copy
import hashlib
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time

try:
    import yaml
except ImportError:  # pragma: no cover - depends on the interpreter
    sys.exit('campaign.py: needs PyYAML (Debian: python3-yaml); run it with /usr/bin/python3')

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
BUDGET_MESSAGE = 'budget cannot be met'
CAMPAIGN_KEYS = {'name', 'description', 'runner', 'output', 'presets', 'tasks', 'seeds', 'set', 'threads',
                 'jobs', 'roslaunch', 'notes'}
TASK_KEYS = {'seeds', 'set', 'config', 'presets', 'notes'}
ROSLAUNCH_KEYS = {'workers', 'worker_threads', 'base_port', 'own_master', 'timeout_s'}
RUNNERS = ('eqd_run', 'roslaunch')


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
    def __init__(self, task, preset, seed, directory, overlay, overrides, merged, fp):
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

    @property
    def label(self):
        return '%s/%s/seed_%d' % (self.task, self.preset, self.seed)

    @property
    def log(self):
        return os.path.join(self.directory, 'run.log')

    def expected(self):
        return {
            'task': get_dotted(self.merged, 'task.name', self.task),
            'seed': self.seed,
            'generations': get_dotted(self.merged, 'run.generations'),
            'sampling_size': get_dotted(self.merged, 'algorithm.sampling_size'),
        }


def load_campaign(path, args):
    """Parses and validates the campaign; returns (campaign dict, plan dict, runs, unavailable)."""
    try:
        campaign = load_yaml(path)
    except (OSError, yaml.YAMLError) as e:
        raise CampaignError('cannot read campaign %s: %s' % (path, e))
    if not isinstance(campaign, dict):
        raise CampaignError('%s: a campaign is a YAML map' % path)
    unknown = sorted(set(campaign) - CAMPAIGN_KEYS)
    if unknown:
        raise CampaignError('%s: unknown keys %s (known: %s)' % (path, ', '.join(unknown), ', '.join(sorted(CAMPAIGN_KEYS))))
    cdir = config_dir(args.config_dir)
    presets_known = known_names(os.path.join(cdir, 'algorithms'))
    tasks_known = known_names(os.path.join(cdir, 'tasks'))

    presets = campaign.get('presets')
    if not isinstance(presets, list) or not presets or not all(isinstance(p, str) for p in presets):
        raise CampaignError('%s: presets must be a non-empty list of preset names' % path)
    tasks = campaign.get('tasks')
    if isinstance(tasks, list):
        tasks = {t: {} for t in tasks}
    if not isinstance(tasks, dict) or not tasks:
        raise CampaignError('%s: tasks must be a non-empty list or map of task names' % path)
    default_seeds = seed_list(campaign.get('seeds', 10), '%s: seeds' % path)
    global_set = set_mapping(campaign.get('set'), '%s: set' % path) + parse_set_list(args.set, '--set')

    bad_presets = [p for p in presets if p not in presets_known]
    for task, spec in tasks.items():
        for p in (spec or {}).get('presets', []) or [] if isinstance(spec, dict) else []:
            if p not in presets_known and p not in bad_presets:
                bad_presets.append(p)
    if bad_presets:
        raise CampaignError('unknown preset(s) %s; known presets (%s/algorithms): %s' %
                            (', '.join(bad_presets), cdir, ', '.join(presets_known)))

    selected_tasks = None
    if args.tasks:
        selected_tasks = [t.strip() for t in args.tasks.split(',') if t.strip()]
        not_in = [t for t in selected_tasks if t not in tasks]
        if not_in:
            raise CampaignError('--tasks: %s not in the campaign (its tasks: %s)' % (', '.join(not_in), ', '.join(tasks)))
    selected_presets = None
    if args.presets:
        selected_presets = [p.strip() for p in args.presets.split(',') if p.strip()]
        not_in = [p for p in selected_presets if p not in presets]
        if not_in:
            raise CampaignError('--presets: %s not in the campaign (its presets: %s)' % (', '.join(not_in), ', '.join(presets)))

    run_defaults_path = os.path.join(cdir, 'run_defaults.yaml')
    run_defaults = load_yaml(run_defaults_path) if os.path.exists(run_defaults_path) else {}
    output = os.path.abspath(args.output or resolve_path(campaign.get('output') or os.path.join('output', 'campaigns', campaign.get('name', 'campaign'))))

    plan = {}
    runs = []
    unavailable = {}
    for task, spec in tasks.items():
        spec = spec or {}
        if not isinstance(spec, dict):
            raise CampaignError('%s: tasks.%s must be a map' % (path, task))
        unknown = sorted(set(spec) - TASK_KEYS)
        if unknown:
            raise CampaignError('%s: tasks.%s: unknown keys %s (known: %s)' % (path, task, ', '.join(unknown), ', '.join(sorted(TASK_KEYS))))
        seeds = seed_list(spec['seeds'], '%s: tasks.%s.seeds' % (path, task)) if 'seeds' in spec else default_seeds
        task_presets = spec.get('presets') or presets
        overlay = resolve_path(spec['config']) if spec.get('config') else None
        reasons = []
        if task not in tasks_known:
            reasons.append('no task config %s/tasks/%s.yaml on this checkout (known tasks: %s)' % (
                shown_path(cdir), task, ', '.join(tasks_known)))
        if overlay and not os.path.exists(overlay):
            reasons.append('overlay %s does not exist' % os.path.relpath(overlay, REPO))
        selected = selected_tasks is None or task in selected_tasks
        plan[task] = {'presets': list(task_presets), 'seeds': seeds,
                      'config': os.path.relpath(overlay, REPO) if overlay else None,
                      'set': dict(set_mapping(spec.get('set'), '%s: tasks.%s.set' % (path, task))),
                      'selected': selected, 'available': not reasons, 'reason': '; '.join(reasons),
                      'notes': spec.get('notes', '')}
        if not selected:
            continue
        if reasons:
            unavailable[task] = '; '.join(reasons)
            continue
        task_set = global_set + set_mapping(spec.get('set'), '%s: tasks.%s.set' % (path, task))
        overlay_tree = load_yaml(overlay) if overlay else {}
        preset_tree_cache = {}
        task_tree = load_yaml(os.path.join(cdir, 'tasks', task + '.yaml'))
        for preset in task_presets:
            if selected_presets is not None and preset not in selected_presets:
                continue
            if preset not in preset_tree_cache:
                preset_tree_cache[preset] = load_yaml(os.path.join(cdir, 'algorithms', preset + '.yaml'))
            for seed in seeds:
                if args.seeds and seed not in args.seeds:
                    continue
                merged = {}
                deep_merge(merged, run_defaults)
                deep_merge(merged, preset_tree_cache[preset])
                deep_merge(merged, task_tree)
                deep_merge(merged, overlay_tree)
                for key, value in task_set:
                    set_dotted(merged, key, value)
                set_dotted(merged, 'run.seed', seed)
                fp = fingerprint({'preset': preset_tree_cache[preset], 'task': task_tree, 'run_defaults': run_defaults,
                                  'overlay': overlay_tree, 'set': task_set, 'seed': seed,
                                  'preset_name': preset, 'task_name': task})
                directory = os.path.join(output, task, preset, 'seed_%d' % seed)
                runs.append(Run(task, preset, seed, directory, overlay, task_set, merged, fp))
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
            left += max(0.0, e - (now - r.started))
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


def write_manifest(path, campaign_path, campaign, plan, runs, unavailable, runner, output, invocation):
    previous = read_json(path) or {}
    history = [h for h in previous.get('invocations', [])
               if h.get('started') != invocation['started'] and h.get('runs_done')]
    history.append(invocation)
    data = {
        'invocations': history,
        'campaign': campaign.get('name', os.path.splitext(os.path.basename(campaign_path))[0]),
        'campaign_file': os.path.abspath(campaign_path),
        'description': campaign.get('description', ''),
        'runner': runner,
        'updated': time.strftime('%Y-%m-%dT%H:%M:%S'),
        'output': output,
        'set': dict(set_mapping(campaign.get('set'), 'set')),
        'tasks': plan,
        'unavailable': unavailable,
        'runs': [{'task': r.task, 'preset': r.preset, 'seed': r.seed,
                  'folder': os.path.relpath(r.directory, output), 'status': r.status,
                  'message': r.message, 'seconds': r.duration} for r in runs],
    }
    tmp = path + '.tmp'
    with open(tmp, 'w') as f:
        json.dump(data, f, indent=1)
    os.replace(tmp, path)


def start(run, runner, eqd_run, threads, ros_options, slot, output):
    clear_folder(run, output)
    os.makedirs(run.directory)
    if runner == 'eqd_run':
        cmd = eqd_run_command(run, eqd_run, threads)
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
    run.process = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=env, cwd=run.directory,
                                   start_new_session=True)
    run.log_file = log
    run.started = time.time()
    run.slot = slot


def tail(path, lines=6):
    try:
        with open(path, errors='replace') as f:
            return ''.join(f.readlines()[-lines:])
    except OSError:
        return ''


def finish(run, returncode):
    run.duration = time.time() - run.started
    run.log_file.close()
    text = tail(run.log, 400)
    state = finished_state(run)
    if state == 'ok' and returncode == 0:
        summary = read_json(os.path.join(run.directory, 'summary.json'))
        run.status = 'ok'
        run.message = 'corrected QD %.2f, samples %.1f' % (summary['corrected_qd_score'], summary.get('average_samples') or 0)
        return
    if BUDGET_MESSAGE in text:
        reason = next((re.sub(r'\x1b\[[0-9;]*m', '', l).strip() for l in text.splitlines() if BUDGET_MESSAGE in l),
                      BUDGET_MESSAGE)
        with open(os.path.join(run.directory, 'undefined.json'), 'w') as f:
            json.dump({'fingerprint': run.fingerprint, 'reason': reason}, f, indent=1)
        run.status = 'undefined'
        run.message = 'budget cannot be met'
        return
    run.status = 'FAILED'
    run.message = 'exit %s; log %s' % (returncode, run.log)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter,
                                     epilog='See README.md, section "Campaigns".')
    parser.add_argument('campaign', help='campaign YAML (config/campaigns/*.yaml)')
    parser.add_argument('--output', help='campaign output folder (default: the campaign\'s output key, '
                                         'else output/campaigns/NAME)')
    parser.add_argument('--jobs', type=int, help='runs in parallel (default: the campaign\'s jobs, else 1)')
    parser.add_argument('--threads', type=int, help='eqd_run --threads per run (default: the campaign\'s threads, else 1)')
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
    args = parser.parse_args(argv)
    if args.config_dir:
        os.environ['EXTRACT_QD_CONFIG_DIR'] = os.path.abspath(args.config_dir)

    try:
        campaign, plan, runs, unavailable, output = load_campaign(args.campaign, args)
        runner = args.runner or campaign.get('runner', 'eqd_run')
        if runner not in RUNNERS:
            raise CampaignError('runner must be one of %s, not %s' % (', '.join(RUNNERS), runner))
        jobs = args.jobs or int(campaign.get('jobs', 1))
        threads = args.threads if args.threads is not None else int(campaign.get('threads', 1))
        if jobs < 1 or threads < 0:
            raise CampaignError('--jobs must be >= 1 and --threads >= 0')
        ros_options = campaign.get('roslaunch') or {}
        unknown = sorted(set(ros_options) - ROSLAUNCH_KEYS)
        if unknown:
            raise CampaignError('roslaunch: unknown keys %s (known: %s)' % (', '.join(unknown), ', '.join(sorted(ROSLAUNCH_KEYS))))
    except CampaignError as e:
        print('campaign.py: %s' % e, file=sys.stderr)
        return 2

    for task, reason in unavailable.items():
        print('campaign.py: NOT RUN task %s: %s' % (task, reason), flush=True)
    todo = []
    for r in runs:
        state = finished_state(r)
        if state:
            r.status = state
            r.message = 'finished before'
        else:
            todo.append(r)
    eqd_run = None
    if todo and not args.dry_run:
        try:
            if runner == 'eqd_run':
                eqd_run = find_eqd_run(args.eqd_run)
            else:
                check_roslaunch()
        except CampaignError as e:
            print('campaign.py: %s' % e, file=sys.stderr)
            return 2
    print('campaign %s: %d runs (%d finished before, %d to run) -> %s; runner %s, %d job(s)%s' % (
        campaign.get('name', args.campaign), len(runs), len(runs) - len(todo), len(todo), output, runner, jobs,
        (', eqd_run ' + eqd_run) if eqd_run else ''), flush=True)
    if args.dry_run:
        for r in todo:
            print('  would run %s' % r.label)
        return 0
    os.makedirs(output, exist_ok=True)
    manifest = os.path.join(output, 'campaign.json')
    invocation = {'started': time.strftime('%Y-%m-%dT%H:%M:%S'), 'jobs': jobs, 'threads_per_run': threads,
                  'runs_done': 0, 'seconds': 0.0, 'host_cpus': os.cpu_count()}
    write_manifest(manifest, args.campaign, campaign, plan, runs, unavailable, runner, output, invocation)

    progress = Progress(len(todo), jobs, args.quiet)
    pending = list(todo)
    running = []
    free_slots = list(range(jobs))
    interrupted = False
    last_status = time.time()
    timeout = float(ros_options.get('timeout_s', 0)) if runner == 'roslaunch' else 0.0

    def stop_all(sig=None, frame=None):
        raise KeyboardInterrupt

    old = signal.signal(signal.SIGTERM, stop_all)
    try:
        while pending or running:
            while pending and free_slots:
                r = pending.pop(0)
                start(r, runner, eqd_run, threads, ros_options, free_slots.pop(0), output)
                running.append(r)
            time.sleep(0.05)
            for r in list(running):
                rc = r.process.poll()
                if rc is None and timeout > 0 and time.time() - r.started > timeout:
                    os.killpg(r.process.pid, signal.SIGTERM)
                    rc = r.process.wait()
                    with open(r.log, 'a') as f:
                        f.write('\ncampaign.py: killed after timeout_s = %.0f s\n' % timeout)
                if rc is None:
                    continue
                running.remove(r)
                free_slots.append(r.slot)
                finish(r, rc)
                progress.record(r)
                last_status = time.time()
                invocation['runs_done'] = progress.done
                invocation['seconds'] = round(time.time() - progress.start, 1)
                if r.status == 'FAILED':
                    print('campaign.py: run %s FAILED (exit %s); log: %s\n%s' % (
                        r.label, rc, r.log, ''.join('    ' + l + '\n' for l in tail(r.log, 5).splitlines())),
                        file=sys.stderr, flush=True)
                if not args.quiet or r.status == 'FAILED':
                    progress.line(r, pending, running)
                write_manifest(manifest, args.campaign, campaign, plan, runs, unavailable, runner, output, invocation)
            if running and time.time() - last_status > 30 and not args.quiet:
                last_status = time.time()
                eta = progress.eta(pending, running)
                print('  ... running %s; %d/%d done, elapsed %s, ETA %s' % (
                    ', '.join(r.label for r in running), progress.done, progress.total,
                    hms(time.time() - progress.start), hms(eta) if eta is not None else '?'), flush=True)
    except KeyboardInterrupt:
        interrupted = True
        for r in running:
            try:
                os.killpg(r.process.pid, signal.SIGTERM)
            except OSError:
                pass
        for r in running:
            try:
                r.process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                os.killpg(r.process.pid, signal.SIGKILL)
            r.status = 'interrupted'
            r.log_file.close()
    finally:
        signal.signal(signal.SIGTERM, old)
    invocation['seconds'] = round(time.time() - progress.start, 1)
    write_manifest(manifest, args.campaign, campaign, plan, runs, unavailable, runner, output, invocation)

    counts = {}
    for r in runs:
        counts[r.status] = counts.get(r.status, 0) + 1
    print('campaign %s: %s in %s; manifest %s' % (
        campaign.get('name', args.campaign), ', '.join('%d %s' % (n, s) for s, n in sorted(counts.items())),
        hms(time.time() - progress.start), manifest), flush=True)
    failed = [r for r in runs if r.status == 'FAILED']
    for r in failed:
        print('  FAILED %s: %s' % (r.label, r.message), file=sys.stderr)
    for task, reason in unavailable.items():
        print('  NOT RUN task %s: %s' % (task, reason))
    if interrupted:
        print('campaign.py: interrupted; run the same command again to resume', file=sys.stderr)
        return 130
    return 1 if failed else 0


if __name__ == '__main__':
    sys.exit(main())
