# Sourced by run_graph.sh before env.sh: unless ROS_DOMAIN_ID is set, take a domain no other
# run of the script holds (two graphs on one domain would mix their messages; the sim also
# refuses to run beside another graph). The lock is kept while the sourcing shell (and the
# processes it starts) live; the lock files are in ${TMPDIR:-/tmp}.
# A domain the user set is locked too where it is free (FORMATION_DOMAIN_HELD=1 where another
# run of the script holds it): run_graph.sh refuses then, before starting anything, since
# discovery alone can miss a busy graph (seen: a 1.5 s look missed one stepping at full load).
# A lock file is opened for reading where it exists (flock needs no more; another user's, or
# root's, is then still usable), else made. 0: this shell holds the lock; 1: another run
# holds it; 2: the file cannot be opened (no lock either way).
_formation_lock() {   # $1: domain id
  local f="${TMPDIR:-/tmp}/formation_ros-domain-$1.lock"
  if ! { [ -e "$f" ] && exec {FORMATION_DOMAIN_LOCK}<"$f"; } 2>/dev/null; then
    { exec {FORMATION_DOMAIN_LOCK}>>"$f"; } 2>/dev/null || return 2
  fi
  flock -n "$FORMATION_DOMAIN_LOCK" && return 0
  exec {FORMATION_DOMAIN_LOCK}<&-; return 1
}
FORMATION_DOMAIN_HELD=0
if [ -z "${ROS_DOMAIN_ID:-}" ]; then
  for _id in $(seq 42 101) $(seq 1 41); do
    if _formation_lock "$_id"; then export ROS_DOMAIN_ID=$_id; break; fi
  done
  unset _id
else
  _formation_lock "$ROS_DOMAIN_ID"
  case $? in
    1) FORMATION_DOMAIN_HELD=1 ;;
    2) echo "formation_ros: cannot open ${TMPDIR:-/tmp}/formation_ros-domain-$ROS_DOMAIN_ID.lock;" \
            "another run of run_graph.sh on ROS_DOMAIN_ID $ROS_DOMAIN_ID is looked for by" \
            "discovery alone" >&2 ;;
  esac
fi
unset -f _formation_lock
