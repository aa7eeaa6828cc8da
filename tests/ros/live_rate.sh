#!/usr/bin/env bash
# The node at its default queue fed a bag by `rosbag play -r RATE` (docs/ros.md, "The live
# node"): at RATE 1, the camera's own rate, whether it keeps up (dropped 0); at RATE 10, faster
# than it maps, the throttled lines telling the drops. Prints the node's lines, its listening
# sockets (ss) and summary.json's counts.
# usage: tests/ros/live_rate.sh STEREOMAP BAG RATE
set -euo pipefail
bin=$1 bag=$2 rate=$3
work=$(mktemp -d /tmp/stereomap_drop.XXXXXX)
port=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
export ROS_MASTER_URI=http://127.0.0.1:$port/ ROS_IP=127.0.0.1 ROS_HOME=$work/ros_home
rosmaster --core -p "$port" >"$work/master.log" 2>&1 &
master=$!
trap 'kill $master 2>/dev/null; wait 2>/dev/null; rm -rf "$work"' EXIT
for _ in $(seq 100); do (exec 3<>/dev/tcp/127.0.0.1/$port) 2>/dev/null && break; sleep 0.1; done
"$bin" ros -o "$work/ros" &
node=$!
/usr/lib/rosbag/play -q --wait-for-subscribers -r "$rate" "$bag" >/dev/null 2>&1
sleep 3
ss -ltnp | grep -E "stereomap|rosmaster" | awk '{print $4, $6}' >&2
kill -INT $node; wait $node; echo "node exit $?"
python3 -c "import json; j=json.load(open('$work/ros/summary.json')); print('frames', j['frames'], 'ros', j['ros'])"
