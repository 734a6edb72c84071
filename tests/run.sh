#!/usr/bin/env bash
# The README's test command: bring what the tests need, then run all of them.
#
#   bash tests/run.sh [pytest arguments]
#
# Two tests need system packages that pip cannot install: the browser test drives Debian's
# Chromium, and the engine comparison compiles C++ through torch.compile (g++). They are installed
# here when missing (apt-get, through sudo when not root), never skipped: a missing package fails
# this script with a line that names it.
set -euo pipefail
cd "$(dirname "$0")/.."

need=()
# the browser test drives ${HNNBOOK_CHROMIUM:-/usr/bin/chromium}: check that very path
[ -x "${HNNBOOK_CHROMIUM:-/usr/bin/chromium}" ] || need+=(chromium)
command -v g++ >/dev/null 2>&1 || need+=(g++)
if [ ${#need[@]} -gt 0 ]; then
  echo "tests/run.sh: installing ${need[*]} (apt-get)" >&2
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  if ! { $sudo apt-get update -q && $sudo apt-get install -y -q "${need[@]}"; } >&2; then
    echo "tests/run.sh: could not install ${need[*]}; install them (apt-get install -y ${need[*]}) and rerun" >&2
    exit 2
  fi
fi
if ! python -c "import hnnbook, pytest, nbval, playwright, xdist" 2>/dev/null; then
  echo "tests/run.sh: this Python ($(command -v python)) lacks hnnbook's test extras; run pip install -e \".[dev]\" first" >&2
  exit 2
fi
# The test files run on the machine's cores (at most 4 workers; pytest-xdist), each file whole on
# one worker (its module fixtures built once, a notebook's cells in one kernel); the longest files
# are collected first (tests/conftest.py). HNNBOOK_TEST_WORKERS=0, or -n 0 among the arguments, runs
# them in this process. The 20 slowest tests are listed at the end (where the minutes go).
exec python -m pytest -n "${HNNBOOK_TEST_WORKERS:-auto}" --maxprocesses 4 --dist loadfile --durations 20 "$@"
