// The map's geometry, without the DOM: the screen transform (zoom and pan), the grid lines, and
// the raster of detections replayed up to a frame. Unit-tested in node (tests/browser/unit).

// World frame as in the thesis's figures: x to the right, y up, millimetres. The view is its
// centre in world mm and a scale in screen pixels per metre.
export class ViewTransform {
  constructor(widthPx = 800, heightPx = 600) {
    this.widthPx = widthPx;
    this.heightPx = heightPx;
    this.cxMm = 0;
    this.cyMm = 0;
    this.pxPerM = 40;
  }
  static MIN_PX_PER_M = 0.5;
  static MAX_PX_PER_M = 4000;

  resize(widthPx, heightPx) {
    this.widthPx = widthPx;
    this.heightPx = heightPx;
  }
  set(cxMm, cyMm, pxPerM) {
    this.cxMm = cxMm;
    this.cyMm = cyMm;
    this.pxPerM = clamp(pxPerM, ViewTransform.MIN_PX_PER_M, ViewTransform.MAX_PX_PER_M);
  }
  get pxPerMm() {
    return this.pxPerM / 1000;
  }
  toScreen(xMm, yMm) {
    const s = this.pxPerMm;
    return [this.widthPx / 2 + (xMm - this.cxMm) * s, this.heightPx / 2 - (yMm - this.cyMm) * s];
  }
  toWorld(sx, sy) {
    const s = this.pxPerMm;
    return [this.cxMm + (sx - this.widthPx / 2) / s, this.cyMm - (sy - this.heightPx / 2) / s];
  }
  // Zooms by `factor` keeping the world point under (sx, sy) where it is on the screen.
  zoomAt(sx, sy, factor) {
    const [wx, wy] = this.toWorld(sx, sy);
    const next = clamp(this.pxPerM * factor, ViewTransform.MIN_PX_PER_M, ViewTransform.MAX_PX_PER_M);
    this.pxPerM = next;
    const s = this.pxPerMm;
    this.cxMm = wx - (sx - this.widthPx / 2) / s;
    this.cyMm = wy + (sy - this.heightPx / 2) / s;
  }
  // Moves the map by (dx, dy) screen pixels.
  panBy(dx, dy) {
    const s = this.pxPerMm;
    this.cxMm -= dx / s;
    this.cyMm += dy / s;
  }
  // Shows the world rectangle (mm) whole, with `marginPx` around it.
  fit(minXMm, minYMm, maxXMm, maxYMm, marginPx = 30) {
    const w = Math.max(maxXMm - minXMm, 500);
    const h = Math.max(maxYMm - minYMm, 500);
    const sx = (this.widthPx - 2 * marginPx) / w;
    const sy = (this.heightPx - 2 * marginPx) / h;
    this.set((minXMm + maxXMm) / 2, (minYMm + maxYMm) / 2, Math.max(1e-6, Math.min(sx, sy)) * 1000);
  }
  // World rectangle on screen: [minX, minY, maxX, maxY] in mm.
  visibleWorld() {
    const [x0, y1] = this.toWorld(0, 0);
    const [x1, y0] = this.toWorld(this.widthPx, this.heightPx);
    return [x0, y0, x1, y1];
  }
}

export function clamp(v, lo, hi) {
  return Math.min(hi, Math.max(lo, v));
}

// Grid lines every metre, as in the thesis's figures; when zoomed far out, every 2, 5, 10, ...
// metres so that lines stay at least `minGapPx` apart. Returns the spacing in mm and the line
// positions (mm) in [lo, hi].
export function gridLines(loMm, hiMm, pxPerM, minGapPx = 12) {
  const steps = [1, 2, 5];
  let spacingM = 1;
  for (let k = 0; spacingM * pxPerM < minGapPx && k < 30; k++) {
    spacingM = steps[(k + 1) % 3] * 10 ** Math.floor((k + 1) / 3);
  }
  const spacing = spacingM * 1000;
  const lines = [];
  for (let v = Math.ceil(loMm / spacing) * spacing; v <= hiMm; v += spacing) lines.push(v);
  return { spacingMm: spacing, lines };
}

// Axis label of a world coordinate in metres, with as many decimals as the grid spacing needs
// (grid lines are at least a metre apart, so usually none: "0", "1", "-2").
export function axisLabel(mm, spacingMm = 1000) {
  const decimals = Math.max(0, Math.ceil(-Math.log10(spacingMm / 1000) - 1e-9));
  const text = (mm / 1000).toFixed(decimals);
  return Number(text) === 0 ? (0).toFixed(decimals) : text;
}

// The scale bar: the longest length of 1, 2 or 5 × 10^k metres that fits in `maxPx` screen
// pixels at this zoom. Returns {metres, px, label}.
export function scaleBar(pxPerM, maxPx = 120) {
  let metres = 10 ** Math.floor(Math.log10(maxPx / pxPerM));
  for (const step of [5, 2]) {
    if (step * metres * pxPerM <= maxPx) {
      metres *= step;
      break;
    }
  }
  // Powers of ten in floating point (0.1 · 5): round to the 1-2-5 value meant.
  metres = Number(metres.toPrecision(1));
  const label = metres >= 1000 ? `${metres / 1000} km` : metres >= 1 ? `${metres} m` :
    metres >= 0.01 ? `${Math.round(metres * 100)} cm` : `${Math.round(metres * 1000)} mm`;
  return { metres, px: metres * pxPerM, label };
}

// Colours of the map's layers, shared by the drawing and its legend (RGB 0-255).
export const LAYER_RGB = {
  occupied: [0, 0, 0],
  unknown: [205, 205, 205],
  // Free space is tinted blue so that it stands apart from the white background (map_server's
  // PGM has it at 254, nearly white).
  free: [220, 236, 254],
  detections: [0, 0, 0],
  path: [21, 80, 232],
  sonar: [230, 120, 0],
  gt: [31, 157, 58],
  fov: [255, 196, 0],
};

// How a map_server PGM value is drawn: its grey, except free cells (p <= free_thresh), which take
// the free tint at the same lightness ((v - 34, v - 18, v): 254 gives LAYER_RGB.free).
export function occupancyGreyRgba(v, negate = 0, freeThresh = 0.196) {
  const p = negate ? v / 255 : (255 - v) / 255;
  if (p <= freeThresh) return [Math.max(0, v - 34), Math.max(0, v - 18), v, 255];
  return [v, v, v, 255];
}

// The legend's rows for what a pane shows: `shown` names the layers drawn ({overlay, sonar
// (greys), sonarTinted, gt, detections, path, fov, robots: [{id, colour}]}, master: the overlay
// is a fleet's master map, which has no free cells). Each row is {label, kind: 'cell' | 'line' |
// 'wedge', rgb or colour (CSS)}.
export function legendEntries(shown) {
  const rows = [];
  const rgb = (name) => LAYER_RGB[name];
  const greys = (what) => {
    rows.push({ label: `${what}: occupied`, kind: 'cell', rgb: rgb('occupied') });
    if (!shown.master) rows.push({ label: `${what}: free`, kind: 'cell', rgb: rgb('free') });
    rows.push({ label: `${what}: unknown`, kind: 'cell', rgb: rgb('unknown') });
  };
  if (shown.overlay) greys(shown.master ? 'master map' : 'overlay');
  if (shown.sonar) greys('sonar');
  if (shown.sonarTinted) rows.push({ label: 'sonar: occupied', kind: 'cell', rgb: rgb('sonar') });
  if (shown.gt) rows.push({ label: 'ground truth: wall', kind: 'cell', rgb: rgb('gt') });
  if (shown.detections) rows.push({ label: 'detected (map.cd)', kind: 'cell', rgb: rgb('detections') });
  if (shown.path) rows.push({ label: 'robot path', kind: 'line', rgb: rgb('path') });
  if (shown.fov) rows.push({ label: 'camera field of view', kind: 'wedge', rgb: rgb('fov') });
  for (const r of shown.robots || []) rows.push({ label: `robot ${r.id}`, kind: 'cell', colour: r.colour });
  return rows;
}

// Grid cell of a world point (contracts.md: cell i covers [i·res, (i+1)·res)).
export function cellOf(xMm, yMm, resolutionMm) {
  return [Math.floor(xMm / resolutionMm), Math.floor(yMm / resolutionMm)];
}

// The index of cell (x, y) in a row-major raster of `box` ({minX, minY, width, height}, row 0 at
// minY), -1 outside it.
export function boxIndex(box, x, y) {
  const cx = x - box.minX;
  const cy = y - box.minY;
  if (cx < 0 || cy < 0 || cx >= box.width || cy >= box.height) return -1;
  return cy * box.width + cx;
}

// Detections replayed up to a frame: per cell the number of frames that hit it and its latest
// probability, plus an RGBA image (one pixel per cell, row 0 at the top) to draw scaled. Going
// forward only applies the new frames; going back replays from the start (half a million cells
// take a few milliseconds).
export class DetectionRaster {
  constructor(store) {
    this.store = store;
    this.reset();
  }
  reset() {
    this.minX = 0;
    this.minY = 0;
    this.width = 0;
    this.height = 0;
    this.hits = new Uint32Array(0);
    this.lastFrame = new Int32Array(0);
    this.prob = new Float32Array(0);
    this.rgba = new Uint8ClampedArray(0);
    this.applied = 0;  // local frames [0, applied) are in the raster
    this.version = 0;  // bumped on every change, so the page knows to redraw
  }
  // Makes the raster cover the store's bounds (with room to grow), keeping its contents.
  ensureBounds() {
    const b = this.store.bounds;
    if (!b) return;
    if (this.width > 0 && b.minX >= this.minX && b.minY >= this.minY &&
        b.maxX < this.minX + this.width && b.maxY < this.minY + this.height) return;
    // Grow with a margin so that a live map that grows cell by cell does not reallocate often.
    const margin = 32;
    const minX = Math.min(b.minX, this.width ? this.minX : b.minX) - margin;
    const minY = Math.min(b.minY, this.height ? this.minY : b.minY) - margin;
    const maxX = Math.max(b.maxX, this.width ? this.minX + this.width - 1 : b.maxX) + margin;
    const maxY = Math.max(b.maxY, this.height ? this.minY + this.height - 1 : b.maxY) + margin;
    const w = maxX - minX + 1;
    const h = maxY - minY + 1;
    const hits = new Uint32Array(w * h);
    const lastFrame = new Int32Array(w * h).fill(-1);
    const prob = new Float32Array(w * h);
    const rgba = new Uint8ClampedArray(w * h * 4);
    for (let y = 0; y < this.height; y++) {
      for (let x = 0; x < this.width; x++) {
        const src = y * this.width + x;
        if (!this.hits[src] && this.lastFrame[src] < 0) continue;
        const nx = x + this.minX - minX;
        const ny = y + this.minY - minY;
        const dst = ny * w + nx;
        hits[dst] = this.hits[src];
        lastFrame[dst] = this.lastFrame[src];
        prob[dst] = this.prob[src];
        const row = h - 1 - ny;
        rgba[4 * (row * w + nx) + 3] = this.hits[src] ? 255 : 0;
      }
    }
    Object.assign(this, { minX, minY, width: w, height: h, hits, lastFrame, prob, rgba });
    this.version++;
  }
  index(x, y) {
    return boxIndex(this, x, y);
  }
  // Shows local frames [0, frame] (inclusive); frame = -1 shows nothing.
  showUpTo(frame) {
    const target = Math.min(frame + 1, this.store.frameCount);
    if (target < this.applied) this.clearCells();
    this.ensureBounds();
    const store = this.store;
    const xy = store.cellXY.data;
    const p = store.cellP.data;
    for (let f = this.applied; f < target; f++) {
      const [c0, c1] = store.frameCells(f);
      for (let c = c0; c < c1; c++) {
        const i = this.index(xy[2 * c], xy[2 * c + 1]);
        // A cell hit by two objects of one frame counts once: hits are frames, as in the
        // detection grid of the mapping module.
        if (this.lastFrame[i] !== f) {
          this.lastFrame[i] = f;
          if (this.hits[i]++ === 0) {
            const cx = i % this.width;
            const row = this.height - 1 - ((i - cx) / this.width);
            this.rgba[4 * (row * this.width + cx) + 3] = 255;
          }
        }
        this.prob[i] = p[c];
      }
    }
    if (target !== this.applied) this.version++;
    this.applied = target;
  }
  clearCells() {
    this.hits.fill(0);
    this.lastFrame.fill(-1);
    this.prob.fill(0);
    this.rgba.fill(0);
    this.applied = 0;
    this.version++;
  }
  // {hits, probability} of a cell at the frame shown (hits 0: never detected so far).
  cellInfo(x, y) {
    const i = this.index(x, y);
    if (i < 0 || !this.hits[i]) return { hits: 0, probability: null };
    return { hits: this.hits[i], probability: this.prob[i] };
  }
}

// The view in the page's URL (its hash), so that a link shows the same map:
// `#frame=47&x=1200&y=-300&zoom=80&layers=detections,path,overlay&compare=side`. frame is the
// frame number shown (left out: the last, following new frames), x and y the centre in mm, zoom
// the screen pixels per metre, layers the layers switched on (a fleet master's robots as
// `robot:ID`), compare `side` for the sonar map side by side, live `0` for a live run's map as
// map.cd had it at load, without the event stream (for headless screenshots: an open stream
// keeps virtual time from advancing). Every key is optional; values that do not parse are
// ignored.
export function parseViewHash(hash) {
  const out = {};
  // Split by hand, not with URLSearchParams: layer names are decoded after the list is split at
  // its commas, so that a robot id with a comma (encoded) stays one name.
  const raw = new Map();
  for (const part of String(hash || '').replace(/^#/, '').split('&')) {
    const eq = part.indexOf('=');
    if (eq > 0) raw.set(part.slice(0, eq), part.slice(eq + 1));
  }
  const decode = (v) => {
    try {
      return decodeURIComponent(v.replace(/\+/g, ' '));
    } catch {
      return null;
    }
  };
  const params = { get: (key) => (raw.has(key) ? decode(raw.get(key)) : null), has: (key) => raw.has(key) };
  const number = (key) => {
    const v = params.get(key);
    if (v === null || v.trim() === '') return undefined;
    const x = Number(v);
    return Number.isFinite(x) ? x : undefined;
  };
  const frame = number('frame');
  if (Number.isInteger(frame) && frame >= 0) out.frame = frame;
  const x = number('x');
  const y = number('y');
  const zoom = number('zoom');
  if (x !== undefined && y !== undefined && zoom > 0) Object.assign(out, { x, y, zoom });
  if (params.has('layers')) {
    out.layers = new Set(raw.get('layers').split(',').map(decode).filter((s) => s));
  }
  if (params.get('compare') === 'side' || params.get('compare') === 'overlay') out.compare = params.get('compare');
  if (params.get('live') === '0') out.live = false;
  return out;
}

// The hash for a view ({frame (null: the last), x, y, zoom, layers: [names], compare}); x and y
// are rounded to the mm, zoom to 4 significant digits.
export function formatViewHash({ frame = null, x, y, zoom, layers = [], compare = 'overlay', live = true }) {
  const parts = [];
  if (frame !== null && frame !== undefined) parts.push(`frame=${frame}`);
  const mm = (v) => String(Math.round(v) || 0);
  parts.push(`x=${mm(x)}`, `y=${mm(y)}`, `zoom=${Number(zoom.toPrecision(4))}`);
  parts.push(`layers=${layers.map((name) => encodeURIComponent(name).replace(/%3A/gi, ':')).join(',')}`);
  if (compare === 'side') parts.push('compare=side');
  if (live === false) parts.push('live=0');
  return `#${parts.join('&')}`;
}

// The camera's field of view from summary.json: its `fov` (docs/formats.md#summaryjson), or for
// runs written before it, the keys of its settings (docs/viewer.md lists them).
export function fieldOfViewOf(summary) {
  const f = summary && summary.fov;
  if (f && f.hfov_deg > 0 && f.hfov_deg < 180 && Number.isFinite(f.mount_yaw_deg)) {
    return { mount_yaw_deg: f.mount_yaw_deg, hfov_deg: f.hfov_deg, range_mm: f.range_mm > 0 ? f.range_mm : null };
  }
  return fovFromSettings(summary && summary.settings);
}

// The field of view from the settings of a run written before summary.json had `fov`.
export function fovFromSettings(settings) {
  if (!settings || typeof settings !== 'object') return null;
  const at = (path) => path.split('.').reduce((o, k) => (o && typeof o === 'object' ? o[k] : undefined), settings);
  const num = (...paths) => {
    for (const p of paths) {
      const v = at(p);
      if (typeof v === 'number' && Number.isFinite(v)) return v;
    }
    return undefined;
  };
  const yaw = num('mount.yaw_deg', 'camera.mount.yaw_deg', 'mount.yaw');
  let hfov = num('camera.hfov_deg', 'camera.fov_deg');
  if (hfov === undefined) {
    const fx = num('camera.fx', 'camera.fx_px');
    const width = num('camera.width', 'camera.image_width', 'camera.width_px');
    if (fx > 0 && width > 0) hfov = (2 * Math.atan(width / (2 * fx)) * 180) / Math.PI;
  }
  if (yaw === undefined || !(hfov > 0 && hfov < 180)) return null;
  const range = num('distance.max_range_mm', 'mapping.max_range_mm', 'grid.max_range_mm');
  return { mount_yaw_deg: yaw, hfov_deg: hfov, range_mm: range > 0 ? range : null };
}
