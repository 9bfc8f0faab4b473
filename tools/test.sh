#!/usr/bin/env bash
# Set up the project on a fresh machine and run the whole test suite.
#   bash tools/test.sh [pytest args...]
# Creates .venv (Python ≥ 3.11), installs the package with its test extras,
# installs Debian's chromium for the browser tests when it is missing (as root),
# runs ruff and pytest.  Exit status: pytest's, except that "no tests
# collected" (5) is a failure here: this project has tests, so none means a
# broken checkout, not a pass.
set -euo pipefail
cd "$(dirname "$0")/.."

PY=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
  if ! "$PY" -m venv .venv 2>/dev/null; then
    # Debian's python3 keeps venv in a package of its own
    if [ "$(id -u)" = "0" ] && command -v apt-get >/dev/null; then
      apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq python3-venv
      rm -rf .venv && "$PY" -m venv .venv
    else
      echo "tools/test.sh: '$PY -m venv' failed; install python3-venv" >&2
      exit 1
    fi
  fi
fi
export PIP_DISABLE_PIP_VERSION_CHECK=1
.venv/bin/python -m pip install -q --upgrade pip
.venv/bin/python -m pip install -q -e ".[test,dask,study]"

if [ ! -x /usr/bin/chromium ]; then
  if [ "$(id -u)" = "0" ] && command -v apt-get >/dev/null; then
    echo "tools/test.sh: installing Debian's chromium for the browser tests" >&2
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null
  else
    echo "tools/test.sh: /usr/bin/chromium is missing; run 'sudo apt-get install chromium'" \
         "for the browser tests" >&2
  fi
fi

.venv/bin/ruff check .

set +e
.venv/bin/python -m pytest "$@"
rc=$?
set -e
if [ "$rc" -eq 5 ]; then
  echo "tools/test.sh: pytest collected no tests; that is a broken checkout, not a pass" >&2
  exit 1
fi
exit "$rc"
