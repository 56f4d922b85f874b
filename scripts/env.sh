# Sourced by every script: the venv and the ROS environment this project runs in.
# DDS discovery stays on this machine; each run picks its own domain (overridable).
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="${FORMATION_VENV:-$ROOT/.venv}"
# LOCALHOST unless a deployment asks otherwise on purpose (FORMATION_DISCOVERY_RANGE=SUBNET
# across machines, docs/deployment.md; the tests use it only inside network namespaces)
export ROS_AUTOMATIC_DISCOVERY_RANGE="${FORMATION_DISCOVERY_RANGE:-LOCALHOST}"
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-42}"
export ROS_LOG_DIR="${ROS_LOG_DIR:-$ROOT/runs/ros_log}"
export RMW_IMPLEMENTATION="${RMW_IMPLEMENTATION:-rmw_fastrtps_cpp}"
export PYTHONDONTWRITEBYTECODE=1
if [ -x "$VENV/bin/python" ]; then
  export PATH="$VENV/bin:$PATH"
fi
