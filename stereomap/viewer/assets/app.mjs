// The map viewer page: loads a run folder served by `stereomap view` (or `run --serve`) and draws
// it in the style of the thesis's figures 4.1 and 4.2: grid lines every metre, axes in metres,
// robot path in blue, detected cells in black, optional layers under them, a legend of what is
// drawn and a scale bar. Served by
// `master --serve`, it shows the master map and a layer per robot instead (see "Fleet master").

import { FrameStore, CdFormatError, readCdStream } from './cd.mjs';
import { parseMapYaml, parsePgm, PlacedMap, MapFormatError } from './rosmap.mjs';
import {
  ViewTransform, DetectionRaster, gridLines, axisLabel, cellOf, scaleBar, legendEntries, occupancyGreyRgba,
  parseViewHash, formatViewHash,
  fieldOfViewOf,
} from './view.mjs';
import { LiveClient } from './live.mjs';
import { OverlayReplay, overlaySettings } from './overlay.mjs';
import { parseThumbnailIndex, ThumbnailIndexError, ThumbnailPanel } from './thumbs.mjs';

const $ = (id) => document.getElementById(id);

const COLORS = {
  background: '#ffffff',
  grid: '#d6d6d6',
  axis: '#9a9a9a',
  label: '#555555',
  path: '#1550e8',
  fovFill: 'rgba(255, 196, 0, 0.22)',
  fovLine: 'rgba(190, 140, 0, 0.9)',
};

const state = {
  info: { live: false, run: '' },
  store: new FrameStore(),
  raster: null,
  resolutionMm: 100,
  frame: -1,          // local frame shown (slider), -1 = none
  follow: true,       // the slider stays on the newest frame as frames arrive
  maps: {},           // overlay / sonar / gt: {placed, canvas}
  replay: null,       // the overlay replayed from map.cd (overlayLayer)
  fovFromSummary: null,
  fovFromLive: null,
  summary: null,
  compare: 'overlay',
  view: new ViewTransform(),
  fitted: false,
  userMoved: false,   // the user zoomed or panned: no more automatic fitting
  playing: false,
  renderQueued: false,
  main: null,         // the run's own layer: {store, raster, pose: null, colour: null, canvas, version}
  robots: new Map(),  // a fleet master's robots: id -> layer (see robotLayer)
  mapVersion: -1,     // the master map's version last loaded (RobotLayers::json)
  loading: null,      // progress of map.cd
  live: null,
  cdMissing: false,
  loadGeneration: 0,
  lastLegend: {},     // canvas id -> the legend's rows as drawn (drawLegend)
  lastScaleBar: null,
  wanted: {},         // the view asked for by the URL's hash (parseViewHash), applied as it loads
  hashLive: false,    // the hash follows the view (once the asked-for view was applied)
  thumbs: null,       // a finished run's saved thumbnails (ThumbnailPanel), null without them
};
state.raster = new DetectionRaster(state.store);
state.main = { store: state.store, raster: state.raster, pose: null, colour: null, canvas: null, version: -1 };

const readyHandlers = {};
const ready = new Promise((resolve) => {
  readyHandlers.resolve = resolve;
});

// ---------------------------------------------------------------------------------------------
// Loading

// How long the page waits for a server's answer (its headers; a body may then take longer).
export const FETCH_TIMEOUT_MS = 20000;

class FetchTimeout extends Error {}
class HttpError extends Error {}

// fetch() that gives up when no answer came within FETCH_TIMEOUT_MS, with a FetchTimeout.
async function fetchWithTimeout(url) {
  const controller = new AbortController();
  let timedOut = false;
  // window.stereomapFetchTimeoutMs: the browser tests' shorter wait.
  const timeoutMs = window.stereomapFetchTimeoutMs || FETCH_TIMEOUT_MS;
  const timer = setTimeout(() => {
    timedOut = true;
    controller.abort();
  }, timeoutMs);
  try {
    return await fetch(url, { cache: 'no-store', signal: controller.signal });
  } catch (e) {
    if (timedOut) throw new FetchTimeout(`no answer within ${timeoutMs / 1000} s`);
    throw e;
  } finally {
    clearTimeout(timer);
  }
}

// What went wrong with a fetch, for a message: a timeout, an HTTP status, or the network.
function fetchFailure(e) {
  if (e instanceof FetchTimeout) return `timed out (${e.message})`;
  if (e instanceof HttpError) return `answered ${e.message}`;
  if (e instanceof SyntaxError) return `is not valid JSON (${e.message})`;
  if (e instanceof TypeError) return `could not be fetched (${e.message}: the server stopped or the network failed)`;
  return e.message;
}

// The file's contents, null when the server says it does not exist (404); throws otherwise.
async function fetchOk(url, kind = 'text') {
  const response = await fetchWithTimeout(url);
  if (response.status === 404) return null;
  if (!response.ok) throw new HttpError(`HTTP ${response.status}`);
  return kind === 'json' ? response.json() : kind === 'buffer' ? response.arrayBuffer() : response.text();
}

function message(text, level = 'warning') {
  const p = document.createElement('p');
  p.className = level;
  p.textContent = text;
  $('messages').appendChild(p);
}

// A map_server pair: the YAML, then the PGM it names (relative to the YAML's folder).
async function loadPlacedMap(yamlPath) {
  const yamlText = await fetchOk(`/run/${yamlPath}`);
  if (yamlText === null) return null;
  const yaml = parseMapYaml(yamlText, yamlPath);
  const folder = yamlPath.includes('/') ? yamlPath.slice(0, yamlPath.lastIndexOf('/') + 1) : '';
  const pgmPath = folder + yaml.image;
  const buffer = await fetchOk(`/run/${pgmPath}`, 'buffer');
  if (buffer === null) throw new Error(`${yamlPath} names ${yaml.image}, which is not in the run folder`);
  return new PlacedMap(yaml, parsePgm(buffer, pgmPath));
}

// Each raster layer becomes an offscreen canvas once, one pixel per map cell, coloured for its
// role: greys for the overlay, orange for the sonar over the vision map (grey when side by side),
// green for the ground truth's walls.
function rasterCanvas(placed, colour) {
  const { width, height, data } = placed.pgm;
  const canvas = document.createElement('canvas');
  canvas.width = width;
  canvas.height = height;
  const ctx = canvas.getContext('2d');
  const image = ctx.createImageData(width, height);
  const px = image.data;
  for (let i = 0; i < width * height; i++) {
    const [r, g, b, a] = colour(data[i]);
    px[4 * i] = r;
    px[4 * i + 1] = g;
    px[4 * i + 2] = b;
    px[4 * i + 3] = a;
  }
  ctx.putImageData(image, 0, 0);
  return canvas;
}

// The PGM's greys, free cells tinted (view.mjs occupancyGreyRgba), by the map's own YAML.
const greysOf = (yaml) => (v) => occupancyGreyRgba(v, yaml.negate, yaml.free_thresh);

function occupancyTint(rgb, yaml, minP) {
  return (v) => {
    const p = PlacedMap.probability(v, yaml.negate);
    if (p <= minP) return [0, 0, 0, 0];
    return [rgb[0], rgb[1], rgb[2], Math.round(255 * Math.min(1, p))];
  };
}

async function loadLayers() {
  const specs = [
    ['overlay', 'map.yaml'],
    ['sonar', 'sonar.yaml'],
    ['gt', 'gt/map.yaml'],
  ];
  await Promise.all(specs.map(async ([name, path]) => {
    try {
      const placed = await loadPlacedMap(path);
      if (!placed) {
        delete state.maps[name];
        return;
      }
      const entry = { placed, canvas: rasterCanvas(placed, greysOf(placed.yaml)) };
      if (name === 'sonar') {
        entry.tinted = rasterCanvas(placed, occupancyTint([230, 120, 0], placed.yaml, 0.5));
      }
      if (name === 'gt') {
        entry.canvas = rasterCanvas(placed, occupancyTint([31, 157, 58], placed.yaml,
          placed.yaml.occupied_thresh));
      }
      state.maps[name] = entry;
    } catch (e) {
      message(e instanceof MapFormatError ? `${path}: ${e.message}` : `${path} ${fetchFailure(e)}`, 'error');
    }
  }));
}

async function loadSummary() {
  state.summaryError = null;
  try {
    state.summary = await fetchOk('/run/summary.json', 'json');
  } catch (e) {
    // Not "no summary.json": the file may well be there.
    state.summaryError = `summary.json ${fetchFailure(e)}`;
    message(state.summaryError, 'error');
    state.summary = null;
  }
  state.fovFromSummary = state.summary ? fieldOfViewOf(state.summary) : null;
  renderSummary();
}

// Streams a .cd file through the Worker into `store`; resolves with the Worker's last message
// ({type: 'done' | 'missing' | 'error', …}, or {type: 'stale'} once `stale()` says a newer load
// began). `onBatch(message)` follows each batch.
// The page fetches the file; a file of up to PAGE_PARSE_MAX_BYTES is parsed here, a longer one
// (or one of unknown length) in a Worker, to which the page hands the body (a transferable
// ReadableStream). Why not always the Worker: headless Chromium's virtual time
// (`chromium --headless --screenshot --virtual-time-budget=…`, how pages are captured for
// reports) waits for the page's network requests and timers, not for a Worker; with nothing
// pending on the page, the whole budget ran out in a few real milliseconds while the Worker was
// still starting, and the screenshot showed "reading map.cd: 0 frames". Parsed here, reading the
// body is a pending request until the last frame.
async function readCd(url, name, store, stale, onBatch) {
  let response;
  try {
    response = await fetchWithTimeout(url);
  } catch (e) {
    return { type: 'error', message: `${name}: ${fetchFailure(e)}` };
  }
  if (response.status === 404) return { type: 'missing' };
  if (!response.ok) return { type: 'error', message: `${name}: HTTP ${response.status}` };
  if (stale()) return { type: 'stale' };
  const total = Number(response.headers.get('Content-Length')) || 0;
  if (total > 0 && total <= PAGE_PARSE_MAX_BYTES) {
    return parseCdOnPage(response.body, name, total, store, stale, onBatch);
  }
  return new Promise((resolve) => {
    const worker = new Worker('/cd_worker.mjs', { type: 'module' });
    let first = true;
    worker.onmessage = (e) => {
      if (stale()) {
        worker.terminate();
        resolve({ type: 'stale' });
        return;
      }
      const m = e.data;
      if (m.resolutionMm) state.resolutionMm = m.resolutionMm;
      if (m.type === 'batch') {
        if (first && m.total) store.reserveForBytes(m.total);
        first = false;
        store.appendBatch(m.batch);
        onBatch(m);
        return;
      }
      worker.terminate();
      resolve(m);
    };
    worker.onerror = (e) => {
      worker.terminate();
      resolve({ type: 'error', message: `${name}: ${e.message || 'the reader failed'}` });
    };
    worker.postMessage({ body: response.body, total, name }, [response.body]);
  });
}

// Up to 4 MB (≈ 3,500 frames of 1.2 KB) a chunk of the network (64 KB) takes a millisecond or
// two to parse: the page stays responsive without a Worker.
const PAGE_PARSE_MAX_BYTES = 4 * 1024 * 1024;

// readCd's page-thread path: the Worker's messages, made here.
async function parseCdOnPage(body, name, total, store, stale, onBatch) {
  store.reserveForBytes(total);
  try {
    const end = await readCdStream(body, {
      name,
      batchBytes: 512 * 1024,
      onBatch: (batch, bytes, resolutionMm) => {
        if (stale()) throw new StaleLoad();
        if (resolutionMm) state.resolutionMm = resolutionMm;
        store.appendBatch(batch);
        onBatch({ type: 'batch', bytes, total });
      },
    });
    if (stale()) return { type: 'stale' };
    if (end.resolutionMm) state.resolutionMm = end.resolutionMm;
    return { type: 'done', ...end };
  } catch (e) {
    if (e instanceof StaleLoad) return { type: 'stale' };
    return { type: 'error', message: e instanceof CdFormatError ? e.message : `${name}: ${e.message || e}` };
  }
}

class StaleLoad extends Error {}

// Streams map.cd through readCd; resolves when the file is read (or missing).
async function loadCd() {
  const generation = ++state.loadGeneration;
  state.store.clear();
  state.raster.reset();
  state.replay = null;
  state.main.version = -1;  // the raster's versions start again
  state.frame = -1;
  state.follow = true;
  state.cdMissing = false;
  const started = performance.now();
  state.loadStartedAt = started;
  state.loading = { bytes: 0, total: 0 };
  showProgress();
  const end = await readCd('/run/map.cd', 'map.cd', state.store,
    () => generation !== state.loadGeneration, (m) => {
      state.loading = { bytes: m.bytes, total: m.total };
      framesChanged();
      showProgress();
    });
  if (end.type === 'stale') return;
  state.loading = null;
  showProgress();
  if (end.type === 'missing') {
    state.cdMissing = true;
  } else if (end.type === 'error') {
    message(end.message, 'error');
  } else if (end.type === 'done' && end.truncated) {
    message(end.message, 'warning');
  }
  state.lastLoadMs = performance.now() - started;
  framesChanged();
}

function showProgress() {
  const box = $('progress');
  if (!state.loading) {
    box.hidden = true;
    return;
  }
  box.hidden = false;
  const { bytes, total } = state.loading;
  const share = total > 0 ? Math.min(1, bytes / total) : 0;
  $('progress-bar').style.width = `${(100 * share).toFixed(1)}%`;
  const mb = (b) => (b / 1e6).toFixed(1);
  $('progress-text').textContent = total > 0 ?
    `reading map.cd: ${mb(bytes)} of ${mb(total)} MB, ${state.store.frameCount} frames` :
    `reading map.cd: ${state.store.frameCount} frames`;
}

// ---------------------------------------------------------------------------------------------
// Live mode

function startLive(fromSeq) {
  $('live-section').hidden = false;
  if (!state.live) {
    state.live = new LiveClient({
      onHello: (hello) => {
        state.resolutionMm = hello.resolution_mm || state.resolutionMm;
        if (hello.fov) state.fovFromLive = hello.fov;
        if (hello.images > 0) loadLiveImages(hello.images);
        if (hello.closed && hello.next_seq <= state.store.endFrame) setStatus('finished');
        updateLayerRows();
        requestRender();
      },
      onFrames: (batch) => {
        if (!state.store.appendBatch(batch)) {
          // A gap: frames were lost between map.cd and the stream; start over from map.cd.
          resync();
          return;
        }
        framesChanged();
      },
      onImages: (version) => loadLiveImages(version),
      onFov: (fov) => {
        state.fovFromLive = fov;
        updateLayerRows();
        requestRender();
      },
      onResync: () => resync(),
      onEnd: (end) => {
        setStatus('finished', `run finished: ${end.frames} frames`);
        // The run writes its final maps and summary when it ends.
        setTimeout(async () => {
          await Promise.all([loadLayers(), loadSummary()]);
          updateLayerRows();
          requestRender();
        }, 500);
      },
      onState: (text) => setStatus(text),
    });
  }
  state.live.start(fromSeq);
}

let resyncing = false;
async function resync() {
  if (resyncing) return;
  resyncing = true;
  state.live.stop();
  await loadCd();
  resyncing = false;
  // The last frame of map.cd may have been read while it was being written: ask for it again,
  // the store keeps only its missing objects.
  startLive(state.cdMissing ? null : Math.max(0, state.store.endFrame - 1));
}

const liveImages = {
  left: { el: 'live-left', url: '/live/left.png', want: 0, loading: false },
  disparity: { el: 'live-disparity', url: '/live/disparity.png', want: 0, loading: false },
};

// Fetches the newest image when the previous one has loaded: a slow page skips versions instead
// of queueing them.
function loadLiveImages(version) {
  for (const img of Object.values(liveImages)) {
    img.want = version;
    pumpImage(img);
  }
}

function pumpImage(img) {
  const el = $(img.el);
  if (img.loading || Number(el.dataset.version || 0) >= img.want) return;
  img.loading = true;
  const version = img.want;
  const done = (ok) => {
    img.loading = false;
    if (ok) el.dataset.version = String(version);
    if (ok && version < img.want) setTimeout(() => pumpImage(img), 100);
  };
  el.onload = () => done(true);
  el.onerror = () => done(false);  // no image yet (404) is normal early in a run
  el.src = `${img.url}?v=${version}`;
}

function setStatus(kind, text) {
  const badge = $('status');
  badge.hidden = false;
  badge.className = `badge ${kind === 'live' ? 'live' : kind === 'finished' ? 'finished' : ''}`;
  badge.textContent = text || kind;
}

// ---------------------------------------------------------------------------------------------
// Fleet master (`stereomap master --serve`): the master map (map.yaml, in the overlay's place)
// and a layer per robot, its frames from robots/ID/map.cd and then the live channel, placed in
// the fleet frame by its fleet pose. /api/robots lists the robots, with the channel's next
// sequence number at that moment: every frame before it is in its robot's map.cd.

const ROBOT_COLOURS = ['#d62728', '#2ca02c', '#9467bd', '#ff7f0e', '#17becf', '#8c564b', '#e377c2', '#bcbd22'];
// How often the page asks for the list again (robots' fleet poses, a new master map).
const FLEET_POLL_MS = 2000;

// A robot's colour from its id, so that it keeps it across reloads and as robots join.
export function robotColour(id) {
  let h = 0;
  for (const ch of id) h = (h * 31 + ch.codePointAt(0)) >>> 0;
  return ROBOT_COLOURS[h % ROBOT_COLOURS.length];
}

// The robot's layer, made with its row in the layer list the first time it is named.
function robotLayer(id) {
  let layer = state.robots.get(id);
  if (layer) return layer;
  const store = new FrameStore();
  layer = { id, store, raster: new DetectionRaster(store), pose: null, colour: robotColour(id),
    canvas: null, version: -1 };
  const row = document.createElement('label');
  row.id = `row-robot-${id}`;
  row.dataset.robot = id;
  layer.checkbox = document.createElement('input');
  layer.checkbox.type = 'checkbox';
  layer.checkbox.id = `layer-robot-${id}`;
  layer.checkbox.checked = state.wanted.layers ? state.wanted.layers.has(`robot:${id}`) : true;
  layer.checkbox.addEventListener('change', requestRender);
  const swatch = document.createElement('span');
  swatch.className = 'swatch';
  swatch.style.background = layer.colour;
  layer.count = document.createElement('span');
  layer.count.className = 'note';
  row.append(layer.checkbox, swatch, `robot ${id} `, layer.count);
  const rows = $('robot-rows');
  rows.insertBefore(row, [...rows.children].find((r) => r.dataset.robot > id) || null);
  rows.hidden = false;
  state.robots.set(id, layer);
  return layer;
}

function robotsChanged() {
  for (const r of state.robots.values()) {
    r.count.textContent = `${r.store.frameCount} frames${r.pose ? '' : ' (no fleet pose yet)'}`;
  }
  if (!state.fitted && contentBounds()) fitView();
  updateLayerRows();
  updateFrameLabel();
  requestRender();
}

// /api/robots: makes a layer for each robot listed and takes their fleet poses.
async function fetchRobots() {
  const list = await fetchOk('/api/robots', 'json');
  if (!list) return null;
  state.resolutionMm = list.resolution_mm || state.resolutionMm;
  for (const r of list.robots) {
    const layer = robotLayer(r.id);
    if (r.fleet_pose) layer.pose = r.fleet_pose;
  }
  return list;
}

// The list, then every robot's map.cd (four at a time); resolves with the sequence number the
// live stream must start from, or null without a list.
async function loadFleet() {
  const generation = ++state.loadGeneration;
  let list = null;
  try {
    list = await fetchRobots();
  } catch (e) {
    message(`/api/robots ${fetchFailure(e)}`, 'error');
  }
  if (!list) return null;
  if (state.mapVersion < 0) state.mapVersion = list.map_version;
  const queue = [...list.robots];
  const loadOne = async () => {
    for (let r = queue.shift(); r; r = queue.shift()) {
      const layer = robotLayer(r.id);
      layer.store.clear();
      layer.raster.reset();
      layer.version = -1;  // the raster's versions start again
      const end = await readCd(`/run/${r.cd}`, r.cd, layer.store,
        () => generation !== state.loadGeneration, () => robotsChanged());
      // A truncated end is the frame the master is writing: the stream sends it again.
      if (end.type === 'error') message(end.message, 'error');
    }
  };
  await Promise.all([0, 1, 2, 3].map(loadOne));
  robotsChanged();
  return generation === state.loadGeneration ? list.live_next_seq : null;
}

function startFleetLive(fromSeq) {
  if (!state.live) {
    state.live = new LiveClient({
      onHello: (hello) => {
        state.resolutionMm = hello.resolution_mm || state.resolutionMm;
      },
      onFrames: (batch, robot) => {
        if (resyncing) return;
        const layer = robotLayer(robot);
        // A robot's frames join its map.cd by their index there; a gap (or a new robot not
        // starting at frame 0) means frames were missed: start over.
        const joins = layer.store.frameCount > 0 || batch.recFrame[0] === 0;
        if (!joins || !layer.store.appendBatch(batch)) {
          fleetResync();
          return;
        }
        if (!layer.pose) pollFleet();
        robotsChanged();
      },
      onImages: () => {},
      onFov: () => {},
      onResync: () => fleetResync(),
      onEnd: (end) => {
        state.fleetEnded = true;
        setStatus('finished', `master stopped: ${end.frames} frames`);
      },
      onState: (text) => setStatus(text),
    });
  }
  state.live.start(fromSeq);
}

async function fleetResync() {
  if (resyncing) return;
  resyncing = true;
  state.live.stop();
  const next = await loadFleet();
  resyncing = false;
  if (next !== null) startFleetLive(next);
}

// New fleet poses and robots from the list; the master map again when it was rewritten.
let polling = false;
async function pollFleet() {
  if (polling || resyncing || state.fleetEnded) return;
  polling = true;
  try {
    const list = await fetchRobots();
    if (list && list.map_version !== state.mapVersion) {
      state.mapVersion = list.map_version;
      await Promise.all([loadLayers(), loadMasterSummary()]);
    }
  } catch (e) {
    // The master may be stopping; the next poll or the stream's state says more.
  }
  polling = false;
  robotsChanged();
}

async function loadMasterSummary() {
  let stats = null;
  try {
    stats = await fetchOk('/run/master.json', 'json');
  } catch (e) {
    message(`master.json ${fetchFailure(e)}`, 'error');
  }
  const box = $('summary');
  if (!stats) {
    box.className = 'note';
    box.textContent = 'No master.json yet (the master writes it at its first checkpoint).';
    return;
  }
  box.className = '';
  box.textContent = '';
  const table = document.createElement('table');
  const latency = stats.latency_ms || {};
  for (const [name, value, unit] of [
    ['robots', Object.keys(stats.robots || {}).length, ''],
    ['frames', stats.frames, ''],
    ['missing', stats.missing, 'frames'],
    ['duplicates', stats.duplicates, 'dropped'],
    ['malformed', stats.malformed, 'messages'],
    ['latency p50', latency.p50, 'ms'],
    ['latency p99', latency.p99, 'ms'],
  ]) {
    if (typeof value !== 'number') continue;
    const tr = table.insertRow();
    tr.insertCell().textContent = name;
    const td = tr.insertCell();
    td.className = 'num';
    td.textContent = formatNumber(value);
    tr.insertCell().textContent = unit;
  }
  box.appendChild(table);
}

async function mainMaster() {
  $('label-overlay').textContent = 'master map (map.pgm)';
  $('layer-overlay').checked = !state.wanted.layers || state.wanted.layers.has('overlay');
  $('summary-title').textContent = 'Master';
  const next = await loadFleet();
  await Promise.all([loadLayers(), loadMasterSummary()]);
  updateLayerRows();
  robotsChanged();
  if (!state.userMoved) fitView();
  if (state.info.live && state.wanted.live === false) {
    setStatus('', 'not following the master (live=0 in the URL)');
  } else if (state.info.live && next !== null) {
    setStatus('connecting');
    startFleetLive(next);
    setInterval(pollFleet, FLEET_POLL_MS);
  }
  render();
}

// ---------------------------------------------------------------------------------------------
// Frames, slider, play

function framesChanged() {
  const n = state.store.frameCount;
  const slider = $('frame');
  slider.max = String(Math.max(0, n - 1));
  slider.disabled = n === 0;
  $('play').disabled = n === 0;
  if (state.follow || state.frame >= n) state.frame = n - 1;
  slider.value = String(Math.max(0, state.frame));
  if (!state.fitted && state.store.bounds) fitView();
  updateLayerRows();
  updateFrameLabel();
  requestRender();
}

function setFrame(frame) {
  const n = state.store.frameCount;
  state.frame = Math.max(-1, Math.min(n - 1, frame));
  state.follow = state.frame === n - 1;
  $('frame').value = String(Math.max(0, state.frame));
  updateFrameLabel();
  if (state.thumbs) state.thumbs.show(state.store.baseFrame + state.frame);
  requestRender();
}

// A finished run's saved thumbnails follow the slider; a live page shows the live images instead
// (a summary.json there may be an earlier run's).
function setUpThumbnails() {
  let index = null;
  try {
    index = parseThumbnailIndex(state.summary ? state.summary.thumbnails : undefined);
  } catch (e) {
    if (!(e instanceof ThumbnailIndexError)) throw e;
    message(e.message, 'warning');
  }
  if (!index || index.frames === 0 || state.info.live) return;
  const every = index.every > 1 ? ` (saved every ${index.every} frames)` : '';
  state.thumbs = new ThumbnailPanel(index, { left: 'thumb-left', disparity: 'thumb-disparity' }, {
    onShown: (frame) => { $('thumbs-frame').textContent = `frame ${frame}${every}`; },
    onError: (url) => message(`${url}: the thumbnail did not load`, 'warning'),
  });
  $('thumbs-section').hidden = false;
}

function updateFrameLabel() {
  const n = state.store.frameCount;
  const label = $('frame-label');
  if (state.info.master) {
    let frames = 0;
    for (const r of state.robots.values()) frames += r.store.frameCount;
    label.textContent = `${state.robots.size} robots, ${frames} frames`;
    return;
  }
  if (n === 0) {
    label.textContent = state.cdMissing && !state.info.live ? 'no map.cd' : 'no frames';
    return;
  }
  const first = state.store.baseFrame;
  label.textContent = `frame ${first + state.frame} / ${first + n - 1}`;
}

let playTimer = null;
function togglePlay(on = !state.playing) {
  state.playing = on;
  $('play').innerHTML = on ? '&#10074;&#10074;' : '&#9654;';
  $('play').setAttribute('aria-label', on ? 'pause' : 'play');
  if (playTimer) cancelAnimationFrame(playTimer);
  playTimer = null;
  if (!on) return;
  if (state.frame >= state.store.frameCount - 1) setFrame(0);
  let last = performance.now();
  let carry = 0;
  const step = (now) => {
    if (!state.playing) return;
    const fps = Number($('speed').value);
    carry += ((now - last) / 1000) * fps;
    last = now;
    const advance = Math.floor(carry);
    carry -= advance;
    if (advance > 0) setFrame(state.frame + advance);
    if (state.frame >= state.store.frameCount - 1 && !state.info.live) {
      togglePlay(false);
      return;
    }
    playTimer = requestAnimationFrame(step);
  };
  playTimer = requestAnimationFrame(step);
}

// ---------------------------------------------------------------------------------------------
// Layers

function currentFov() {
  return state.fovFromLive || state.fovFromSummary;
}

function updateLayerRows() {
  const hasCd = state.store.frameCount > 0 || [...state.robots.values()].some((r) => r.store.frameCount > 0);
  const rows = {
    'row-detections': hasCd,
    'row-path': hasCd,
    // Without replaying: this runs for every batch while map.cd loads.
    'row-overlay': !!state.maps.overlay || !!replayModel(),
    'row-sonar': !!state.maps.sonar,
    'row-gt': !!state.maps.gt,
    'row-fov': hasCd && !!currentFov(),
  };
  let any = false;
  for (const [id, present] of Object.entries(rows)) {
    $(id).hidden = !present;
    any ||= present;
  }
  $('no-layers').hidden = any;
  if (!state.info.master) {
    $('label-overlay').textContent = state.maps.overlay && !replayModel() ?
      'probabilistic overlay (map.pgm: the final map)' : 'probabilistic overlay (at the frame shown)';
  }
  $('compare-section').hidden = !state.maps.sonar;
  if (!state.maps.sonar && state.compare === 'side') setCompare('overlay');
}

function layerOn(name) {
  const row = $(`row-${name}`);
  return !row.hidden && $(`layer-${name}`).checked;
}

function setCompare(mode) {
  state.compare = mode;
  $(`compare-${mode}`).checked = true;
  const side = mode === 'side';
  $('pane-sonar').hidden = !side;
  $('title-main').hidden = !side;
  // Side by side shows the sonar map in its own pane, so the overlay checkbox does not apply.
  resizeCanvases();
  requestRender();
}

// ---------------------------------------------------------------------------------------------
// Drawing

// While map.cd loads, new frames arrive many times a second; drawing the map for each batch
// would keep the page's thread busy, so then it is redrawn at most this often.
const LOADING_RENDER_MS = 250;
let lastRender = 0;

function requestRender() {
  if (state.renderQueued) return;
  state.renderQueued = true;
  const wait = state.loading ? Math.max(0, LOADING_RENDER_MS - (performance.now() - lastRender)) : 0;
  const go = () => requestAnimationFrame(() => {
    state.renderQueued = false;
    render();
  });
  if (wait > 0) setTimeout(go, wait);
  else go();
}

function resizeCanvases() {
  const main = $('map');
  const rect = main.getBoundingClientRect();
  const dpr = window.devicePixelRatio || 1;
  let cleared = false;
  for (const canvas of [$('map'), $('map-sonar')]) {
    const r = canvas.getBoundingClientRect();
    if (r.width === 0) continue;
    const w = Math.round(r.width * dpr);
    const h = Math.round(r.height * dpr);
    // Setting a canvas's size clears it, even to the same size: only when it changed, and then
    // it must be drawn again (the ResizeObserver's first call comes after the first drawing,
    // which left a blank map in a headless screenshot).
    if (canvas.width === w && canvas.height === h) continue;
    canvas.width = w;
    canvas.height = h;
    cleared = true;
  }
  const oldW = state.view.widthPx;
  const oldH = state.view.heightPx;
  state.view.resize(rect.width, rect.height);
  if (!state.fitted && state.store.bounds) fitView();
  // A cleared canvas is drawn again before the browser paints (ResizeObserver callbacks run
  // before the paint): a headless screenshot resizes the window just before it captures.
  if (cleared) render();
  else if (oldW !== rect.width || oldH !== rect.height) requestRender();
}

// The world rectangle of everything loaded, in mm.
function contentBounds() {
  let b = null;
  const add = (x0, y0, x1, y1) => {
    if (!b) b = [x0, y0, x1, y1];
    else b = [Math.min(b[0], x0), Math.min(b[1], y0), Math.max(b[2], x1), Math.max(b[3], y1)];
  };
  const res = state.resolutionMm;
  const sb = state.store.bounds;
  if (sb) add(sb.minX * res, sb.minY * res, (sb.maxX + 1) * res, (sb.maxY + 1) * res);
  for (const r of state.robots.values()) {
    const rb = r.store.bounds;
    if (!rb || !r.pose) continue;
    // The robot's box turned into the fleet frame: the box of its four corners.
    const a = (r.pose.theta_deg * Math.PI) / 180;
    for (const [x, y] of [[rb.minX, rb.minY], [rb.maxX + 1, rb.minY], [rb.minX, rb.maxY + 1], [rb.maxX + 1, rb.maxY + 1]]) {
      const fx = r.pose.x_mm + Math.cos(a) * x * res - Math.sin(a) * y * res;
      const fy = r.pose.y_mm + Math.sin(a) * x * res + Math.cos(a) * y * res;
      add(fx, fy, fx, fy);
    }
  }
  for (const m of Object.values(state.maps)) {
    const p = m.placed;
    add(p.x0Mm, p.y0Mm, p.x0Mm + p.widthMm, p.y0Mm + p.heightMm);
  }
  return b;
}

function fitView() {
  const b = contentBounds();
  if (!b) return;
  state.view.fit(b[0], b[1], b[2], b[3], 40);
  state.fitted = true;
  requestRender();
}

function render() {
  lastRender = performance.now();
  const fov = currentFov();
  state.raster.showUpTo(state.frame);
  // A master's robots: every frame received, for those placed in the fleet frame and ticked.
  const robots = [...state.robots.values()].filter((r) => r.pose && r.checkbox.checked);
  for (const r of robots) r.raster.showUpTo(r.store.frameCount - 1);
  const side = state.compare === 'side' && !!state.maps.sonar;
  drawPane($('map'), {
    overlay: layerOn('overlay'),
    gt: layerOn('gt'),
    sonarTinted: !side && layerOn('sonar'),
    detections: layerOn('detections'),
    path: layerOn('path'),
    fov: layerOn('fov') && fov,
    robots,
  });
  if (side) {
    drawPane($('map-sonar'), { sonar: true, path: layerOn('path'), fov: layerOn('fov') && fov });
  }
  $('scale').textContent = `${(state.view.pxPerM).toFixed(1)} px per metre`;
  scheduleHashUpdate();
}

// ---------------------------------------------------------------------------------------------
// Export: the map as shown (its canvas at the screen's pixels, legend and scale bar included;
// side by side, both panes next to each other) as a PNG download.

export function exportFileName() {
  const run = (state.info.run || 'run').replace(/[^A-Za-z0-9._-]+/g, '_');
  const frame = !state.info.master && state.frame >= 0 ? `-frame-${state.store.baseFrame + state.frame}` : '';
  return `${run}${frame}.png`;
}

function exportCanvas() {
  render();
  const panes = [$('map')];
  if (state.compare === 'side' && state.maps.sonar) panes.unshift($('map-sonar'));
  if (panes.length === 1) return panes[0];
  const out = document.createElement('canvas');
  out.width = panes.reduce((w, c) => w + c.width, 0);
  out.height = Math.max(...panes.map((c) => c.height));
  const ctx = out.getContext('2d');
  ctx.fillStyle = COLORS.background;
  ctx.fillRect(0, 0, out.width, out.height);
  let x = 0;
  for (const c of panes) {
    ctx.drawImage(c, x, 0);
    x += c.width;
  }
  return out;
}

function exportPng() {
  const name = exportFileName();
  exportCanvas().toBlob((blob) => {
    if (!blob) {
      message('Save PNG: the browser could not encode the map', 'error');
      return;
    }
    const a = document.createElement('a');
    a.href = URL.createObjectURL(blob);
    a.download = name;
    document.body.appendChild(a);
    a.click();
    a.remove();
    setTimeout(() => URL.revokeObjectURL(a.href), 10000);
  }, 'image/png');
}

// ---------------------------------------------------------------------------------------------
// The view in the URL (view.mjs parseViewHash): frame, centre, zoom, layers, side by side.

const STATIC_LAYERS = ['detections', 'path', 'overlay', 'sonar', 'gt', 'fov'];

// The layer checkboxes as the hash asks, before anything is loaded (rows appear as their files
// do, with the box as asked); robots' boxes are set as their rows are made (robotLayer).
function applyWantedLayers() {
  const { layers } = state.wanted;
  if (!layers) return;
  for (const name of STATIC_LAYERS) $(`layer-${name}`).checked = layers.has(name);
  for (const r of state.robots.values()) r.checkbox.checked = layers.has(`robot:${r.id}`);
}

// The centre and zoom asked for, kept through the load (no automatic fit).
function applyWantedView() {
  const w = state.wanted;
  if (w.zoom === undefined) return;
  state.view.set(w.x, w.y, w.zoom);
  state.fitted = true;
  state.userMoved = true;
}

// Once the run is loaded: the frame and the comparison mode asked for; from then on the hash
// follows the view.
function applyWantedRest() {
  const w = state.wanted;
  if (state.store.frameCount > 0 && !state.info.master) {
    // No frame: the last one, following new frames.
    setFrame(w.frame === undefined ? state.store.frameCount - 1 : w.frame - state.store.baseFrame);
  }
  const compare = w.compare === 'side' && state.maps.sonar ? 'side' : 'overlay';
  if (compare !== state.compare) setCompare(compare);
  state.hashLive = true;
  scheduleHashUpdate();
}

export function currentViewHash() {
  const layers = STATIC_LAYERS.filter((name) => $(`layer-${name}`).checked);
  for (const r of state.robots.values()) if (r.checkbox.checked) layers.push(`robot:${r.id}`);
  const following = state.follow || state.frame < 0 || state.info.master;
  return formatViewHash({
    frame: following ? null : state.store.baseFrame + state.frame,
    x: state.view.cxMm,
    y: state.view.cyMm,
    zoom: state.view.pxPerM,
    layers,
    compare: state.compare,
    live: state.wanted.live,
  });
}

// history.replaceState (no history entry per change), at most every HASH_UPDATE_MS: Chromium
// ignores a page that calls it hundreds of times in a few seconds, as a drag would.
const HASH_UPDATE_MS = 200;
let hashTimer = null;
function scheduleHashUpdate() {
  if (!state.hashLive || hashTimer) return;
  hashTimer = setTimeout(() => {
    hashTimer = null;
    const hash = currentViewHash();
    if (location.hash !== hash) history.replaceState(history.state, '', hash);
  }, HASH_UPDATE_MS);
}

function drawPane(canvas, layers) {
  const ctx = canvas.getContext('2d');
  const dpr = canvas.width / Math.max(1, canvas.getBoundingClientRect().width);
  const w = canvas.width / dpr;
  const h = canvas.height / dpr;
  ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
  ctx.fillStyle = COLORS.background;
  ctx.fillRect(0, 0, w, h);
  ctx.imageSmoothingEnabled = false;
  const overlay = layers.overlay ? overlayLayer() : null;
  if (overlay) drawPlaced(ctx, overlay.placed, overlay.canvas);
  if (layers.sonar && state.maps.sonar) drawPlaced(ctx, state.maps.sonar.placed, state.maps.sonar.canvas);
  if (layers.sonarTinted && state.maps.sonar) drawPlaced(ctx, state.maps.sonar.placed, state.maps.sonar.tinted);
  if (layers.gt && state.maps.gt) drawPlaced(ctx, state.maps.gt.placed, state.maps.gt.canvas);
  drawGrid(ctx, w, h);
  if (layers.fov) drawFov(ctx, layers.fov);
  const robots = layers.robots || [];
  if (layers.detections) {
    drawDetections(ctx, state.main);
    for (const robot of robots) drawDetections(ctx, robot);
  }
  // The path goes over the detections, as the thesis's blue points do.
  if (layers.path) {
    drawPath(ctx, state.main, state.frame);
    for (const robot of robots) drawPath(ctx, robot, robot.store.frameCount - 1);
  }
  drawAxisLabels(ctx, w, h);
  drawScaleBar(ctx, w, h);
  const hasOwnFrames = state.store.frameCount > 0;
  state.lastLegend[canvas.id] = drawLegend(ctx, w, legendEntries({
    overlay: !!overlay,
    master: !!state.info.master,
    sonar: layers.sonar && !!state.maps.sonar,
    sonarTinted: layers.sonarTinted && !!state.maps.sonar,
    gt: layers.gt && !!state.maps.gt,
    detections: layers.detections && hasOwnFrames,
    path: layers.path && hasOwnFrames,
    fov: !!layers.fov && state.frame >= 0,
    robots: layers.detections || layers.path ? robots.map((r) => ({ id: r.id, colour: r.colour })) : [],
  }));
}

// The legend in the pane's top right corner: a row per thing drawn. Returns the rows with their
// swatch rectangles (CSS px), for the tests.
function drawLegend(ctx, w, rows) {
  if (!rows.length) return [];
  const rowH = 16;
  const pad = 6;
  const swatch = 12;
  ctx.font = '11px system-ui, sans-serif';
  const textW = Math.max(...rows.map((r) => ctx.measureText(r.label).width));
  const boxW = Math.ceil(pad + swatch + 6 + textW + pad);
  const boxH = pad * 2 + rows.length * rowH - 4;
  const x0 = Math.round(w - boxW - 8);
  const y0 = 8;
  ctx.fillStyle = 'rgba(255, 255, 255, 0.92)';
  ctx.fillRect(x0, y0, boxW, boxH);
  ctx.strokeStyle = '#999999';
  ctx.lineWidth = 1;
  ctx.strokeRect(x0 + 0.5, y0 + 0.5, boxW - 1, boxH - 1);
  ctx.textAlign = 'left';
  ctx.textBaseline = 'middle';
  return rows.map((row, k) => {
    const sx = x0 + pad;
    const sy = y0 + pad + k * rowH;
    const colour = row.colour || `rgb(${row.rgb.join(', ')})`;
    if (row.kind === 'line') {
      ctx.fillStyle = colour;
      ctx.fillRect(sx, sy + swatch / 2 - 1.5, swatch, 3);
    } else if (row.kind === 'wedge') {
      ctx.fillStyle = COLORS.fovFill;
      ctx.beginPath();
      ctx.moveTo(sx, sy + swatch);
      ctx.arc(sx, sy + swatch, swatch, -Math.PI / 2, 0);
      ctx.closePath();
      ctx.fill();
      ctx.strokeStyle = COLORS.fovLine;
      ctx.stroke();
    } else {
      ctx.fillStyle = colour;
      ctx.fillRect(sx, sy, swatch, swatch);
      ctx.strokeStyle = '#777777';
      ctx.strokeRect(sx + 0.5, sy + 0.5, swatch - 1, swatch - 1);
    }
    ctx.fillStyle = COLORS.label;
    ctx.fillText(row.label, sx + swatch + 6, sy + swatch / 2);
    return { label: row.label, x: sx, y: sy, w: swatch, h: swatch };
  });
}

// A scale bar in the bottom right corner, above the axis labels: 1, 2 or 5 × 10^k m long.
function drawScaleBar(ctx, w, h) {
  const bar = scaleBar(state.view.pxPerM, 120);
  const x1 = Math.round(w - 12);
  const x0 = Math.round(x1 - bar.px);
  const y = Math.round(h - 34);
  ctx.fillStyle = COLORS.background;
  ctx.fillRect(x0 - 6, y - 16, x1 - x0 + 12, 22);
  ctx.fillStyle = '#222222';
  ctx.fillRect(x0, y, x1 - x0, 3);
  ctx.fillRect(x0, y - 5, 2, 8);
  ctx.fillRect(x1 - 2, y - 5, 2, 8);
  ctx.font = '11px system-ui, sans-serif';
  ctx.textAlign = 'center';
  ctx.textBaseline = 'bottom';
  ctx.fillText(bar.label, (x0 + x1) / 2, y - 2);
  state.lastScaleBar = { ...bar, x0, x1, y };
}

// The overlay replayed to the slider's frame (overlay.mjs) needs map.cd's #free lines and the
// run's settings; a run folder without them (older runs, a live page, a master) shows map.pgm,
// the final map, and its layer's label says so.
function replayModel() {
  if (state.info.live || state.info.master || state.store.freeFrames === 0) return null;
  return overlaySettings(state.summary && state.summary.settings);
}

// The overlay layer to draw, {placed, canvas}: replayed to state.frame, or map.pgm's; null for
// none.
function overlayLayer() {
  const model = replayModel();
  if (!model) return state.maps.overlay || null;
  const yaml = state.maps.overlay ? state.maps.overlay.placed.yaml : { negate: 0, occupied_thresh: 0.65, free_thresh: 0.196 };
  const key = JSON.stringify([model, yaml.occupied_thresh, yaml.free_thresh, yaml.negate]);
  if (!state.replay || state.replay.key !== key) {
    const grey = greysOf(yaml);
    const lut = new Uint8ClampedArray(256 * 4);
    for (let v = 0; v < 256; v++) lut.set(grey(v), 4 * v);
    state.replay = { key, grid: new OverlayReplay(state.store, model, yaml), lut, canvas: null, image: null, version: -1, placed: null };
  }
  const r = state.replay;
  const grid = r.grid;
  grid.showUpTo(state.frame);
  if (grid.width === 0) return null;
  if (r.version !== grid.version) {
    if (!r.canvas || r.canvas.width !== grid.width || r.canvas.height !== grid.height) {
      r.canvas = document.createElement('canvas');
      r.canvas.width = grid.width;
      r.canvas.height = grid.height;
      r.image = r.canvas.getContext('2d').createImageData(grid.width, grid.height);
    }
    const px = r.image.data;
    const { values } = grid;
    for (let i = 0; i < values.length; i++) {
      const o = 4 * values[i];
      px[4 * i] = r.lut[o];
      px[4 * i + 1] = r.lut[o + 1];
      px[4 * i + 2] = r.lut[o + 2];
      px[4 * i + 3] = r.lut[o + 3];
    }
    r.canvas.getContext('2d').putImageData(r.image, 0, 0);
    const res = state.resolutionMm;
    r.placed = {
      yaml, x0Mm: grid.minX * res, y0Mm: grid.minY * res, widthMm: grid.width * res, heightMm: grid.height * res,
      valueAt: (xMm, yMm) => {
        const [i, j] = cellOf(xMm, yMm, res);
        return grid.index(i, j) < 0 ? undefined : grid.valueAt(i, j);
      },
    };
    r.version = grid.version;
  }
  return r;
}

function drawPlaced(ctx, placed, image) {
  const [x0, y1] = state.view.toScreen(placed.x0Mm, placed.y0Mm + placed.heightMm);
  const [x1, y0] = state.view.toScreen(placed.x0Mm + placed.widthMm, placed.y0Mm);
  ctx.drawImage(image, x0, y1, x1 - x0, y0 - y1);
}

function drawGrid(ctx, w, h) {
  const view = state.view;
  const [wx0, wy0, wx1, wy1] = view.visibleWorld();
  const gx = gridLines(wx0, wx1, view.pxPerM);
  const gy = gridLines(wy0, wy1, view.pxPerM);
  ctx.lineWidth = 1;
  for (const x of gx.lines) {
    const sx = Math.round(view.toScreen(x, 0)[0]) + 0.5;
    ctx.strokeStyle = x === 0 ? COLORS.axis : COLORS.grid;
    ctx.beginPath();
    ctx.moveTo(sx, 0);
    ctx.lineTo(sx, h);
    ctx.stroke();
  }
  for (const y of gy.lines) {
    const sy = Math.round(view.toScreen(0, y)[1]) + 0.5;
    ctx.strokeStyle = y === 0 ? COLORS.axis : COLORS.grid;
    ctx.beginPath();
    ctx.moveTo(0, sy);
    ctx.lineTo(w, sy);
    ctx.stroke();
  }
  state.lastGrid = { gx, gy };
}

// Labels in metres along the bottom and the left edge (the thesis labels its figures in hundreds
// of mm; a metre is easier to read).
function drawAxisLabels(ctx, w, h) {
  const view = state.view;
  const { gx, gy } = state.lastGrid;
  ctx.font = '11px system-ui, sans-serif';
  ctx.fillStyle = COLORS.label;
  ctx.textBaseline = 'bottom';
  ctx.textAlign = 'center';
  const labelGap = 36;
  let lastX = -Infinity;
  for (const x of gx.lines) {
    const sx = view.toScreen(x, 0)[0];
    if (sx - lastX < labelGap || sx < 14 || sx > w - 10) continue;
    lastX = sx;
    ctx.fillText(axisLabel(x, gx.spacingMm), sx, h - 2);
  }
  ctx.textAlign = 'left';
  ctx.textBaseline = 'middle';
  let lastY = Infinity;
  for (const y of gy.lines) {
    const sy = view.toScreen(0, y)[1];
    if (lastY - sy < 18 || sy < 8 || sy > h - 16) continue;
    lastY = sy;
    ctx.fillText(axisLabel(y, gy.spacingMm), 3, sy);
  }
  ctx.textAlign = 'right';
  ctx.textBaseline = 'bottom';
  ctx.fillText('x, y in metres', w - 4, h - 14);
}

function cellCentre(x, y) {
  const res = state.resolutionMm;
  return state.view.toScreen((x + 0.5) * res, (y + 0.5) * res);
}

// A point of a layer's world frame (mm) on the screen: through the robot's fleet pose for a
// master's robot, as the master places its cells.
function layerToScreen(layer, xMm, yMm) {
  const p = layer.pose;
  if (!p) return state.view.toScreen(xMm, yMm);
  const a = (p.theta_deg * Math.PI) / 180;
  const c = Math.cos(a);
  const s = Math.sin(a);
  return state.view.toScreen(p.x_mm + c * xMm - s * yMm, p.y_mm + s * xMm + c * yMm);
}

// A layer's robot path up to its frame `last`.
function drawPath(ctx, layer, last) {
  const store = layer.store;
  if (last < 0) return;
  const res = state.resolutionMm;
  const centre = (x, y) => layerToScreen(layer, (x + 0.5) * res, (y + 0.5) * res);
  const pose = store.framePose.data;
  const colour = layer.colour || COLORS.path;
  ctx.strokeStyle = colour;
  ctx.fillStyle = colour;
  ctx.lineWidth = 1.5;
  ctx.beginPath();
  let px = NaN;
  let py = NaN;
  for (let f = 0; f <= last; f++) {
    const [sx, sy] = centre(pose[3 * f], pose[3 * f + 1]);
    if (f === 0) ctx.moveTo(sx, sy);
    else if (Math.abs(sx - px) + Math.abs(sy - py) >= 0.5) ctx.lineTo(sx, sy);
    else continue;
    px = sx;
    py = sy;
  }
  ctx.stroke();
  // A point per pose when cells are big enough to tell them apart.
  const cellPx = state.resolutionMm * state.view.pxPerMm;
  if (cellPx >= 4) {
    // Squares, once per cell visited: a long run passes the same cells many times, and
    // thousands of arcs cost a software-rendered canvas real time.
    const r = Math.max(1, Math.min(3, cellPx / 6));
    const seen = new Set();
    for (let f = 0; f <= last; f++) {
      const key = pose[3 * f] * 65536 + pose[3 * f + 1];
      if (seen.has(key)) continue;
      seen.add(key);
      const [sx, sy] = centre(pose[3 * f], pose[3 * f + 1]);
      ctx.fillRect(sx - r, sy - r, 2 * r, 2 * r);
    }
  }
  // The current pose: a dot and a tick along the heading.
  const [x, y, theta] = store.pose(last);
  const [sx, sy] = centre(x, y);
  const a = ((theta + (layer.pose ? layer.pose.theta_deg : 0)) * Math.PI) / 180;
  ctx.beginPath();
  ctx.arc(sx, sy, 4, 0, 2 * Math.PI);
  ctx.fill();
  ctx.beginPath();
  ctx.moveTo(sx, sy);
  ctx.lineTo(sx + 12 * Math.cos(a), sy - 12 * Math.sin(a));
  ctx.lineWidth = 2;
  ctx.stroke();
}

function drawFov(ctx, fov) {
  if (state.frame < 0) return;
  const [x, y, theta] = state.store.pose(state.frame);
  const [sx, sy] = cellCentre(x, y);
  let range = fov.range_mm;
  if (!(range > 0)) {
    // No configured range: as far as this frame's farthest object, else the run's farthest.
    const [r0, r1] = state.store.frameRecords(state.frame);
    range = 0;
    for (let r = r0; r < r1; r++) range = Math.max(range, state.store.recDistance.data[r]);
    if (!(range > 0)) range = state.store.maxDistanceMm || 3000;
  }
  const radius = range * state.view.pxPerMm;
  // Screen y is down, so world angles are negated.
  const centre = ((theta + fov.mount_yaw_deg) * Math.PI) / 180;
  const half = ((fov.hfov_deg / 2) * Math.PI) / 180;
  ctx.beginPath();
  ctx.moveTo(sx, sy);
  ctx.arc(sx, sy, radius, -(centre + half), -(centre - half));
  ctx.closePath();
  ctx.fillStyle = COLORS.fovFill;
  ctx.fill();
  ctx.strokeStyle = COLORS.fovLine;
  ctx.lineWidth = 1;
  ctx.stroke();
}

// A layer's detections: its raster (a pixel per cell, rows top down) drawn through the layer's
// placement, the robot's fleet pose for a master's robot (the image turned with it: exact for
// whole-cell shifts and quarter turns, as the master map's cells are; other angles the master
// resamples).
function drawDetections(ctx, layer) {
  const raster = layer.raster;
  if (raster.width === 0) return;
  if (!layer.canvas || layer.canvas.width !== raster.width || layer.canvas.height !== raster.height) {
    layer.canvas = document.createElement('canvas');
    layer.canvas.width = raster.width;
    layer.canvas.height = raster.height;
    layer.version = -1;
  }
  if (layer.version !== raster.version) {
    const c = layer.canvas.getContext('2d');
    c.putImageData(new ImageData(raster.rgba, raster.width, raster.height), 0, 0);
    if (layer.colour) {
      // The raster's cells are black; a robot's take its colour.
      c.globalCompositeOperation = 'source-in';
      c.fillStyle = layer.colour;
      c.fillRect(0, 0, raster.width, raster.height);
      c.globalCompositeOperation = 'source-over';
    }
    layer.version = raster.version;
  }
  const res = state.resolutionMm;
  if (!layer.pose) {
    const [x0, y0] = state.view.toScreen(raster.minX * res, (raster.minY + raster.height) * res);
    const [x1, y1] = state.view.toScreen((raster.minX + raster.width) * res, raster.minY * res);
    ctx.drawImage(layer.canvas, x0, y0, x1 - x0, y1 - y0);
    return;
  }
  // Pixel corner (u, v) is the world point ((minX + u)·res, (minY + height − v)·res) of the
  // robot's frame; pose and view together are affine, so three points give the canvas its map.
  const at = (u, v) => layerToScreen(layer, (raster.minX + u) * res, (raster.minY + raster.height - v) * res);
  const [ex, ey] = at(0, 0);
  const [ax, ay] = at(1, 0);
  const [cx, cy] = at(0, 1);
  ctx.save();
  ctx.transform(ax - ex, ay - ey, cx - ex, cy - ey, ex, ey);
  ctx.drawImage(layer.canvas, 0, 0);
  ctx.restore();
}

// ---------------------------------------------------------------------------------------------
// Summary

function renderSummary() {
  const box = $('summary');
  const s = state.summary;
  if (!s) {
    box.className = 'note';
    box.textContent = state.summaryError ? `${state.summaryError}.` : 'No summary.json in this run.';
    return;
  }
  box.className = '';
  box.textContent = '';
  const table = document.createElement('table');
  const row = (name, value, unit = '') => {
    if (value === undefined || value === null) return;
    const tr = table.insertRow();
    tr.insertCell().textContent = name;
    const td = tr.insertCell();
    td.className = 'num';
    td.textContent = typeof value === 'number' ? formatNumber(value) : String(value);
    tr.insertCell().textContent = unit;
  };
  row('frames', s.frames);
  row('fps', s.fps, 'frames/s');
  row('bytes per frame', s.bytes_per_frame, 'of map.cd');
  row('objects per frame', s.objects_per_frame);
  box.appendChild(table);
  if (s.input) {
    const p = document.createElement('p');
    p.className = 'note';
    p.textContent = `input: ${s.input}`;
    box.appendChild(p);
  }
  if (s.stages && typeof s.stages === 'object' && Object.keys(s.stages).length) {
    const t = document.createElement('table');
    const head = t.createTHead().insertRow();
    for (const name of ['stage', 'mean', 'p50', 'p99 ms']) {
      const th = document.createElement('th');
      th.textContent = name;
      head.appendChild(th);
    }
    for (const [name, v] of Object.entries(s.stages)) {
      const tr = t.insertRow();
      tr.insertCell().textContent = name;
      for (const key of ['mean_ms', 'p50_ms', 'p99_ms']) {
        const td = tr.insertCell();
        td.className = 'num';
        td.textContent = typeof v[key] === 'number' ? formatNumber(v[key]) : '';
      }
    }
    box.appendChild(t);
  }
}

function formatNumber(v) {
  if (Number.isInteger(v)) return String(v);
  return Math.abs(v) >= 100 ? v.toFixed(0) : Math.abs(v) >= 10 ? v.toFixed(1) : v.toFixed(2);
}

// ---------------------------------------------------------------------------------------------
// Pointer: pan, zoom, pinch, tooltip

const pointers = new Map();  // pointerId -> {x, y}
let dragMoved = false;

function localPoint(canvas, e) {
  const r = canvas.getBoundingClientRect();
  return [e.clientX - r.left, e.clientY - r.top];
}

function installPointer(canvas) {
  canvas.addEventListener('pointerdown', (e) => {
    canvas.setPointerCapture(e.pointerId);
    pointers.set(e.pointerId, localPoint(canvas, e));
    dragMoved = false;
    canvas.classList.add('dragging');
  });
  canvas.addEventListener('pointermove', (e) => {
    const p = localPoint(canvas, e);
    if (!pointers.has(e.pointerId)) {
      if (e.pointerType === 'mouse') showTooltip(canvas, p);
      return;
    }
    const prev = pointers.get(e.pointerId);
    state.userMoved = true;
    if (pointers.size === 1) {
      state.view.panBy(p[0] - prev[0], p[1] - prev[1]);
    } else if (pointers.size === 2) {
      // Pinch: zoom by the change of the fingers' distance about their midpoint, and pan with it.
      const other = [...pointers.entries()].find(([id]) => id !== e.pointerId)[1];
      const before = Math.hypot(prev[0] - other[0], prev[1] - other[1]);
      const after = Math.hypot(p[0] - other[0], p[1] - other[1]);
      const mid = [(p[0] + other[0]) / 2, (p[1] + other[1]) / 2];
      if (before > 0) state.view.zoomAt(mid[0], mid[1], after / before);
      state.view.panBy((p[0] - prev[0]) / 2, (p[1] - prev[1]) / 2);
    }
    if (Math.abs(p[0] - prev[0]) + Math.abs(p[1] - prev[1]) > 0) dragMoved = true;
    pointers.set(e.pointerId, p);
    hideTooltip();
    requestRender();
  });
  const end = (e) => {
    const was = pointers.has(e.pointerId);
    pointers.delete(e.pointerId);
    if (pointers.size === 0) canvas.classList.remove('dragging');
    // A tap without movement shows the tooltip (touch has no hover).
    if (was && !dragMoved && e.type === 'pointerup') showTooltip(canvas, localPoint(canvas, e));
  };
  canvas.addEventListener('pointerup', end);
  canvas.addEventListener('pointercancel', end);
  canvas.addEventListener('pointerleave', (e) => {
    if (e.pointerType === 'mouse' && !pointers.size) hideTooltip();
  });
  canvas.addEventListener('wheel', (e) => {
    e.preventDefault();
    const [x, y] = localPoint(canvas, e);
    const unit = e.deltaMode === 1 ? 16 : e.deltaMode === 2 ? 400 : 1;
    state.userMoved = true;
    state.view.zoomAt(x, y, Math.exp(-e.deltaY * unit * 0.0015));
    hideTooltip();
    requestRender();
  }, { passive: false });
}

function describeMap(name, placed, x, y) {
  const v = placed.valueAt(x, y);
  if (v === undefined) return null;
  const p = PlacedMap.probability(v, placed.yaml.negate);
  const y_ = placed.yaml;
  const kind = p >= y_.occupied_thresh ? 'occupied' : p <= y_.free_thresh ? 'free' : 'unknown';
  return `${name} p ${p.toFixed(2)} (${kind})`;
}

export function tooltipText(wx, wy) {
  const res = state.resolutionMm;
  const [i, j] = cellOf(wx, wy, res);
  const lines = [`cell (${i}, ${j})`, `x ${i * res}…${(i + 1) * res} mm, y ${j * res}…${(j + 1) * res} mm`];
  if (state.store.frameCount > 0) {
    const info = state.raster.cellInfo(i, j);
    lines.push(info.hits ? `hits ${info.hits} · p ${info.probability.toFixed(4)}` : 'not detected (hits 0)');
  }
  const cx = (i + 0.5) * res;
  const cy = (j + 0.5) * res;
  for (const r of state.robots.values()) {
    if (!r.pose || !r.checkbox.checked) continue;
    // The cell's centre in the robot's own frame: the fleet pose undone.
    const a = -(r.pose.theta_deg * Math.PI) / 180;
    const dx = cx - r.pose.x_mm;
    const dy = cy - r.pose.y_mm;
    const [ri, rj] = cellOf(Math.cos(a) * dx - Math.sin(a) * dy, Math.sin(a) * dx + Math.cos(a) * dy, res);
    const info = r.raster.cellInfo(ri, rj);
    if (info.hits) lines.push(`robot ${r.id}: its cell (${ri}, ${rj}), hits ${info.hits} · p ${info.probability.toFixed(4)}`);
  }
  for (const [name, label] of [['overlay', state.info.master ? 'master map' : 'overlay'], ['sonar', 'sonar'], ['gt', 'ground truth']]) {
    const map = name === 'overlay' ? overlayLayer() : state.maps[name];
    if (!map) continue;
    const text = describeMap(label, map.placed, cx, cy);
    if (text) lines.push(text);
  }
  return lines.join('\n');
}

function showTooltip(canvas, [x, y]) {
  const [wx, wy] = state.view.toWorld(x, y);
  const tip = $('tooltip');
  tip.textContent = tooltipText(wx, wy);
  tip.hidden = false;
  const pane = canvas.parentElement.getBoundingClientRect();
  const maps = $('maps').getBoundingClientRect();
  const left = pane.left - maps.left + x + 14;
  const top = pane.top - maps.top + y + 14;
  tip.style.left = `${Math.min(left, maps.width - tip.offsetWidth - 4)}px`;
  tip.style.top = `${Math.min(top, maps.height - tip.offsetHeight - 4)}px`;
}

function hideTooltip() {
  $('tooltip').hidden = true;
}

// ---------------------------------------------------------------------------------------------
// Start

function installControls() {
  for (const name of ['detections', 'path', 'overlay', 'sonar', 'gt', 'fov']) {
    $(`layer-${name}`).addEventListener('change', requestRender);
  }
  for (const mode of ['overlay', 'side']) {
    $(`compare-${mode}`).addEventListener('change', () => setCompare(mode));
  }
  $('frame').addEventListener('input', () => {
    togglePlay(false);
    setFrame(Number($('frame').value));
  });
  $('play').addEventListener('click', () => togglePlay());
  $('fit').addEventListener('click', fitView);
  $('export').addEventListener('click', exportPng);
  installPointer($('map'));
  installPointer($('map-sonar'));
  new ResizeObserver(() => resizeCanvases()).observe($('maps'));
  // A hash typed or pasted into the address bar (replaceState, ours, fires no hashchange).
  window.addEventListener('hashchange', () => {
    state.wanted = parseViewHash(location.hash);
    applyWantedLayers();
    applyWantedView();
    applyWantedRest();
    requestRender();
  });
  window.addEventListener('keydown', (e) => {
    if (e.target.tagName === 'INPUT' && e.target.type !== 'checkbox') return;
    if (e.key === 'ArrowRight') setFrame(state.frame + 1);
    else if (e.key === 'ArrowLeft') setFrame(state.frame - 1);
    else if (e.key === ' ') {
      e.preventDefault();
      togglePlay();
    }
  });
}

// A small handle for the browser tests and for a curious user's console.
window.stereomapViewer = {
  ready,
  state,
  setView: (cxMm, cyMm, pxPerM) => {
    state.view.set(cxMm, cyMm, pxPerM);
    state.fitted = true;
    state.userMoved = true;
    render();
  },
  renderNow: () => render(),
  setFrame: (f) => {
    setFrame(f);
    render();
  },
  tooltipText,
  // The overlay as drawn: {replayed, minX, minY, width, height, values} (PGM values, row 0 at
  // the top), for the tests.
  overlayGrid: () => {
    const layer = overlayLayer();
    if (!layer) return null;
    if (!state.replay || layer !== state.replay) {
      const { pgm, x0Mm, y0Mm } = layer.placed;
      const res = state.resolutionMm;
      return { replayed: false, minX: Math.round(x0Mm / res), minY: Math.round(y0Mm / res), width: pgm.width, height: pgm.height, values: [...pgm.data] };
    }
    const g = state.replay.grid;
    return { replayed: true, minX: g.minX, minY: g.minY, width: g.width, height: g.height, values: [...g.values] };
  },
};

async function main() {
  state.wanted = parseViewHash(location.hash);
  installControls();
  resizeCanvases();
  applyWantedLayers();
  applyWantedView();
  try {
    state.info = (await fetchOk('/api/info', 'json')) || state.info;
  } catch (e) {
    message(`/api/info ${fetchFailure(e)}`, 'error');
  }
  $('run-name').textContent = state.info.run || '';
  document.title = `${state.info.run || 'run'} · stereomap viewer`;
  if (state.info.master) {
    await mainMaster();
    applyWantedRest();
    readyHandlers.resolve({ frames: 0, robots: state.robots.size });
    return;
  }
  await Promise.all([loadLayers(), loadSummary(), loadCd()]);
  setUpThumbnails();
  updateLayerRows();
  updateFrameLabel();
  // The first fit happened with the first frames; now that everything is in, fit again unless
  // the user has moved the map meanwhile.
  if (!state.userMoved) fitView();
  if (state.info.live && state.wanted.live === false) {
    setStatus('', 'not following the run (live=0 in the URL)');
  } else if (state.info.live) {
    setStatus('connecting');
    startLive(state.cdMissing ? null : Math.max(0, state.store.endFrame - 1));
  } else if (state.store.frameCount === 0 && !Object.keys(state.maps).length) {
    message('This folder has no map.cd and no map.pgm: is it the output folder of `stereomap run`?');
  }
  applyWantedRest();
  render();
  readyHandlers.resolve({ loadMs: state.lastLoadMs, frames: state.store.frameCount });
}

main();
