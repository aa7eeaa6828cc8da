#!/usr/bin/env python3
"""Disparity accuracy of one matcher setting on every pair the project has with ground truth.

  scripts/measure-disparity.py [--step 40] [--sim DIR] CONFIG_YAML [-- DISPARITY_OPTIONS...]

CONFIG_YAML is the text of a run configuration (its matcher section is used, e.g.
'matcher: {kind: sgm}'); DISPARITY_OPTIONS go to `stereomap disparity` as they are (e.g.
--fill background). Data: Middlebury's Aloe at one-third size with D = 70 (opencv-doc), and every
STEP-th frame of the simulated corridor (camera sideways and forward), lobby and classroom with
D = 48, simulated into DIR (default build/sim) when missing. Prints one JSON line: per data set
bad-2 with missing pixels counted as bad, bad-2 over estimated pixels, density (all in %), means
over the frames; docs/accuracy.md has the tables this made.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DATA = "/usr/share/doc/opencv-doc/examples/data"
SCENES = {
    "corridor": ["--scene", "corridor"],
    "corridor-fwd": ["--scene", "corridor", "--mount-yaw-deg", "0"],
    "lobby": ["--scene", "lobby"],
    "classroom": ["--scene", "classroom"],
}


def evaluate(stereomap, out, gt, scale=None):
    cmd = [stereomap, "eval-disparity", out, "--gt", gt, "--json"]
    if scale:
        cmd += ["--gt-scale", str(scale)]
    j = json.loads(subprocess.check_output(cmd))
    return (j["bad_2"]["with_missing_percent"], j["bad_2"]["of_estimated_percent"] or 0.0,
            j["density_percent"])


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("config")
    ap.add_argument("extra", nargs="*")
    ap.add_argument("--step", type=int, default=40)
    ap.add_argument("--sim", default=os.path.join(ROOT, "build", "sim"))
    ap.add_argument("--stereomap", default=os.path.join(ROOT, "build", "bin", "stereomap"))
    a = ap.parse_args()
    tmp = tempfile.mkdtemp()
    cfg = os.path.join(tmp, "config.yaml")
    with open(cfg, "w") as f:
        f.write(a.config + "\n")
    out = os.path.join(tmp, "d.png")
    run = [a.stereomap, "disparity"]
    res = {}
    subprocess.check_call(run + [DATA + "/aloeL.jpg", DATA + "/aloeR.jpg", "--scale", "1/3",
                                 "--max-disparity", "70", "--config", cfg, "-o", out] + a.extra,
                          stdout=subprocess.DEVNULL)
    res["aloe"] = evaluate(a.stereomap, out, DATA + "/aloeGT.png", 3)
    for name, args in SCENES.items():
        ds = os.path.join(a.sim, name)
        if not os.path.isdir(ds):
            subprocess.check_call([a.stereomap, "simulate", *args, "-o", ds],
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        frames = sorted(os.listdir(os.path.join(ds, "left")))
        scores = []
        for f in frames[::a.step]:
            subprocess.check_call(run + [os.path.join(ds, "left", f), os.path.join(ds, "right", f),
                                         "--max-disparity", "48", "--config", cfg, "-o", out] +
                                  a.extra, stdout=subprocess.DEVNULL)
            scores.append(evaluate(a.stereomap, out, os.path.join(ds, "gt", "disparity", f)))
        res[name] = tuple(sum(s[k] for s in scores) / len(scores) for k in range(3))
    print(json.dumps({
        "config": a.config, "options": a.extra,
        "bad2_missing_bad": {k: round(v[0], 2) for k, v in res.items()},
        "bad2_estimated": {k: round(v[1], 2) for k, v in res.items()},
        "density": {k: round(v[2], 2) for k, v in res.items()},
    }))


if __name__ == "__main__":
    sys.exit(main())
