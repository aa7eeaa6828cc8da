// The overlay follows the slider: replayed in the page from map.cd's #free lines (overlay.mjs)
// on a real run folder (`stereomap run` on a short simulated corridor). At the last frame it is
// map.pgm cell for cell; at an early frame the cells the robot has not reached are unknown. A
// folder without #free lines shows map.pgm as before, labelled as the final map. The times of a
// slider step on a 2,000-frame run go to browser-artifacts/overlay-replay.json (docs/viewer.md).

import { after, before, test } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import {
  STEREOMAP_BIN, ARTIFACTS, launchBrowser, startView, stopServer, screenshot, tempDir, cdText,
  cellCentreOnCanvas, pixel, canvasSize, seededRandom, roomLap,
} from './helpers.mjs';
import { parseMapYaml, parsePgm } from '../../stereomap/viewer/assets/rosmap.mjs';
import { CdParser, FrameStore } from '../../stereomap/viewer/assets/cd.mjs';

const FRAMES = 80;
const EARLY = 5;
const UNKNOWN = [205, 205, 205, 255];
const BLACK = [0, 0, 0, 255];

let dir;
let browser;
const servers = [];

before(async () => {
  dir = tempDir('stereomap-overlay-test-');
  execFileSync(STEREOMAP_BIN, ['simulate', '--scene', 'corridor', '--frames', String(FRAMES), '--seed', '7',
    '-o', path.join(dir, 'data')], { stdio: 'ignore' });
  execFileSync(STEREOMAP_BIN, ['run', path.join(dir, 'data'), '-o', path.join(dir, 'run'), '-q'], { stdio: 'ignore' });
  // The same run as an older stereomap wrote it: map.cd without the #free lines.
  fs.cpSync(path.join(dir, 'run'), path.join(dir, 'old'), { recursive: true });
  const cd = fs.readFileSync(path.join(dir, 'run', 'map.cd'), 'utf8');
  fs.writeFileSync(path.join(dir, 'old', 'map.cd'), cd.split('\n').filter((l) => !l.startsWith('#free')).join('\n'));
  browser = await launchBrowser();
});

after(async () => {
  if (browser) await browser.close();
  for (const s of servers) await stopServer(s);
  fs.rmSync(dir, { recursive: true, force: true });
});

async function open(folder) {
  const server = await startView(folder);
  servers.push(server);
  const page = await browser.context.newPage();
  page.on('pageerror', (e) => { throw e; });
  await page.goto(server.url);
  await page.evaluate(() => window.stereomapViewer.ready);
  return page;
}

function readMap(folder) {
  const yaml = parseMapYaml(fs.readFileSync(path.join(folder, 'map.yaml'), 'utf8'));
  const pgm = parsePgm(fs.readFileSync(path.join(folder, yaml.image)));
  return { yaml, pgm, minX: Math.round(yaml.origin[0] * 10), minY: Math.round(yaml.origin[1] * 10) };
}

const overlayAt = (page, frame) => page.evaluate((f) => {
  window.stereomapViewer.setFrame(f);
  return window.stereomapViewer.overlayGrid();
}, frame);

// Per cell (x, y), the first frame that observed it (a hit or a #free cell), read from map.cd
// by the test's own few lines, not by the page's parser.
function firstSeen(folder) {
  const first = new Map();
  let frame = -1;
  let prevObject = 0;
  const lines = fs.readFileSync(path.join(folder, 'map.cd'), 'utf8').split('\n');
  const see = (x, y) => {
    if (!first.has(`${x},${y}`)) first.set(`${x},${y}`, frame);
  };
  for (let i = 1; i < lines.length; i++) {
    const line = lines[i];
    if (line.startsWith('#free')) {
      for (const row of line.slice(5).split(';').filter((r) => r.trim())) {
        const [y, ...runs] = row.trim().split(/\s+/).map(Number);
        for (let k = 0; k < runs.length; k += 2) for (let n = 0; n < runs[k + 1]; n++) see(runs[k] + n, y);
      }
    } else if (/^-?\d+ -?\d+ \d+ -?\d+ -?\d+$/.test(line)) {
      const object = Number(line.split(' ')[3]);
      if (object <= 1 || object <= prevObject) frame++;
      prevObject = object;
    } else if (line.includes(';')) {
      for (const cell of line.split(';').filter((c) => c.trim())) {
        const [x, y] = cell.trim().split(' ').map(Number);
        see(x, y);
      }
    }
  }
  return { first, frames: frame + 1 };
}

test('at the last frame the overlay replayed from map.cd is map.pgm, cell for cell', async () => {
  const folder = path.join(dir, 'run');
  const page = await open(folder);
  assert.match(await page.textContent('#label-overlay'), /at the frame shown/);
  const want = readMap(folder);
  const got = await overlayAt(page, FRAMES - 1);
  assert.equal(got.replayed, true);
  assert.deepEqual([got.minX, got.minY, got.width, got.height], [want.minX, want.minY, want.pgm.width, want.pgm.height]);
  let differ = 0;
  const counts = { 0: 0, 205: 0, 254: 0 };
  for (let i = 0; i < got.values.length; i++) {
    if (got.values[i] !== want.pgm.data[i]) differ++;
    counts[want.pgm.data[i]]++;
  }
  assert.equal(differ, 0, `${differ} of ${got.values.length} cells differ from map.pgm`);
  // A map worth comparing, walls and free floor both: 33 occupied and 197 free cells measured.
  assert.ok(counts[0] > 15 && counts[254] > 100, JSON.stringify(counts));
  await page.locator('#layer-overlay').check();
  await page.locator('#fit').click();
  await page.evaluate(() => window.stereomapViewer.renderNow());
  await screenshot(page, 'overlay-last-frame');
  await overlayAt(page, 20);
  await screenshot(page, 'overlay-frame-20');
  await page.close();
});

test('at an early frame the cells not reached yet are unknown in the overlay', async () => {
  const folder = path.join(dir, 'run');
  const page = await open(folder);
  const want = readMap(folder);
  const { first, frames } = firstSeen(folder);
  assert.equal(frames, FRAMES);
  const got = await overlayAt(page, EARLY);
  let notYet = 0;
  let occupiedLater = null;
  for (let row = 0; row < want.pgm.height; row++) {
    for (let col = 0; col < want.pgm.width; col++) {
      const x = want.minX + col;
      const y = want.minY + want.pgm.height - 1 - row;
      const seen = first.get(`${x},${y}`);
      const i = row * want.pgm.width + col;
      if (seen === undefined || seen <= EARLY) continue;
      // Known in the final map, not observed by frames 0..EARLY: unknown in the overlay.
      if (want.pgm.data[i] === 205) continue;
      assert.equal(got.values[i], 205, `cell ${x}, ${y} (first seen at frame ${seen})`);
      notYet++;
      if (want.pgm.data[i] === 0 && !occupiedLater) occupiedLater = [x, y];
    }
  }
  assert.ok(notYet > 100, `only ${notYet} cells known later`);
  assert.ok(occupiedLater, 'no wall cell first seen after the early frame');
  // And drawn so: the wall cell is unknown grey at the early frame, black at the last (the
  // detections and the path switched off, so only the overlay is under the cell).
  await page.locator('#layer-overlay').check();
  await page.locator('#layer-detections').uncheck();
  await page.locator('#layer-path').uncheck();
  const [cx, cy] = occupiedLater;
  await page.evaluate(([x, y]) => window.stereomapViewer.setView(x * 100 + 50, y * 100 + 50, 200), [cx, cy]);
  const size = await canvasSize(page, 'map');
  const at = cellCentreOnCanvas({ cxMm: cx * 100 + 50, cyMm: cy * 100 + 50, pxPerM: 200 }, size, cx, cy);
  await overlayAt(page, EARLY);
  assert.deepEqual(await pixel(page, 'map', at.x, at.y), UNKNOWN);
  await screenshot(page, 'overlay-early-frame');
  await overlayAt(page, FRAMES - 1);
  assert.deepEqual(await pixel(page, 'map', at.x, at.y), BLACK);
  // The tooltip reads the overlay as drawn.
  const tip = (f) => page.evaluate(([x, y, frame]) => {
    window.stereomapViewer.setFrame(frame);
    return window.stereomapViewer.tooltipText(x * 100 + 50, y * 100 + 50);
  }, [cx, cy, f]);
  assert.match(await tip(EARLY), /overlay p 0\.20 \(unknown\)/);
  assert.match(await tip(FRAMES - 1), /overlay p 1\.00 \(occupied\)/);
  await page.close();
});

test('a run folder without #free lines shows map.pgm, labelled as the final map', async () => {
  const folder = path.join(dir, 'old');
  const page = await open(folder);
  assert.match(await page.textContent('#label-overlay'), /map\.pgm: the final map/);
  const want = readMap(folder);
  for (const frame of [EARLY, FRAMES - 1]) {
    const got = await overlayAt(page, frame);
    assert.equal(got.replayed, false);
    assert.deepEqual(got.values, [...want.pgm.data]);
  }
  await page.close();
});

// A long run written here: a robot driving laps of a 9 m × 5 m room, each frame seeing 3 to 5
// wall pieces and the free space on the rays to them (83 hits and 285 misses a frame).
function longRun(frames) {
  const rand = seededRandom(11);
  const lap = roomLap(5, 5, 95, 55);
  const out = [];
  for (let k = 0; k < frames; k++) {
    const pose = lap[k % lap.length];
    const objects = [];
    const free = new Map();
    for (let o = 3 + Math.floor(rand() * 3); o > 0; o--) {
      const cells = [];
      const x0 = Math.max(0, Math.min(100, pose[0] - 20 + Math.floor(rand() * 40)));
      const y0 = Math.max(0, Math.min(60, pose[1] - 20 + Math.floor(rand() * 40)));
      const horizontal = rand() < 0.5;
      for (let c = 0, len = 12 + Math.floor(rand() * 19); c < len; c++) {
        cells.push([horizontal ? x0 + c : x0, horizontal ? y0 : y0 + c, 0.7]);
      }
      objects.push({ d: 1000, cells });
      // Rays from the robot to each cell, stopping before it.
      for (const [x, y] of cells) {
        const steps = Math.max(Math.abs(x - pose[0]), Math.abs(y - pose[1]));
        for (let s = 0; s < steps; s++) {
          const fx = Math.round(pose[0] + ((x - pose[0]) * s) / steps);
          const fy = Math.round(pose[1] + ((y - pose[1]) * s) / steps);
          free.set(`${fx},${fy}`, [fx, fy]);
        }
      }
    }
    const hits = new Set(objects.flatMap((o) => o.cells.map(([x, y]) => `${x},${y}`)));
    out.push({ pose, objects, free: [...free.entries()].filter(([key]) => !hits.has(key)).map(([, c]) => c) });
  }
  return out;
}

test('a 2,000-frame run stays interactive: ms per slider step', async () => {
  const folder = path.join(dir, 'long');
  fs.mkdirSync(folder);
  const frames = longRun(2000);
  fs.writeFileSync(path.join(folder, 'map.cd'), cdText(frames));
  const summary = JSON.parse(fs.readFileSync(path.join(dir, 'run', 'summary.json'), 'utf8'));
  fs.writeFileSync(path.join(folder, 'summary.json'), JSON.stringify({ frames: 2000, settings: summary.settings }));
  const page = await open(folder);
  await page.locator('#layer-overlay').check();
  const times = await page.evaluate(() => {
    const v = window.stereomapViewer;
    const n = v.state.store.frameCount;
    // A slider step as the page takes it (the replay, then the whole map drawn), and the
    // replay alone (OverlayReplay.showUpTo).
    const step = (f) => {
      const t0 = performance.now();
      v.setFrame(f);
      return performance.now() - t0;
    };
    const replay = (f) => {
      const t0 = performance.now();
      v.state.replay.grid.showUpTo(f);
      return performance.now() - t0;
    };
    const median = (a) => a.slice().sort((x, y) => x - y)[Math.floor(a.length / 2)];
    step(0);
    const forward = [];
    for (let f = 1; f < 200; f++) forward.push(step(f));
    step(n - 1);
    const back = [];
    for (let f = n - 2; f > n - 12; f--) back.push(step(f));
    const jumps = [];
    for (const f of [1000, 1500, 200, 1999, 10, 1800]) jumps.push(step(f));
    const replayBack = [];
    for (let k = 0; k < 10; k++) {
      replay(n - 1);
      replayBack.push(replay(n - 2));
    }
    const replayForward = [];
    replay(0);
    for (let f = 1; f < 200; f++) replayForward.push(replay(f));
    v.setFrame(n - 1);
    return {
      frames: n,
      miss_runs: v.state.store.freeRuns.length / 3,
      step_forward_median_ms: median(forward),
      step_forward_max_ms: Math.max(...forward),
      step_back_at_end_median_ms: median(back),
      step_back_at_end_max_ms: Math.max(...back),
      step_jump_max_ms: Math.max(...jumps),
      replay_forward_median_ms: median(replayForward),
      replay_back_at_end_median_ms: median(replayBack),
      replay_back_at_end_max_ms: Math.max(...replayBack),
      replayed: v.overlayGrid().replayed,
    };
  });
  const misses = frames.reduce((s, f) => s + f.free.length, 0);
  const hits = frames.reduce((s, f) => s + f.objects.reduce((t, o) => t + o.cells.length, 0), 0);
  const figures = {
    ...times,
    bytes: fs.statSync(path.join(folder, 'map.cd')).size,
    hits_per_frame: hits / frames.length,
    misses_per_frame: misses / frames.length,
  };
  fs.mkdirSync(ARTIFACTS, { recursive: true });
  fs.writeFileSync(path.join(ARTIFACTS, 'overlay-replay.json'), JSON.stringify(figures, null, 2));
  assert.equal(times.frames, 2000);
  assert.equal(times.replayed, true);
  // Thresholds from the figures measured (docs/viewer.md), with room for a loaded machine:
  // medians, as single steps there can wait for a busy core.
  assert.ok(times.replay_forward_median_ms < 5, JSON.stringify(figures));
  assert.ok(times.replay_back_at_end_median_ms < 100, JSON.stringify(figures));
  assert.ok(times.step_back_at_end_median_ms < 200, JSON.stringify(figures));
  await page.close();
});

// The parser agrees with the file on the real run: one #free line per frame.
test('the real run has a #free line for every frame', () => {
  const parser = new CdParser();
  const store = new FrameStore();
  parser.push(fs.readFileSync(path.join(dir, 'run', 'map.cd'), 'utf8'));
  parser.finish();
  store.appendBatch(parser.takeBatch());
  assert.equal(store.frameCount, FRAMES);
  assert.equal(store.freeFrames, FRAMES);
});
