#!/usr/bin/env bash
# The reference replication's run logs: kept for the commands written before
# `reachbench reference` (see docs/reference.md), which does the work.
#
#   tools/reference-logs.sh new DIR            = reachbench reference new DIR
#   tools/reference-logs.sh restore DIR        = reachbench reference pull DIR
#   tools/reference-logs.sh save DIR MESSAGE   = reachbench reference save DIR MESSAGE
#
# REACHBENCH overrides the command (default: the repository's .venv/bin/reachbench if there
# is one, else reachbench on PATH).
set -euo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
if [ -n "${REACHBENCH:-}" ]; then
  read -r -a reachbench <<< "$REACHBENCH"
elif [ -x "$root/.venv/bin/reachbench" ]; then
  reachbench=("$root/.venv/bin/reachbench")
else
  reachbench=(reachbench)
fi

usage() {
  echo "usage: $0 new DIR | restore DIR | save DIR MESSAGE" >&2
  exit 2
}

[ $# -ge 2 ] || usage
case "$1" in
  new) [ $# -eq 2 ] || usage; exec "${reachbench[@]}" reference new "$2" ;;
  restore) [ $# -eq 2 ] || usage; exec "${reachbench[@]}" reference pull "$2" ;;
  save) [ $# -eq 3 ] || usage; exec "${reachbench[@]}" reference save "$2" "$3" ;;
  *) usage ;;
esac
