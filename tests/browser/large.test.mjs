// A long run: 10,000 frames of map.cd (about 11 MB: more per frame than the thesis's ~800 bytes)
// must load without freezing the page. The figures (load time, longest main-thread task,
// replay time) are written to browser-artifacts/large-load.json and quoted in docs/viewer.md.

import { after, before, test } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import {
  ARTIFACTS, launchBrowser, startView, stopServer, screenshot, tempDir, cdText, seededRandom, roomLap,
  cellCentreOnCanvas, pixel, canvasSize,
} from './helpers.mjs';

const FRAMES = 10000;

// A robot driving laps of a 10 m × 6 m room (cells of 100 mm) and seeing its walls: 3 to 5
// objects per frame, 12 to 30 cells each. Deterministic (a fixed linear congruential generator).
function makeRun() {
  const rand = seededRandom(42);
  const lap = roomLap(0, 0, 100, 60);
  const frames = [];
  for (let k = 0; k < FRAMES; k++) {
    const pose = lap[k % lap.length];
    const objects = [];
    const n = 3 + Math.floor(rand() * 3);
    for (let o = 0; o < n; o++) {
      const cells = [];
      const len = 12 + Math.floor(rand() * 19);
      const x0 = pose[0] - 10 + Math.floor(rand() * 20);
      const y0 = pose[1] - 10 + Math.floor(rand() * 20);
      const horizontal = rand() < 0.5;
      for (let c = 0; c < len; c++) {
        cells.push([horizontal ? x0 + c : x0, horizontal ? y0 : y0 + c, Math.round(rand() * 10000) / 10000]);
      }
      objects.push({ d: 500 + Math.floor(rand() * 3000), cells });
    }
    frames.push({ pose, objects });
  }
  return frames;
}

let dir;
let server;
let browser;
let frames;

before(async () => {
  dir = tempDir('stereomap-large-test-');
  frames = makeRun();
  fs.writeFileSync(path.join(dir, 'map.cd'), cdText(frames));
  server = await startView(dir);
  browser = await launchBrowser();
});

after(async () => {
  if (browser) await browser.close();
  if (server) await stopServer(server);
  fs.rmSync(dir, { recursive: true, force: true });
});

test('a 10,000-frame map.cd loads without freezing the page', async () => {
  const bytes = fs.statSync(path.join(dir, 'map.cd')).size;
  const page = await browser.context.newPage();
  page.on('pageerror', (e) => { throw e; });
  // Long tasks (> 50 ms on the main thread) and painted frames while loading, recorded from
  // the first script on.
  await page.addInitScript(() => {
    window.__longTasks = [];
    new PerformanceObserver((list) => {
      for (const e of list.getEntries()) window.__longTasks.push([e.startTime, e.duration]);
    }).observe({ type: 'longtask', buffered: true });
    window.__paints = 0;
    window.__gaps = [];
    let last = 0;
    const tick = (now) => {
      window.__paints++;
      if (last) window.__gaps.push([last, now - last]);
      last = now;
      requestAnimationFrame(tick);
    };
    requestAnimationFrame(tick);
  });
  await page.goto(server.url);
  // Only what happens while map.cd is read counts (the page's own start-up comes before).
  const result = await page.evaluate(async () => {
    const r = await window.stereomapViewer.ready;
    const from = window.stereomapViewer.state.loadStartedAt;
    const during = (list) => list.filter(([start]) => start >= from).map(([, d]) => d);
    const gaps = during(window.__gaps);
    return {
      ...r,
      readyAtMs: performance.now(),
      paints: gaps.length,
      maxGap: gaps.length ? Math.max(...gaps) : 0,
      longTasks: during(window.__longTasks),
    };
  });
  assert.equal(result.frames, FRAMES);
  const cells = await page.evaluate(() => window.stereomapViewer.state.store.cellCount);
  const wantCells = frames.reduce((s, f) => s + f.objects.reduce((t, o) => t + o.cells.length, 0), 0);
  assert.equal(cells, wantCells);

  // Replaying from the first frame to the last rebuilds the raster from scratch.
  const replayMs = await page.evaluate(() => {
    const v = window.stereomapViewer;
    v.setFrame(0);
    const t0 = performance.now();
    v.setFrame(v.state.store.frameCount - 1);
    return performance.now() - t0;
  });
  const longTasks = result.longTasks;
  const longest = longTasks.length ? Math.max(...longTasks) : 0;

  // The last frame's cells are drawn: centre on one of them.
  const [x, y] = frames[FRAMES - 1].objects[0].cells[0];
  await page.evaluate(([cx, cy]) => window.stereomapViewer.setView(cx * 100 + 50, cy * 100 + 50, 200), [x, y]);
  const size = await canvasSize(page, 'map');
  const at = cellCentreOnCanvas({ cxMm: x * 100 + 50, cyMm: y * 100 + 50, pxPerM: 200 }, size, x, y);
  assert.deepEqual(await pixel(page, 'map', at.x, at.y), [0, 0, 0, 255]);
  await page.locator('#fit').click();
  await page.evaluate(() => window.stereomapViewer.renderNow());
  await screenshot(page, 'large-1-loaded');

  const figures = {
    frames: FRAMES,
    bytes,
    cells,
    load_ms: Math.round(result.loadMs),
    ready_after_navigation_ms: Math.round(result.readyAtMs),
    paints_during_load: result.paints,
    longest_paint_gap_ms: Math.round(result.maxGap),
    long_tasks: longTasks.length,
    longest_task_ms: Math.round(longest),
    replay_all_frames_ms: Math.round(replayMs),
  };
  fs.mkdirSync(ARTIFACTS, { recursive: true });
  fs.writeFileSync(path.join(ARTIFACTS, 'large-load.json'), `${JSON.stringify(figures, null, 2)}\n`);
  console.log(JSON.stringify(figures));
  // A frozen page shows as one long task and one long gap between painted frames. Measured
  // while map.cd loads (docs/viewer.md): longest task 77-240 ms, longest gap 83-367 ms, with
  // the shared 2-core machine at load average 10-12.6, where every thread gets a sixth of a
  // core. A second without a frame is a freeze whatever the load.
  assert.ok(result.paints >= 10, `the page painted ${result.paints} times while loading`);
  assert.ok(longest < 1000, `longest main-thread task ${longest} ms`);
  assert.ok(result.maxGap < 1000, `longest gap between painted frames ${result.maxGap} ms`);
  await page.close();
});
