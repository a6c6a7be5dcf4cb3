#!/usr/bin/env bash
# The reference replication's run logs: their own branch, carried in main's history.
#
#   tools/reference-logs.sh new DIR            start the logs of a new replication at DIR
#   tools/reference-logs.sh restore DIR        the logs' worktree at DIR (a new machine too)
#   tools/reference-logs.sh save DIR MESSAGE   commit DIR's finished logs, record them on main
#
# Why main's history: a sitting's machine can be replaced by a new one on which only what
# landed on main is left (2026-12-17: 208 finished logs on a branch of their own were lost
# that way). `save` commits the logs on the orphan branch `reference-logs`, then records that
# branch on main as the second parent of a merge that keeps main's tree as it is
# (`git merge -s ours`): the logs land with main, but no checkout of main holds them.
# `restore` finds the newest such merge and lays the logs' worktree out again.
set -euo pipefail

BRANCH=reference-logs
MERGE_PREFIX="reference-logs: "

usage() {
  echo "usage: $0 new DIR | restore DIR | save DIR MESSAGE" >&2
  exit 2
}

die() {
  echo "$0: $*" >&2
  exit 1
}

# The logs' newest commit recorded on main (empty if none is).
recorded_tip() {
  local merge
  merge=$(git log main --first-parent --merges --grep="^${MERGE_PREFIX}" -1 --format=%H)
  [ -n "$merge" ] && git rev-parse "${merge}^2"
  return 0
}

restore() {
  local dir=$1 tip
  if [ -e "$dir/.git" ]; then
    echo "$dir already holds the logs' worktree ($(git -C "$dir" log -1 --format='%h %s'))"
    return
  fi
  if ! git rev-parse --verify --quiet "refs/heads/$BRANCH" >/dev/null; then
    tip=$(recorded_tip)
    [ -n "$tip" ] || die "no branch $BRANCH and no '${MERGE_PREFIX}...' merge on main: nothing to restore (a new replication starts with: $0 new DIR)"
    git branch "$BRANCH" "$tip"
  fi
  git worktree prune
  git worktree add "$dir" "$BRANCH"
  echo "$dir: $(git -C "$dir" ls-files '*.mcap' | wc -l) logs ($(git -C "$dir" log -1 --format='%h %s'))"
}

new() {
  local dir=$1
  ! git rev-parse --verify --quiet "refs/heads/$BRANCH" >/dev/null && [ -z "$(recorded_tip)" ] \
    || die "the logs already exist (branch $BRANCH or a '${MERGE_PREFIX}...' merge on main): restore them"
  git worktree add --quiet --detach "$dir"
  git -C "$dir" checkout --quiet --orphan "$BRANCH"
  git -C "$dir" rm -r --quiet --cached .
  git -C "$dir" clean -fdxq
  # A run still writing, or a probe being published, is never a finished log.
  printf '*.partial\n*.probe-partial\n*.progress.json\n*.tmp\n' > "$dir/.gitignore"
  git -C "$dir" add .gitignore
  git -C "$dir" commit --quiet -m "$BRANCH: the reference replication's run logs"
  echo "$dir: a new, empty $BRANCH"
}

save() {
  local dir=$1 message=$2 tip
  [ "$(git -C "$dir" rev-parse --abbrev-ref HEAD 2>/dev/null)" = "$BRANCH" ] \
    || die "$dir is not a worktree of the branch $BRANCH (restore it first)"
  [ "$(git rev-parse --abbrev-ref HEAD)" = main ] || die "record the logs from a checkout of main"
  # Not in the .gitignore of a branch made before progress files and snapshots: a running
  # run's progress and its resumable state.
  git -C "$dir" add -A -- . ':!*.progress.json' ':!*.snapshot*'
  if ! git -C "$dir" diff --cached --quiet; then
    git -C "$dir" commit --quiet -m "$message"
  fi
  tip=$(git rev-parse "$BRANCH")
  if [ "$(recorded_tip)" = "$tip" ]; then
    echo "main already records $BRANCH at ${tip:0:7}"
    return
  fi
  git merge --quiet -s ours --allow-unrelated-histories --no-edit -m "${MERGE_PREFIX}${message}" "$BRANCH"
  echo "main records $BRANCH at ${tip:0:7}: $(git -C "$dir" ls-files '*.mcap' | wc -l) logs"
}

[ $# -ge 2 ] || usage
logs_dir=$(realpath -m "$2")
cd "$(git rev-parse --show-toplevel)"
case "$1" in
  new) [ $# -eq 2 ] || usage; new "$logs_dir" ;;
  restore) [ $# -eq 2 ] || usage; restore "$logs_dir" ;;
  save) [ $# -eq 3 ] || usage; save "$logs_dir" "$3" ;;
  *) usage ;;
esac
