#!/usr/bin/env bash
# Run a scenario through the ROS 2 node graph, one process per robot plus the world (the sim
# and the supervisor in one process), and print the collision table the supervisor published.
# Usage: scripts/run_graph.sh [SCENARIO] [--dt S] [--duration S] [--mode lockstep|realtime]
#                             [--out DIR] [--no-record] [--layout robots|nodes] [--live]
#                             [--only LABEL,...]
#                             [-p name:=value ...]
# Records every topic into DIR/bag (rosbag2, MCAP) unless --no-record. DIR must not hold a
# run already (default: runs/<scenario>-<date>-<time>).
# --layout nodes: the sim and the supervisor in processes of their own too (one per node).
# --live: serve every topic to the Foxglove app (ws://localhost:8765; -p live_port:=N).
# --only: start only these processes (labels: world or sim, supervisor, recorder, live, the
# robots' names; `formation processes SCENARIO` lists them): a host's part of a graph that
# runs over several machines (docs/deployment.md).
# SCENARIO: a name from config/ (default paper_outside) or a file. Exits non-zero if any
# process failed. ROS_DOMAIN_ID is overridable; logs go to the run's folder.
set -uo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
forced_domain="${ROS_DOMAIN_ID:-}"   # set by the user: locked where free (free_domain.sh)
source "$here/free_domain.sh"     # a ROS domain of this run's own, unless one is set
source "$here/env.sh"
# one node per process: Fast DDS writes each message in the publishing thread instead of
# handing it to its own thread; measured here x1.35-1.55 lockstep steps/s across processes
# (docs/performance.md). The one-process graph is faster with the default, so only here.
export RMW_FASTRTPS_PUBLICATION_MODE="${RMW_FASTRTPS_PUBLICATION_MODE:-SYNCHRONOUS}"

scenario=paper_outside
if [ $# -gt 0 ] && [[ "$1" != -* ]]; then scenario="$1"; shift; fi
dt=0.002; duration=""; mode=lockstep; out=""; record=1; layout=robots; live=0; only=""
extra=()
while [ $# -gt 0 ]; do
  case "$1" in
    --dt) dt="$2"; shift 2 ;;
    --duration) duration="$2"; shift 2 ;;
    --mode) mode="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --no-record) record=0; shift ;;
    --live) live=1; shift ;;
    --only) only="$2"; shift 2 ;;
    --layout) layout="$2"; shift 2 ;;
    -p) extra+=(-p "$2"); shift 2 ;;
    *) echo "run_graph: unknown option $1" >&2; exit 2 ;;
  esac
done

case "$layout" in robots|nodes) ;; *) echo "run_graph: --layout: expected robots or nodes, got '$layout'" >&2; exit 2 ;; esac
float() {  # float OPTION VALUE: a ROS double (they are typed), or one line and exit 2
  python -c '
import math, sys
try:
    x = float(sys.argv[2])
    assert math.isfinite(x) and x > 0
except (ValueError, AssertionError):
    sys.exit(f"run_graph: {sys.argv[1]}: expected a positive number of seconds, got {sys.argv[2]!r}")
print(x)' "$1" "$2"
}
dt="$(float --dt "$dt")" || exit 2
[ -n "$duration" ] && { duration="$(float --duration "$duration")" || exit 2; }
config="$(python -c '
import sys
from formation_ros.paths import resolve_config
try:
    print(resolve_config(sys.argv[1]))
except OSError as exc:
    sys.exit(f"run_graph: {exc}")' "$scenario")" || exit 2
# the scenario with this run's parameters, checked before any process starts (one line if
# not); the second line says what runs (realtime steps at its rate, not at dt)
sets=(--set "dt=$dt" --set "mode=$mode")
[ -n "$duration" ] && sets+=(--set "duration=$duration")
for ((i = 1; i < ${#extra[@]}; i += 2)); do sets+=(--set "${extra[$i]/:=/=}"); done
described="$(formation robots "$config" "${sets[@]}" --describe)" || exit 2
what="$(tail -n 1 <<<"$described")"
name="$(basename "${config%.*}")"
out="${out:-$ROOT/runs/$name-$(date +%Y%m%d-%H%M%S)}"
if [ -e "$out/pids" ]; then   # its logs would be read as this run's (and a bag not overwritten)
  echo "run_graph: --out: $out holds a run already; expected a new or empty folder" >&2; exit 2
fi
# what to start: the graph's topology, described once (formation_ros/topology.py); asked
# before the output folder is made, so a refused --only leaves nothing behind
procargs=(--layout "$layout")
[ "$record" -eq 1 ] && procargs+=(--record)
[ "$live" -eq 1 ] && procargs+=(--live)
[ -n "$only" ] && procargs+=(--only "$only")
processes="$(formation processes "$config" "${sets[@]}" "${procargs[@]}")" || exit 2
# a domain the user set that another run of this script holds (its lock, free_domain.sh):
# refused before anything is made or started (a host's part, --only, shares its domain with
# the other parts by design)
if [ -n "$forced_domain" ] && [ -z "$only" ] && [ "$FORMATION_DOMAIN_HELD" = 1 ]; then
  echo "formation_ros: another graph runs on ROS_DOMAIN_ID $ROS_DOMAIN_ID (another run of" \
       "run_graph.sh holds its lock, ${TMPDIR:-/tmp}/formation_ros-domain-$ROS_DOMAIN_ID.lock):" \
       "its messages would mix with this run's; refused before starting anything. Run on a" \
       "domain of its own (unset ROS_DOMAIN_ID: run_graph.sh picks a free one)" >&2
  exit 3
fi
mkdir -p "$out"
export ROS_LOG_DIR="$out/ros_log"

params=(--ros-args --params-file "$config" -p "dt:=$dt" -p "mode:=$mode" "${extra[@]}")
[ -n "$duration" ] && params+=(-p "duration:=$duration")

launch() {  # launch EXE LOGNAME ARGS...: ros2 run when it exists, else the pip-installed
  # formation-EXE
  local exe="$1" log="$2"; shift 2
  if command -v ros2 >/dev/null 2>&1; then
    ros2 run formation_ros "$exe" "$@" >"$out/$log.log" 2>&1 &
  else
    "$(command -v "formation-$exe")" "$@" >"$out/$log.log" 2>&1 &
  fi
  pids+=($!); labels+=("$log")
  echo "$log $!" >>"$out/pids"
}

pids=(); labels=()
rec_pid=""; rec_failed=""
# every node ends (cleanly: SIGTERM, the recorder finalizing its bag) when this script dies,
# even by SIGKILL: each watches this pid (nodes/common.py die_with_parent)
export FORMATION_PARENT_PID=$$
stop_all() {   # every process but the recorder, which stops last to keep the final messages
  for p in "${pids[@]}"; do [ "$p" != "$rec_pid" ] && kill -INT "$p" 2>/dev/null; done
}
stop_recorder() {
  [ -n "$rec_pid" ] || return 0
  kill -INT "$rec_pid" 2>/dev/null; wait "$rec_pid"; local rc=$?
  # a write error (a full disk) is in its log: on the console too, with the way out
  local failed
  failed="$(grep -ho '\(writing\|finalizing\) .* failed: .*' "$out/recorder.log" 2>/dev/null | head -n 1)"
  if [ -n "$failed" ]; then   # the run went on; its recording did not: not a result
    echo "formation_ros: recorder: $failed" >&2
    [[ "$failed" == *"bag recover"* ]] || echo "formation_ros: formation bag recover $out/bag" \
      "rebuilds what was written" >&2
    rec_failed=1
  fi
  if [ "$rc" -ne 0 ]; then
    echo "formation_ros: recorder exited with $rc (see $out/recorder.log)" >&2; return 1
  fi
  echo "formation_ros: bag in $out/bag ($(grep -ho 'finalized: [0-9]* messages' "$out/recorder.log"))"
}
trap 'stop_all; stop_recorder; exit 130' INT TERM

# a domain the user set may hold another graph started otherwise (not by this script, whose
# lock is looked at above): discovery shows it; look before starting anything, and refuse in
# one line (exit 3, as the sim does)
if [ -n "$forced_domain" ] && [ -z "$only" ]; then
  python - "$ROS_DOMAIN_ID" <<'PY' || exit 3
import os, sys, time
import rclpy
rclpy.init(args=[], domain_id=int(sys.argv[1]))
node = rclpy.create_node(f'run_graph_preflight_{os.getpid()}')
ours = {'sim', 'world', 'supervisor', 'recorder', 'reference', 'follower'}
found = []
end = time.monotonic() + 1.5        # discovery on this machine: well within it
while time.monotonic() < end and not found:
    rclpy.spin_once(node, timeout_sec=0.1)
    found = sorted(f'{ns.rstrip("/")}/{n}' for n, ns in node.get_node_names_and_namespaces()
                   if n in ours)
    if node.count_publishers('/clock'):
        found.append('a publisher of /clock')
node.destroy_node()
rclpy.try_shutdown()
if found:
    sys.exit(f'formation_ros: another graph runs on ROS_DOMAIN_ID {sys.argv[1]} '
             f'({", ".join(found[:4])}): its messages would mix with this run\'s; refused '
             'before starting anything. Run on a domain of its own (unset ROS_DOMAIN_ID: '
             'run_graph.sh picks a free one)')
PY
fi
echo "formation_ros: $name through the node graph ($what), domain $ROS_DOMAIN_ID"
echo "formation_ros: output in $out"
sim_pid=""; simlog=""
while read -r label exe ns simt own; do
  args=("${params[@]}")
  [ "$ns" != "-" ] && args+=(-r "__ns:=$ns")
  [ "$exe" != world ] && [ "$exe" != sim ] && args+=(-p "use_sim_time:=$simt")
  for p in $own; do args+=(-p "$p"); done
  [ "$exe" = recorder ] && args+=(-p "output:=$out/bag")
  launch "$exe" "$label" "${args[@]}"
  case "$exe" in
    recorder) rec_pid=${pids[-1]} ;;
    live) echo "formation_ros: live view for the Foxglove app: ws://localhost:$(sed -n 's/.*live_port:=\([0-9]*\).*/\1/p' <<<"${extra[*]:-}" | head -n 1 | grep . || echo 8765)" ;;
    sim|world) sim_pid=${pids[-1]}; simlog="$out/$label.log" ;;
  esac
done <<<"$processes"
if [ -z "$sim_pid" ]; then    # --only without the sim: this host's part runs until stopped
  echo "formation_ros: started ${labels[*]} (no sim here); Ctrl-C stops them"
  while :; do
    for i in "${!pids[@]}"; do
      if ! kill -0 "${pids[$i]}" 2>/dev/null; then
        wait "${pids[$i]}"; echo "formation_ros: ${labels[$i]} exited with $?" >&2
        stop_all; stop_recorder; exit 1
      fi
    done
    sleep 0.5
  done
fi
if [ -n "$only" ]; then      # the sim here, some of the graph elsewhere: say whom it waits for
  others="$(formation processes "$config" "${sets[@]}" --layout "$layout" \
    $([ "$record" -eq 1 ] && echo --record) $([ "$live" -eq 1 ] && echo --live) |
    awk -v here=",$only," 'index(here, "," $1 ",") == 0 {print $1}' | tr '\n' ' ')"
  if [ -n "$others" ]; then
    echo "formation_ros: started ${labels[*]} here; the sim waits for ${others% } (start them" \
         "on their hosts: run_graph.sh --only <label>, docs/deployment.md)"
  fi
fi
sim_done() { grep -q '\[sim\]: done:' "$simlog" 2>/dev/null; }
progress_pid=""
if [ "$mode" = lockstep ] && [ -t 1 ]; then   # a bar with an ETA, on a terminal only
  formation progress "$simlog" --pid "$sim_pid" &
  progress_pid=$!
fi

# lockstep: the sim reports the end by exiting (the world: by its log; it stays up for the
# supervisor's latched events); every other process must still be alive
status=0; died=""
reaped=" "    # pids already waited for and reported: the stop loop skips them
while kill -0 "$sim_pid" 2>/dev/null && { [ "$layout" = nodes ] || ! sim_done; }; do
  for i in "${!pids[@]}"; do
    if ! kill -0 "${pids[$i]}" 2>/dev/null && [ "${pids[$i]}" != "$sim_pid" ]; then
      wait "${pids[$i]}"; rc=$?; reaped+="${pids[$i]} "
      echo "formation_ros: ${labels[$i]} exited early with $rc (see $out/${labels[$i]}.log)" >&2
      tail -n 5 "$out/${labels[$i]}.log" >&2
      died="${labels[$i]}"
      status=1; kill -INT "$sim_pid" 2>/dev/null
      break 2
    fi
  done
  sleep 0.2
done
if [ -n "$progress_pid" ]; then   # it ends on the sim's 'done' line; at most a second
  for _ in 1 2 3 4 5 6 7 8 9 10; do kill -0 "$progress_pid" 2>/dev/null || break; sleep 0.1; done
  kill "$progress_pid" 2>/dev/null; wait "$progress_pid" 2>/dev/null
fi
if [ "$layout" = nodes ] || ! kill -0 "$sim_pid" 2>/dev/null; then
  wait "$sim_pid"; sim_rc=$?; reaped+="$sim_pid "
  [ "$sim_rc" -ne 0 ] && { echo "formation_ros: ${labels[-1]} exited with $sim_rc" >&2; tail -n 5 "$simlog" >&2; status=1; [ "$sim_rc" -ne 3 ] && died="${died:-${labels[-1]}}"; }
  [ "$layout" = robots ] && [ "$sim_rc" -eq 0 ] && { echo "formation_ros: world exited early" >&2; status=1; }
fi

# another graph on this domain: the sim stopped (exit code 3). The supervisor's events on the
# domain may be the other graph's, and the recorder heard both: no events.json, and the bag
# moved out of the way (kept: recorded data is never deleted), said on the console
another="$(grep -ho 'another graph runs on ROS_DOMAIN_ID.*' "$simlog" 2>/dev/null | head -n 1)"
if [ -n "$another" ]; then
  echo "formation_ros: $another" >&2
  status=1
fi
if [ "$status" -eq 0 ]; then
  formation events --wait 30 --json "$out/events.json" \
    --title "Collision information ($name; node graph, $what; published by the supervisor)" \
    || status=1
fi
stop_all
stop_grace=15   # s: a node's process that has not exited by then after SIGINT is killed
deadline=$((SECONDS + stop_grace))
for i in "${!pids[@]}"; do
  [ "${pids[$i]}" = "$sim_pid" ] && [ "$layout" = nodes ] && continue
  [ "${pids[$i]}" = "$rec_pid" ] && continue
  [[ "$reaped" == *" ${pids[$i]} "* ]] && continue     # said already
  while kill -0 "${pids[$i]}" 2>/dev/null && [ "$SECONDS" -lt "$deadline" ]; do sleep 0.1; done
  if kill -0 "${pids[$i]}" 2>/dev/null; then
    # seen once in ~100 runs: Fast DDS spinning in DomainParticipant::set_listener while
    # the node is destroyed as its peers leave; the run itself was complete
    echo "formation_ros: ${labels[$i]} did not stop within ${stop_grace} s of SIGINT (stuck" \
         "in its DDS teardown); killed it. The run's results are complete." >&2
    kill -KILL "${pids[$i]}" 2>/dev/null; wait "${pids[$i]}" 2>/dev/null
    continue
  fi
  wait "${pids[$i]}"; rc=$?
  if [ "$rc" -ne 0 ]; then
    echo "formation_ros: ${labels[$i]} exited with $rc (see $out/${labels[$i]}.log)" >&2
    status=1
  fi
done
stop_recorder || { status=1; died="${died:-recorder}"; }
[ -n "$rec_failed" ] && status=1
if [ -n "$another" ]; then
  rm -f "$out/events.json"
  if [ -d "$out/bag" ]; then
    mv "$out/bag" "$out/bag.mixed" && echo "formation_ros: the bag holds another graph's" \
      "messages too: kept as $out/bag.mixed, not this run's result" >&2
  fi
  echo "formation_ros: run refused: another graph on ROS_DOMAIN_ID $ROS_DOMAIN_ID; nothing" \
       "in $out is a result" >&2
fi
grep -h "\[sim\]: done:" "$simlog" | sed 's/^.*\[sim\]: /sim: /'
if [ -n "$died" ]; then   # the last line says it: the run is not a result
  step="$(grep -ho 'progress: step [0-9]*' "$simlog" | tail -n 1 | grep -o '[0-9]*$')"
  if [ -n "$step" ]; then   # the sim's last progress line (one a wall second)
    at="at about t = $(python -c 'import sys; print(f"{int(sys.argv[1]) * float(sys.argv[2]):g}")' "$step" "$dt") s"
  elif grep -q 'graph matched: step 0' "$simlog" 2>/dev/null; then
    at="in its first wall second of stepping (before the sim's first progress line)"
  else
    at="before step 0 (the graph had not started stepping)"
  fi
  hint=""
  [ "$died" = recorder ] && hint="; the bag may lack its end: formation bag recover $out/bag"
  echo "formation_ros: run cut short $at: $died died$hint" >&2
fi
exit "$status"
