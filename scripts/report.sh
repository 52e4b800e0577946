#!/usr/bin/env bash
# Regenerates a campaign's report (figures, p-values, README.md with the paper's claims checked):
#   bash scripts/report.sh CAMPAIGN_OUTPUT [REPORT_DIR] [analyse.py options, e.g. --reference epga]
# REPORT_DIR defaults to docs/report/ (docs/report_beyond_eme/ with --candidates). The committed docs/report/ comes from
#   /usr/bin/python3 scripts/campaign.py config/campaigns/paper_main.yaml --skip-unavailable --jobs 2
#   bash scripts/report.sh output/campaigns/paper_main
# The beyond-EME report (candidates against EME on the tuning seeds and on untuned confirmation seeds):
#   bash scripts/report.sh output/campaigns/beyond_eme docs/report_beyond_eme \
#     --candidates eme_gated,eme_gated_uncertainty --confirmation output/campaigns/beyond_eme_confirm
# Exit code of analyse.py: 0 clean, 1 some run folder bad or missing (the report is still written).
set -euo pipefail
here="$(dirname "${BASH_SOURCE[0]}")"
source "$here/env.sh"
if [ $# -lt 1 ]; then
  echo "usage: bash scripts/report.sh CAMPAIGN_OUTPUT [REPORT_DIR] [analyse.py options]" >&2
  exit 2
fi
campaign="$1"
shift
if [ $# -ge 1 ] && [[ "$1" != -* ]]; then
  report="$1"
  shift
elif [[ " $* " == *" --candidates"* ]]; then
  report="$repo/docs/report_beyond_eme"
else
  report="$repo/docs/report"
fi
exec /usr/bin/python3 "$repo/scripts/analyse.py" "$campaign" --report "$report" "$@"
