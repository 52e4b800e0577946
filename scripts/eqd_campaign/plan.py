"""The campaign file into a plan: its tasks, presets and seeds checked, one Run per (task, preset, seed)
with its merged configuration and fingerprint."""
import os

from .config import (CAMPAIGN_KEYS, CampaignError, config_dir, deep_merge, fingerprint, get_dotted, known_names,
                     load_yaml, parse_set_list, REPO, resolve_path, seed_list, set_dotted, set_mapping, shown_path,
                     TASK_KEYS, yaml)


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
    for key in ('description', 'task_definitions'):
        if key in campaign and not isinstance(campaign[key], str):
            raise CampaignError('%s: %s must be text' % (path, key))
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
