# Prints docs/results.md's per-run table from ${OUT:-results}/runs/*/eval.json and summary.json.
import json, os
out = os.environ.get("OUT", "results")
runs = ["corridor-yaw90","corridor-yaw0","corridor-yaw270","corridor-merged","lobby","classroom-level","classroom-tilt20"]
def pct(x): return "—" if x is None else f"{100*x:.1f} %"
print("| run | settings | F1 (±1 cell) | F1 (exact) | precision (±1) | recall of seen (±1) | FP open floor | doorways open / seen | detection rate vs sonar (±1) | fps | bytes/frame |")
print("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
for r in runs:
    for p in ["thesis","default"]:
        d = f"{out}/runs/{r}-{p}"
        e = json.load(open(d + "/eval.json"))
        m = e["maps"]["map"]
        w = m["within_one_cell"]
        s = json.load(open(d + "/summary.json")) if os.path.exists(d + "/summary.json") else {}
        dr = e.get("detection_rate", {}).get("map", {}).get("within_one_cell")
        doors = m["doorways"]
        unseen = doors.get("unseen", 0)
        door_text = f'{doors["open"]} / {doors["evaluated"]}' + (f" ({unseen} unseen)" if unseen else "")
        fp = m["false_positives"]["free_floor_band"]
        fps = f'{s["fps"]:.0f}' if "fps" in s else "—"
        bpf = f'{s["bytes_per_frame"]:.0f}' if "bytes_per_frame" in s else "—"
        print(f'| {r} | {p} | {pct(w["f1"])} | {pct(m["exact"]["f1"])} | {pct(w["precision"])} | {pct(w["recall"])} | {fp} | {door_text} | {pct(dr)} | {fps} | {bpf} |')
