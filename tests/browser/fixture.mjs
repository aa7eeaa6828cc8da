// A small run folder written by hand following contracts.md: a corridor along +y with walls at
// cell x = ±5, ten frames of detections (one truncated record after them), map.pgm/yaml,
// sonar.pgm/yaml, gt/map.pgm/yaml and summary.json. Expected values are computed here from the
// frame list, independently of the viewer's code.

import fs from 'node:fs';
import path from 'node:path';
import { cdText, writeRosMap } from './helpers.mjs';

const round4 = (p) => Math.round(p * 10000) / 10000;

export const FRAMES = Array.from({ length: 10 }, (_, k) => {
  const pose = [0, k, 90];
  if (k === 3) return { pose, objects: [] };
  if (k === 5) {
    return {
      pose,
      objects: [
        { d: 500, cells: [[5, 5, 0.7123], [5, 6, 0.6]] },
        { d: 700, cells: [[-5, 5, 0.5]] },
      ],
    };
  }
  return { pose, objects: [{ d: 500, cells: [[5, k, round4(0.5 + k * 0.03)], [5, k + 1, round4(0.4 + k * 0.05)]] }] };
});

// The partial record that follows the ten frames (a run killed while writing).
export const TRUNCATED_TAIL = '0 10 90 1 500\n5 10 0.70';

// Hits (frames) and latest probability of cell (x, y) after frames 0..frame.
export function expectedCell(x, y, frame) {
  let hits = 0;
  let p = null;
  for (let f = 0; f <= frame; f++) {
    let hit = false;
    for (const o of FRAMES[f].objects) {
      for (const [cx, cy, cp] of o.cells) {
        if (cx === x && cy === y) {
          hit = true;
          p = cp;
        }
      }
    }
    if (hit) hits++;
  }
  return { hits, p };
}

export function detectedCells(frame) {
  const set = new Map();
  for (let f = 0; f <= frame; f++) {
    for (const o of FRAMES[f].objects) for (const [x, y] of o.cells) set.set(`${x},${y}`, [x, y]);
  }
  return [...set.values()];
}

export const SUMMARY = {
  frames: 10,
  fps: 12.5,
  bytes_per_frame: 812.3,
  objects_per_frame: 1.1,
  stages: { match: { mean_ms: 40.2, p50_ms: 39.9, p99_ms: 55.1 }, planes: { mean_ms: 1.5, p50_ms: 1.4, p99_ms: 2.9 } },
  settings: { mount: { yaw_deg: 270 }, camera: { hfov_deg: 60 }, distance: { max_range_mm: 1500 } },
  input: 'corridor-sim',
};

// Special cells of the map files.
export const OVERLAY_GREY_CELL = [2, 2];   // map.pgm value 100 there
export const SONAR_ONLY_CELL = [-3, 4];    // occupied in sonar.pgm only
export const GT_ONLY_CELL = [6, 1];        // occupied in gt/map.pgm only

export function writeRun(dir) {
  fs.mkdirSync(path.join(dir, 'gt'), { recursive: true });
  fs.writeFileSync(path.join(dir, 'map.cd'), cdText(FRAMES) + TRUNCATED_TAIL);
  const geometry = { width: 20, height: 18, originX: -8, originY: -3 };
  writeRosMap(path.join(dir, 'map'), {
    ...geometry,
    cells: (x, y) => {
      if (x === OVERLAY_GREY_CELL[0] && y === OVERLAY_GREY_CELL[1]) return 100;
      if (Math.abs(x) === 5 && y >= 0 && y <= 11) return 0;
      if (Math.abs(x) < 5 && y >= 0 && y <= 11) return 254;
      return 205;
    },
  });
  writeRosMap(path.join(dir, 'sonar'), {
    ...geometry,
    cells: (x, y) => {
      if (x === SONAR_ONLY_CELL[0] && y === SONAR_ONLY_CELL[1]) return 0;
      if (Math.abs(x) === 5 && y >= 0 && y <= 11) return 0;
      return 254;
    },
  });
  writeRosMap(path.join(dir, 'gt', 'map'), {
    ...geometry,
    cells: (x, y) => {
      if (x === GT_ONLY_CELL[0] && y === GT_ONLY_CELL[1]) return 0;
      if (Math.abs(x) === 5) return 0;
      return 254;
    },
  });
  fs.writeFileSync(path.join(dir, 'summary.json'), JSON.stringify(SUMMARY, null, 2));
}
