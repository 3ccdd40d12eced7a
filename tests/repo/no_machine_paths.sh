#!/bin/sh
# Fails if a tracked file names an absolute path of one machine: a home
# folder (/home/NAME, /root/) or a work folder (/work/...). The tree refers
# to data relative to the repository (../shared/data), through a variable
# or option ($CITIES, --cities DIR), and to generic places only (/tmp for
# scratch, /dev/video0, /opt/pirfnav as an example prefix).
#   tests/repo/no_machine_paths.sh      (ctest repo.no_machine_paths, .ci/run)
# Exit 77 (skipped) outside a git checkout: there is no file list to check.
set -eu
cd "$(dirname "$0")/../.."
if ! git rev-parse --is-inside-work-tree >/dev/null 2>&1; then
  echo "no_machine_paths: not a git checkout, nothing to check" >&2
  exit 77
fi
# An absolute path starts a line or follows a space, quote, '=', '(' or
# ':' (not a relative one, ../work/, nor one under a variable, $X/home/).
# This file is left out: its own pattern would match.
pattern='(^|[^A-Za-z0-9_.~$}/-])/(home|work|root)/'
if git grep -nIE "$pattern" -- . ':!tests/repo/no_machine_paths.sh'; then
  echo "no_machine_paths: the lines above name an absolute path of one machine;" \
       "make it relative to the repository, a variable or an option" >&2
  exit 1
fi
echo "no_machine_paths: no absolute /home, /root or /work path in $(git ls-files | wc -l) files"
