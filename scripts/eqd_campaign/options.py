"""One invocation's options: the Context (arguments, campaign, runs) and every option checked,
the slurm map included."""
import os
import re

from .config import BACKENDS, CampaignError, ROSLAUNCH_KEYS, RUNNERS, SLURM_KEYS, SLURM_MEM, SLURM_OPTIONS, SLURM_TIME
from .plan import load_campaign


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
