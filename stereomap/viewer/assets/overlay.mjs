// The probabilistic overlay replayed up to a frame, from map.cd alone: each frame's record cells
// are its hits, its `#free` line its misses (cd.mjs), and the log-odds rules are those of the
// run (stereomap/mapping/occupancy.cpp), in single precision as the run keeps them, so that
// after the last frame the grid is the run's map.pgm cell for cell. No DOM here.

import { boxIndex } from './view.mjs';

// The overlay's sensor model from summary.json's settings ({overlay: {enabled, hit_probability,
// miss_probability, min_probability, max_probability}}); null when they are not all there or
// the run kept no overlay.
export function overlaySettings(settings) {
  const o = settings && typeof settings === 'object' ? settings.overlay : undefined;
  if (!o || typeof o !== 'object' || o.enabled === false) return null;
  const out = {
    hit: o.hit_probability,
    miss: o.miss_probability,
    min: o.min_probability,
    max: o.max_probability,
  };
  for (const v of Object.values(out)) if (typeof v !== 'number' || !(v > 0 && v < 1)) return null;
  return out;
}

const logit = (p) => Math.fround(Math.log(p / (1 - p)));

// map.pgm's values (io/ros_map.h) and their rule (io/map_export.cpp log_odds_to_ros_map):
// p = 1 / (1 + e^-l) in double precision from the cell's float log-odds, occupied above
// occupied_thresh, free below free_thresh, unknown otherwise and when never observed.
export const PGM_OCCUPIED = 0;
export const PGM_FREE = 254;
export const PGM_UNKNOWN = 205;

export class OverlayReplay {
  // store: a FrameStore; model: overlaySettings(); thresholds: map.yaml's (occupied_thresh,
  // free_thresh; map_server's defaults, which the run writes, when there is no map.yaml).
  constructor(store, model, { occupied_thresh = 0.65, free_thresh = 0.196 } = {}) {
    this.store = store;
    this.hit = logit(model.hit);
    this.miss = logit(model.miss);
    this.lo = logit(model.min);
    this.hi = logit(model.max);
    this.occupied = occupied_thresh;
    this.free = free_thresh;
    this.reset();
  }
  reset() {
    // The grid's box, in cells: that of map.pgm (runner.cpp map_box: every cell hit or seen
    // through, and the path), row 0 of `values` at the top as in the PGM.
    this.minX = 0;
    this.minY = 0;
    this.width = 0;
    this.height = 0;
    this.logOdds = new Float32Array(0);  // NaN: never observed
    this.stamp = new Int32Array(0);      // the update that last touched a cell
    this.values = new Uint8Array(0);     // PGM values
    this.touched = new Int32Array(1024);
    this.touchedCount = 0;
    this.tick = 0;
    this.applied = 0;  // local frames [0, applied) are in the grid
    this.version = 0;  // bumped on every change
  }
  // The box of map.pgm once `frames` frames are mapped, from the whole store (map.pgm's box is
  // the run's, not the frame's: cells not reached yet are unknown in it).
  storeBox() {
    const a = this.store.bounds;
    const b = this.store.freeBounds;
    if (!a && !b) return null;
    if (!a || !b) return { ...(a || b) };
    return {
      minX: Math.min(a.minX, b.minX), minY: Math.min(a.minY, b.minY),
      maxX: Math.max(a.maxX, b.maxX), maxY: Math.max(a.maxY, b.maxY),
    };
  }
  // Makes the grid cover the store's box, keeping what was replayed.
  ensureBox() {
    const b = this.storeBox();
    if (!b) return;
    if (b.minX === this.minX && b.minY === this.minY &&
        b.maxX - b.minX + 1 === this.width && b.maxY - b.minY + 1 === this.height) return;
    const w = b.maxX - b.minX + 1;
    const h = b.maxY - b.minY + 1;
    const logOdds = new Float32Array(w * h).fill(NaN);
    const values = new Uint8Array(w * h).fill(PGM_UNKNOWN);
    for (let y = 0; y < this.height; y++) {
      const ny = y + this.minY - b.minY;
      const nx = this.minX - b.minX;
      logOdds.set(this.logOdds.subarray(y * this.width, (y + 1) * this.width), ny * w + nx);
      values.set(this.values.subarray((this.height - 1 - y) * this.width, (this.height - y) * this.width),
        (h - 1 - ny) * w + nx);
    }
    Object.assign(this, { minX: b.minX, minY: b.minY, width: w, height: h, logOdds, values });
    this.stamp = new Int32Array(w * h);
    this.tick = 0;
    this.version++;
  }
  // Cell (x, y)'s index in logOdds, -1 outside the box.
  index(x, y) {
    return boxIndex(this, x, y);
  }
  // The grid after local frames [0, frame] (inclusive); frame = -1: nothing observed. Forward
  // it applies the new frames only; back, it replays from frame 0 (docs/viewer.md gives the
  // times measured on a 2,000-frame run).
  showUpTo(frame) {
    const target = Math.max(0, Math.min(frame + 1, this.store.frameCount));
    this.ensureBox();
    if (target < this.applied) {
      this.logOdds.fill(NaN);
      this.values.fill(PGM_UNKNOWN);
      this.applied = 0;
      this.version++;
    }
    if (target === this.applied) return;
    const store = this.store;
    const xy = store.cellXY.data;
    const runs = store.freeRuns.data;
    const { logOdds, stamp, lo, hi } = this;
    this.touchedCount = 0;
    const pass = ++this.tick;  // cells touched in this call, to classify each once at the end
    // Each cell changes once per frame and hits win over misses (mapping/frame_cells.h): a
    // cell's stamp says it was updated in this frame. Frame k of this call stamps pass + k + 1.
    let update = pass;
    const apply = (i, delta) => {
      if (i < 0 || stamp[i] === update) return;
      if (stamp[i] <= pass) this.touch(i);
      stamp[i] = update;
      let l = logOdds[i];
      if (l !== l) l = 0;  // NaN: first observed
      l = Math.fround(l + delta);
      logOdds[i] = l < lo ? lo : l > hi ? hi : l;
    };
    for (let f = this.applied; f < target; f++) {
      update = ++this.tick;
      const [c0, c1] = store.frameCells(f);
      for (let c = c0; c < c1; c++) apply(this.index(xy[2 * c], xy[2 * c + 1]), this.hit);
      const free = store.frameFree(f);
      if (!free) continue;
      for (let r = free[0]; r < free[1]; r++) {
        const y = runs[3 * r];
        const x0 = runs[3 * r + 1];
        const n = runs[3 * r + 2];
        // The box holds every #free cell (storeBox), so a run never leaves its row.
        const row = this.index(x0, y);
        if (row < 0) continue;
        for (let k = 0; k < n; k++) apply(row + k, this.miss);
      }
    }
    this.applied = target;
    this.classifyTouched();
    this.version++;
  }
  touch(i) {
    if (this.touchedCount === this.touched.length) {
      const next = new Int32Array(2 * this.touched.length);
      next.set(this.touched);
      this.touched = next;
    }
    this.touched[this.touchedCount++] = i;
  }
  classifyTouched() {
    const { logOdds, values, width, height, touched } = this;
    for (let k = 0; k < this.touchedCount; k++) {
      const i = touched[k];
      const x = i % width;
      const y = (i - x) / width;
      values[(height - 1 - y) * width + x] = this.valueOf(logOdds[i]);
    }
  }
  valueOf(l) {
    if (l !== l) return PGM_UNKNOWN;
    const p = 1 / (1 + Math.exp(-l));
    return p > this.occupied ? PGM_OCCUPIED : p < this.free ? PGM_FREE : PGM_UNKNOWN;
  }
  // The PGM value of cell (x, y) at the frame shown (unknown outside the box).
  valueAt(x, y) {
    const i = this.index(x, y);
    if (i < 0) return PGM_UNKNOWN;
    const cx = x - this.minX;
    return this.values[(this.height - 1 - (y - this.minY)) * this.width + cx];
  }
}
