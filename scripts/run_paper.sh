#!/usr/bin/env bash
# Set up, then run the paper's outside scenario (Table 1) and print its collision table.
# Usage: scripts/run_paper.sh [paper_outside|paper_inside|FILE] [formation run options]
set -euo pipefail
here="$(dirname "${BASH_SOURCE[0]}")"
bash "$here/setup.sh"
source "$here/env.sh"
scenario="${1:-paper_outside}"; shift || true
mkdir -p "$ROOT/runs"
exec formation run "$scenario" --json "$ROOT/runs/${scenario##*/}.json" "$@"
