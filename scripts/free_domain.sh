# Sourced by run_graph.sh before env.sh: unless ROS_DOMAIN_ID is set, take a domain no other
# run of the script holds (two graphs on one domain would mix their messages; the sim also
# refuses to run beside another graph). The lock is kept while the sourcing shell (and the
# processes it starts) live; the lock files are in ${TMPDIR:-/tmp}.
if [ -z "${ROS_DOMAIN_ID:-}" ]; then
  for _id in $(seq 42 101) $(seq 1 41); do
    exec {FORMATION_DOMAIN_LOCK}>"${TMPDIR:-/tmp}/formation_ros-domain-$_id.lock" || continue
    if flock -n "$FORMATION_DOMAIN_LOCK"; then export ROS_DOMAIN_ID=$_id; break; fi
    exec {FORMATION_DOMAIN_LOCK}>&-
  done
  unset _id
fi
