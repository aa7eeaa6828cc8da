#!/usr/bin/env bash
# The fleet's load figures (docs/performance.md, "Fleet"): a Mosquitto broker of its own on a
# free loopback port, `stereomap master`, and `stereomap fleet-sim N RUN` replaying RUN's map.cd
# as N robots at RATE Hz. Prints fleet-sim's counts, the master's latency (master.json), its CPU
# time and peak memory (GNU time), and checks that every robot's robots/ID/map.cd is RUN/map.cd
# without its #free lines.
#   bench/fleet-load.sh STEREOMAP RUN N RATE_HZ [WORKDIR]
set -euo pipefail
stereomap=$1 run=$2 robots=$3 rate=$4
work=${5:-$(mktemp -d /tmp/stereomap-fleet-load.XXXXXX)}
mkdir -p "$work"
port=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])')
{
  echo "listener $port 127.0.0.1"
  echo "allow_anonymous true"
  echo "persistence true"
  echo "persistence_location $work/"
  echo "max_queued_messages 100000"
  echo "set_tcp_nodelay true"
  [[ $(id -u) -eq 0 ]] && echo "user root"
} >"$work/mosquitto.conf"
/usr/sbin/mosquitto -c "$work/mosquitto.conf" >"$work/mosquitto.log" 2>&1 &
broker=$!
trap 'kill $broker 2>/dev/null || true' EXIT
for _ in $(seq 100); do (echo >/dev/tcp/127.0.0.1/$port) 2>/dev/null && break; sleep 0.05; done
/usr/bin/time -f '%U %S %M %e' -o "$work/master.time" \
  "$stereomap" master --broker "mqtt://127.0.0.1:$port" -o "$work/master" ${MASTER_ARGS:-} 2>"$work/master.log" &
master=$!
for _ in $(seq 200); do grep -q "subscribed to" "$work/master.log" 2>/dev/null && break; sleep 0.05; done
/usr/bin/time -f '%U %S %M %e' -o "$work/sim.time" \
  "$stereomap" fleet-sim "$robots" "$run" --broker "mqtt://127.0.0.1:$port" --rate-hz "$rate" \
  >"$work/sim.json"
frames=$(python3 -c "import json; print(json.load(open('$work/sim.json'))['frames_per_robot'])")
# Wait (up to 60 s) until the master has every robot's last frame, then stop it.
for _ in $(seq 600); do
  done_robots=$(python3 - "$work/master/master.json" "$frames" <<'PY' 2>/dev/null || echo 0
import json, sys
j = json.load(open(sys.argv[1]))
print(sum(1 for r in j["robots"].values() if r["next_seq"] >= int(sys.argv[2])))
PY
)
  [[ $done_robots -ge $robots ]] && break
  sleep 0.1
done
# $master is GNU time; the master is its child (time would die of the signal, not pass it on).
kill -TERM "$(pgrep -P $master)"
wait $master || true
same=0
# fleet-sim sends the records only: RUN/map.cd without its #free lines (docs/formats.md).
grep -v '^#free' "$run/map.cd" >"$work/records.cd" || true
for d in "$work"/master/robots/*/; do cmp -s "$d/map.cd" "$work/records.cd" && same=$((same + 1)); done
echo "fleet-sim: $(cat "$work/sim.json")"
python3 - "$work/master/master.json" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
l = j["latency_ms"]
print(f"master: frames {j['frames']}, missing {j['missing']}, duplicates {j['duplicates']}, "
      f"malformed {j['malformed']}, latency p50 {l['p50']:.1f} ms, p99 {l['p99']:.1f} ms, max {l['max']:.1f} ms")
PY
read -r user sys rss wall <"$work/master.time"
echo "master: CPU ${user}+${sys} s over ${wall} s wall, peak RSS $((rss / 1024)) MiB"
read -r user sys rss wall <"$work/sim.time"
echo "fleet-sim: CPU ${user}+${sys} s over ${wall} s wall, peak RSS $((rss / 1024)) MiB"
echo "robots whose robots/ID/map.cd is RUN/map.cd's records byte for byte: $same of $robots"
