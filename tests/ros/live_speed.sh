#!/usr/bin/env bash
# The speed table of docs/ros.md ("The live node"): `run` on a data set folder against the live
# node fed the same frames as a bag by `rosbag play -r RATE` (fast enough that the node, not the
# player, sets the pace), in alternating pairs on the same machine. Each pair prints
#   pair N: run FPS_RUN fps, ros FPS_ROS fps (mapping_fps), ratio R, ros dropped D, maps equal yes|no
# usage: tests/ros/live_speed.sh STEREOMAP DATA BAG FRAMES [PAIRS] [RATE]
set -euo pipefail
bin=$1 data=$2 bag=$3 frames=$4 pairs=${5:-3} rate=${6:-10}
work=$(mktemp -d /tmp/stereomap_live_speed.XXXXXX)
master=
cleanup() { [[ -n "$master" ]] && kill "$master" 2>/dev/null; wait 2>/dev/null; rm -rf "$work"; }
trap cleanup EXIT
port=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
export ROS_MASTER_URI=http://127.0.0.1:$port/ ROS_IP=127.0.0.1 ROS_HOME=$work/ros_home
rosmaster --core -p "$port" >"$work/master.log" 2>&1 &
master=$!
for _ in $(seq 100); do (exec 3<>/dev/tcp/127.0.0.1/$port) 2>/dev/null && break; sleep 0.1; done
for i in $(seq "$pairs"); do
  rm -rf "$work/run" "$work/ros"
  "$bin" run "$data" -q -o "$work/run"
  run_fps=$(python3 -c "import json; print(json.load(open('$work/run/summary.json'))['fps'])")
  "$bin" ros -q -o "$work/ros" --queue-frames 100000 2>"$work/ros.log" &
  node=$!
  /usr/lib/rosbag/play -q --wait-for-subscribers -r "$rate" "$bag" >/dev/null 2>&1
  # Until map.cd (written frame by frame) is as long as run's: every frame is mapped.
  deadline=$((SECONDS + 900))
  while kill -0 "$node" 2>/dev/null && ((SECONDS < deadline)); do
    [[ -f "$work/ros/map.cd" ]] && (( $(stat -c %s "$work/ros/map.cd") >= $(stat -c %s "$work/run/map.cd") )) && break
    sleep 0.2
  done
  sleep 1
  kill -INT "$node"
  wait "$node"
  ros_fps=$(python3 -c "import json; print(json.load(open('$work/ros/summary.json'))['ros']['mapping_fps'])")
  dropped=$(python3 -c "import json; print(json.load(open('$work/ros/summary.json'))['ros']['dropped_frames'])")
  got=$(python3 -c "import json; print(json.load(open('$work/ros/summary.json'))['frames'])")
  same=no
  cmp -s "$work/run/map.pgm" "$work/ros/map.pgm" && cmp -s "$work/run/map.cd" "$work/ros/map.cd" && same=yes
  python3 -c "print('pair $i: run %.1f fps, ros %.1f fps (mapping_fps), ratio %.3f, ros frames $got of $frames, dropped $dropped, maps equal $same' % ($run_fps, $ros_fps, $ros_fps / $run_fps))"
done
