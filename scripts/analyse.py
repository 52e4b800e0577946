#!/usr/bin/env python3
"""Figures, statistics and a Markdown report from a campaign's output folder.

    /usr/bin/python3 scripts/analyse.py CAMPAIGN_OUTPUT [--report DIR] [--reference METHOD]
    /usr/bin/python3 scripts/analyse.py TUNING_OUTPUT --candidates A,B [--confirmation CONFIRMATION_OUTPUT]
                                        [--report DIR] [--reference METHOD]
    /usr/bin/python3 scripts/analyse.py --heatmap RUN_FOLDER [--out archive.png]

Use Debian's /usr/bin/python3 with python3-numpy, python3-scipy, python3-matplotlib, python3-pandas,
python3-tabulate and python3-yaml (scripts/install_deps.sh installs them). Plots use matplotlib's
Agg backend (no display needed).

From CAMPAIGN_OUTPUT (the folder campaign.py wrote: <task>/<preset>/seed_<n>/ and campaign.json)
it writes into DIR (default CAMPAIGN_OUTPUT/report):

  convergence_<task>.png   median and quartiles over seeds, per generation, of the illusory
                           QD-score and of the average samples, one line per method
  boxplots.png             final corrected QD-score and average samples per task and method
  archives_<task>.png      the corrected archive of one run per method (the seed with the median
                           corrected QD-score), cells coloured by corrected fitness
  pvalues.csv, pvalues.md  the reference method (EME) against every other method per task:
                           two-sided Wilcoxon rank-sum (Mann-Whitney U) test on the final corrected
                           QD-score and average samples, Holm-Bonferroni corrected within each task
                           and metric, with the smallest p-value the seeds could give
  results.csv              one row per run found
  README.md                the report: run status, medians, p-values, figures, and the paper's
                           claims checked against these results

Two average-samples metrics are read from summary.json: `average_samples` (the paper's metric:
mean over the top-layer elites of the samples stored in each elite's buffer, which is capped) and
`average_samples_received` (every sample the elites ever received, uncapped). Run folders written
before the second existed load with it missing.

Verdicts on the paper's claims: a comparison supports or contradicts a claim only when it is
significant (Holm-corrected p below 0.05, or below the paper's own threshold where the paper gives
one) in the claimed or the opposite direction. Anything else is inconclusive: either the seeds
cannot reach significance at all (the smallest two-sided rank-sum p with n1 and n2 seeds is
2 / C(n1 + n2, n1), multiplied by Holm's correction), or no significant difference was found, which
is not evidence that there is none.

Beyond-EME mode (--candidates A,B, e.g. eme_gated,eme_gated_uncertainty): CAMPAIGN_OUTPUT is then
the tuning campaign (the seeds the candidates were tuned on) and --confirmation the same comparison
on seeds no tuning used. One report (docs/report_beyond_eme/ via scripts/report.sh) holds both:
budgets and runs, medians and quartiles, each candidate against the reference (--reference, default
EME) per task and metric with the family = the candidates against the reference on that task and
metric, Holm-corrected (pvalues_candidates[_confirmation].csv), the reference against every method
(pvalues[_confirmation].csv), results[_confirmation].csv and the figures above for each campaign
(the confirmation's end in _confirmation). Its claims section gives, per candidate and task,
"significantly better than EME", "significantly worse" or "no significant difference" on the final
corrected QD-score with p, seeds and the smallest attainable p, then the claim "better than EME on
at least two tasks and not worse on any" on the tuning seeds and on the confirmation seeds:
disagrees when significantly worse on some task; agrees when significantly better on two or more and
every other task tested could have shown a significant difference (smallest attainable Holm p <
0.05) and did not; otherwise inconclusive. The result holds only when the confirmation agrees (after
the tuning seeds did) and shares no seed with the tuning campaign; the report says so, per candidate.

Every planned run (from campaign.json, or --campaign YAML, else the folders found) is checked: a
missing folder, a missing or corrupt summary.json, a missing or empty metrics.csv, a missing
corrected_archive.csv, a summary of another task or seed, or fewer seeds than planned are listed
by name on stderr and in the report. Runs recorded as undefined (an impossible budget, e.g. AS on
1024 cells at S = 1024) are shown as "undefined". Tasks the campaign could not run on this checkout
are listed as not run.

Exit codes: 0 every planned run of every run task is usable; 1 some run folder is bad or missing
(the report is still written); 2 bad arguments or no campaign folder.
"""
import argparse
import os
import sys

# The analysis is the package eqd_analysis/ next to this file (sys.path[0] when this file runs as a script):
#   common.py         labels, constants, formatting; numpy, pandas, matplotlib, scipy imported once
#   loading.py        run folders into pandas: the plan, the runs, the Campaign
#   stats.py          exact rank-sum test, Holm families, smallest attainable p, the verdict rule
#   claims.py         the paper's claims checked on a campaign
#   tables.py         Markdown and CSV tables
#   plots.py          figures
#   report.py         the campaign report (README.md)
#   beyond.py         beyond EME: candidates against the reference, the claim and the result
#   beyond_report.py  the beyond-EME report
# Every name is re-exported here: `import analyse` gives analyse.min_p, analyse.Campaign, analyse.pd, ...
from eqd_analysis.common import *          # noqa: F401,F403
from eqd_analysis.loading import *         # noqa: F401,F403
from eqd_analysis.stats import *           # noqa: F401,F403
from eqd_analysis.stats import _rank_total  # noqa: F401
from eqd_analysis.claims import *          # noqa: F401,F403
from eqd_analysis.tables import *          # noqa: F401,F403
from eqd_analysis.plots import *           # noqa: F401,F403
from eqd_analysis.report import *          # noqa: F401,F403
from eqd_analysis.beyond import *          # noqa: F401,F403
from eqd_analysis.beyond_report import *   # noqa: F401,F403
from eqd_analysis.beyond_report import analyse_beyond
from eqd_analysis.common import ordered
from eqd_analysis.plots import plot_heatmap
from eqd_analysis.report import analyse


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter,
                                     epilog=__doc__.split('\n\n', 2)[2])
    parser.add_argument('output', nargs='?', help='campaign output folder')
    parser.add_argument('--report', help='report folder (default OUTPUT/report)')
    parser.add_argument('--campaign', help='plan from this campaign YAML instead of OUTPUT/campaign.json')
    parser.add_argument('--reference', default='eme', help='method the others are tested against (default eme)')
    parser.add_argument('--candidates', help='beyond-EME report: comma-separated presets tested against the '
                        'reference (e.g. eme_gated,eme_gated_uncertainty); OUTPUT is then the tuning campaign')
    parser.add_argument('--confirmation', metavar='CONFIRMATION_OUTPUT', help='with --candidates: the campaign '
                        'on untuned seeds that must confirm the tuning campaign\'s result')
    parser.add_argument('--heatmap', metavar='RUN_FOLDER', help='only draw this run\'s corrected archive')
    parser.add_argument('--out', help='PNG for --heatmap (default RUN_FOLDER/corrected_archive.png)')
    args = parser.parse_args(argv)
    if args.heatmap:
        path = args.out or os.path.join(args.heatmap, 'corrected_archive.png')
        try:
            plot_heatmap(args.heatmap, path)
        except (OSError, ValueError, KeyError) as e:
            print('analyse.py: cannot draw %s: %s' % (args.heatmap, e), file=sys.stderr)
            return 1
        print('analyse.py: wrote %s' % path)
        return 0
    if not args.output or not os.path.isdir(args.output):
        print('analyse.py: %s is not a campaign output folder' % args.output, file=sys.stderr)
        return 2
    report = os.path.abspath(args.report or os.path.join(args.output, 'report'))
    if args.confirmation and not args.candidates:
        print('analyse.py: --confirmation needs --candidates', file=sys.stderr)
        return 2
    if args.candidates:
        candidates = ordered(m for m in args.candidates.split(',') if m)
        if not candidates or args.reference in candidates:
            print('analyse.py: --candidates needs presets other than the reference %s' % args.reference,
                  file=sys.stderr)
            return 2
        if args.confirmation and not os.path.isdir(args.confirmation):
            print('analyse.py: %s is not a campaign output folder' % args.confirmation, file=sys.stderr)
            return 2
        return analyse_beyond(os.path.abspath(args.output), args.confirmation and os.path.abspath(args.confirmation),
                              candidates, report, args.campaign, args.reference)
    return analyse(os.path.abspath(args.output), report, args.campaign, args.reference)


if __name__ == '__main__':
    sys.exit(main())
