#!/usr/bin/env bash
# Set up, then run the tests. Extra arguments go to pytest (e.g. -k attractor).
set -euo pipefail
here="$(dirname "${BASH_SOURCE[0]}")"
bash "$here/setup.sh"
source "$here/env.sh"
export ROS_LOG_DIR="$ROOT/runs/test_ros_log"
cd "$ROOT"
ruff check formation_ros test scripts      # style first: ament's 99 columns, pyflakes
# every core, each test file on one worker (its module fixtures built once); -n 0 for one
# process (pdb, -s)
exec python -m pytest -n auto --dist loadfile "$@"
