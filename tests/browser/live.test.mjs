// Live mode: a producer (viewer_live_producer, standing in for `stereomap run --serve`) writes
// map.cd and pushes the same frames through viewer::LiveChannel; the page must show frames that
// arrive after it loaded, the latest images, the field of view, recover when it fell behind the
// channel's ring, and say when the run ended.
//
// Producer frame k (see live_producer.cpp): robot at cell (k, 0) heading 0; cells (k, 8) and
// (k, 9) detected and (k, 1) … (k, 7) seen free, except when k % 3 == 2 (no object, nothing
// free).

import { after, before, test } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { spawnSync } from 'node:child_process';
import {
  launchBrowser, startProducer, screenshot, tempDir, cellCentreOnCanvas, pixel, canvasSize, readPng,
  storeContents, ARTIFACTS, CHROMIUM,
} from './helpers.mjs';
import { CdParser, FrameStore } from '../../stereomap/viewer/assets/cd.mjs';

const BLACK = [0, 0, 0, 255];
const WHITE = [255, 255, 255, 255];
const FOV_TINT = [255, 242, 199, 255];
const RING = 16;  // frames the producer's channel holds

let dir;
let producer;
let browser;
let page;

const hasObject = (k) => k % 3 !== 2;

before(async () => {
  dir = tempDir('stereomap-live-test-');
  producer = await startProducer(dir, RING);
  producer.send('push 4');
  await producer.waitFor(/^PUSHED 4$/m);
  browser = await launchBrowser();
  page = await browser.context.newPage();
  page.on('pageerror', (e) => { throw e; });
  await page.goto(producer.url);
  await page.evaluate(() => window.stereomapViewer.ready);
});

after(async () => {
  if (browser) await browser.close();
  if (producer) {
    producer.process.stdin.end();
    const { code } = await producer.exited;
    assert.equal(code, 0, producer.stderr());
  }
  fs.rmSync(dir, { recursive: true, force: true });
});

// Centres the view on cell (i, 8) at 20 px per cell and reads the pixel of cell (i, j).
async function cellPixel([i, j], centreX = i) {
  await page.evaluate((cx) => window.stereomapViewer.setView(cx * 100, 500, 200), centreX);
  const size = await canvasSize(page, 'map');
  const { x, y } = cellCentreOnCanvas({ cxMm: centreX * 100, cyMm: 500, pxPerM: 200 }, size, i, j);
  return pixel(page, 'map', x, y);
}

const frameCount = () => page.evaluate(() => window.stereomapViewer.state.store.frameCount);
const loads = () => page.evaluate(() => window.stereomapViewer.state.loadGeneration);

async function waitFrames(n) {
  await page.waitForFunction((want) => window.stereomapViewer.state.store.frameCount === want &&
    window.stereomapViewer.state.frame === want - 1, n, { timeout: 10000 });
  await page.evaluate(() => window.stereomapViewer.renderNow());
}

test('the page starts from map.cd and is live', async () => {
  assert.equal(await frameCount(), 4);
  await page.waitForFunction(() => document.getElementById('status').textContent === 'live');
  assert.equal(await page.locator('#live-section').isVisible(), true);
  for (let k = 0; k < 4; k++) {
    assert.deepEqual(await cellPixel([k, 8], 2), hasObject(k) ? BLACK : WHITE, `frame ${k}`);
  }
  await screenshot(page, 'live-1-from-map-cd');
});

test('frames pushed after the page loaded appear without reloading', async () => {
  producer.send('push 3');
  await waitFrames(7);
  assert.equal(await loads(), 1, 'map.cd was read once; the new frames came as events');
  for (let k = 4; k < 7; k++) {
    assert.deepEqual(await cellPixel([k, 9], 4), hasObject(k) ? BLACK : WHITE, `frame ${k}`);
  }
  assert.equal(await page.locator('#frame-label').textContent(), 'frame 6 / 6');
  // Their #free lines came too, in the events' .cd text: frame 4's runs (y, x0, n) are rows 1 … 7.
  const free = await page.evaluate(() => {
    const store = window.stereomapViewer.state.store;
    const [a, b] = store.frameFree(4);
    return { frames: store.freeFrames, runs: Array.from(store.freeRuns.data.subarray(3 * a, 3 * b)) };
  });
  assert.equal(free.frames, 7);
  assert.deepEqual(free.runs, [1, 4, 1, 2, 4, 1, 3, 4, 1, 4, 4, 1, 5, 4, 1, 6, 4, 1, 7, 4, 1]);
  await screenshot(page, 'live-2-pushed');
});

test('the latest left image and disparity thumbnail are shown', async () => {
  // The producer's left image is 64 + k pixels wide for frame k; frame 6 was the last.
  await page.waitForFunction(() => document.getElementById('live-left').naturalWidth === 70);
  await page.waitForFunction(() => document.getElementById('live-disparity').naturalWidth === 32);
});

test('the field of view set by the producer is drawn at the current pose', async () => {
  assert.equal(await page.locator('#row-fov').isVisible(), false);
  producer.send('fov');
  await page.locator('#row-fov').waitFor({ state: 'visible' });
  await page.evaluate(() => window.stereomapViewer.renderNow());
  // Robot at (6, 0) heading 0, camera yaw 0, 60°, 1500 mm: (8, 0) is in view, (4, 0) behind.
  assert.deepEqual(await cellPixel([8, 0], 6), FOV_TINT);
  assert.deepEqual(await cellPixel([6, 6], 6), WHITE);
  await screenshot(page, 'live-3-fov');
});

test('a page that fell behind the ring reloads map.cd and goes on', async () => {
  // Simulate a page too slow for the producer: its stream stops while 40 frames go by (the
  // ring keeps 16), then it asks for the frame after the last it had.
  await page.evaluate(() => window.stereomapViewer.state.live.stop());
  producer.send('push 40');
  await producer.waitFor(/^PUSHED 47$/m);
  await page.evaluate(() => window.stereomapViewer.state.live.start(7));
  await waitFrames(47);
  assert.equal(await loads(), 2, 'the resync read map.cd again');
  for (const k of [30, 45, 46]) {
    assert.deepEqual(await cellPixel([k, 8]), hasObject(k) ? BLACK : WHITE, `frame ${k}`);
  }
  producer.send('push 2');
  await waitFrames(49);
  assert.equal(await loads(), 2);
  assert.deepEqual(await cellPixel([48, 8]), BLACK);
});

// A screenshot of a live run: `live=0` in the hash reads map.cd without the event stream, whose
// open request would keep headless Chromium's virtual time (and the screenshot) waiting forever.
test('live=0: map.cd as it is, no stream; a headless chromium --screenshot finishes and shows it', async () => {
  const other = await browser.context.newPage();
  try {
    await other.goto(`${producer.url}#live=0`);
    await other.evaluate(() => window.stereomapViewer.ready);
    assert.equal(await other.locator('#status').textContent(), 'not following the run (live=0 in the URL)');
    assert.equal(await other.evaluate(() => window.stereomapViewer.state.live), null);
    assert.equal(await other.evaluate(() => window.stereomapViewer.state.store.frameCount), 49);
    await other.waitForFunction(() => /live=0/.test(location.hash));
  } finally {
    await other.close();
  }
  const file = path.join(ARTIFACTS, 'live-5-headless-screenshot.png');
  fs.mkdirSync(ARTIFACTS, { recursive: true });
  fs.rmSync(file, { force: true });
  const profile = tempDir('stereomap-chromium-shot-');
  const started = Date.now();
  try {
    const r = spawnSync(CHROMIUM, ['--headless', '--no-sandbox', '--disable-gpu', '--no-first-run',
      `--user-data-dir=${profile}`, '--window-size=1200,800', `--screenshot=${file}`,
      '--virtual-time-budget=10000', `${producer.url}#x=1000&y=500&zoom=200&layers=detections&live=0`],
    { encoding: 'utf8', timeout: 60000 });
    assert.ok(fs.existsSync(file), `no screenshot after ${Date.now() - started} ms: exit ${r.status}, ${r.stderr}`);
  } finally {
    fs.rmSync(profile, { recursive: true, force: true });
  }
  const png = readPng(file);
  const size = await canvasSize(page, 'map');  // the same 1200×800 layout
  const view = { cxMm: 1000, cyMm: 500, pxPerM: 200 };
  for (let k = 5; k < 16; k++) {
    const { x, y } = cellCentreOnCanvas(view, size, k, 8);
    assert.deepEqual(png.rgba(Math.round(size.left + x), Math.round(size.top + y)), hasObject(k) ? BLACK : WHITE, `frame ${k}`);
  }
});

test('the page says when the run has finished', async () => {
  producer.send('close');
  await page.waitForFunction(() => document.getElementById('status').textContent === 'run finished: 49 frames');
  assert.equal(await frameCount(), 49);
  // What the page holds (map.cd read twice, then frames 47 and 48 from the stream) is what the
  // finished map.cd gives.
  const parser = new CdParser();
  parser.push(fs.readFileSync(path.join(dir, 'map.cd'), 'utf8'));
  assert.equal(parser.finish().truncated, false);
  const file = new FrameStore();
  file.appendBatch(parser.takeBatch());
  assert.deepEqual(await page.evaluate(`(${storeContents})(window.stereomapViewer.state.store)`),
    storeContents(file));
  await page.locator('#fit').click();
  await page.evaluate(() => window.stereomapViewer.renderNow());
  await screenshot(page, 'live-4-finished');
});
