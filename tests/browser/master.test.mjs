// `stereomap master --serve` with the real thing: a Mosquitto broker of the test's own, the
// master, and `stereomap fleet-sim` publishing two robots while the page is open. The page must
// list a layer per robot, draw each robot's cells in its colour where the fleet frame puts
// them, follow new frames without reloading, toggle each robot and the master map, and say when
// the master stopped (SIGTERM: exit 0, everything written).
//
// The replayed run (written here): frame k has the robot at cell (k, 0) heading 0 and detects
// cells (k, 8) and (k, 9). fleet-sim puts robot sim000 at fleet pose (0, 0, 0) and sim001 at
// (5000 mm, 0, 0): its cells are (k + 50, 8) and (k + 50, 9) in the master map.

import { after, before, test } from 'node:test';
import assert from 'node:assert/strict';
import { spawn } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import {
  STEREOMAP_BIN, tempDir, cdText, startBroker, launchBrowser, screenshot, cellCentreOnCanvas,
  pixel, canvasSize, storeContents,
} from './helpers.mjs';
import { CdParser, FrameStore } from '../../stereomap/viewer/assets/cd.mjs';

const FRAMES = 40;      // per robot
const RATE_HZ = 5;      // 8 s of publishing: time for the page to join while it goes on
const BLACK = [0, 0, 0, 255];
const WHITE = [255, 255, 255, 255];
const UNKNOWN = [205, 205, 205, 255];  // the master map has no free space: the rest is unknown
const VIEW = { cxMm: 4500, cyMm: 850, pxPerM: 80 };  // cells 0 … 100 across, 8 px each

let dir;
let broker;
let master;
let masterErr = '';
let masterExit;
let sim;
let simExit;
let simOut = '';
let browser;
let page;

const rgb = (hex) => [1, 3, 5].map((i) => parseInt(hex.slice(i, i + 2), 16)).concat(255);
const cdFrames = (id) => {
  try {
    return (fs.readFileSync(path.join(dir, 'master', 'robots', id, 'map.cd'), 'utf8').match(/\n\n/g) || []).length;
  } catch {
    return 0;
  }
};
const state = (fn, arg) => page.evaluate(fn, arg);
const robotFrames = (id) => state((r) => {
  const layer = window.stereomapViewer.state.robots.get(r);
  return layer ? layer.store.frameCount : -1;
}, id);

async function cellPixel([i, j]) {
  await page.evaluate((v) => window.stereomapViewer.setView(v.cxMm, v.cyMm, v.pxPerM), VIEW);
  const size = await canvasSize(page, 'map');
  const { x, y } = cellCentreOnCanvas(VIEW, size, i, j);
  return pixel(page, 'map', x, y);
}

async function waitUntil(fn, what, timeoutMs = 30000) {
  const deadline = Date.now() + timeoutMs;
  while (!(await fn())) {
    if (Date.now() > deadline) throw new Error(`timed out: ${what}\nmaster: ${masterErr}`);
    await new Promise((r) => setTimeout(r, 50));
  }
}

before(async () => {
  dir = tempDir('stereomap-master-test-');
  const frames = [];
  for (let k = 0; k < 60; k++) frames.push({ pose: [k, 0, 0], objects: [{ d: 1000, cells: [[k, 8, 1], [k, 9, 1]] }] });
  fs.writeFileSync(path.join(dir, 'replay.cd'), cdText(frames));
  broker = await startBroker(path.join(dir, 'broker'));
  master = spawn(STEREOMAP_BIN, ['master', '--broker', broker.url, '-o', path.join(dir, 'master'),
    '--checkpoint-ms', '200', '--serve', '--port', '0'], { stdio: ['ignore', 'ignore', 'pipe'] });
  masterExit = new Promise((res) => master.on('exit', (code, signal) => res({ code, signal })));
  master.stderr.on('data', (d) => { masterErr += d; });
  await waitUntil(() => /live map at http/.test(masterErr) && /subscribed to/.test(masterErr),
    'the master serving and subscribed', 20000);
  browser = await launchBrowser();
});

after(async () => {
  if (browser) await browser.close();
  if (sim && sim.exitCode === null) sim.kill('SIGKILL');
  if (master && master.exitCode === null) master.kill('SIGKILL');
  if (broker) {
    broker.process.kill('SIGTERM');
    await broker.exited;
  }
  fs.rmSync(dir, { recursive: true, force: true });
});

test('the master page shows a layer per robot and follows them while they publish', async () => {
  sim = spawn(STEREOMAP_BIN, ['fleet-sim', '2', path.join(dir, 'replay.cd'), '--broker', broker.url,
    '--rate-hz', String(RATE_HZ), '--frames', String(FRAMES), '--spacing-mm', '5000'],
  { stdio: ['ignore', 'pipe', 'pipe'] });
  sim.stdout.on('data', (d) => { simOut += d; });
  simExit = new Promise((res) => sim.on('exit', (code) => res(code)));
  // Join while both robots are publishing.
  await waitUntil(() => cdFrames('sim000') >= 3 && cdFrames('sim001') >= 3, 'the first frames');
  page = await browser.context.newPage();
  page.on('pageerror', (e) => { throw e; });
  const url = /live map at (http:\/\/\S+)/.exec(masterErr)[1];
  await page.goto(url);
  await page.evaluate(() => window.stereomapViewer.ready);
  assert.equal(await state(() => window.stereomapViewer.state.info.master), true);
  await page.locator('#row-robot-sim000').waitFor({ state: 'visible' });
  await page.locator('#row-robot-sim001').waitFor({ state: 'visible' });
  const loaded = await state(() => window.stereomapViewer.state.loadGeneration);
  const early = await robotFrames('sim000');
  assert.ok(early >= 3 && early < FRAMES, `sim000 had ${early} frames when the page joined: not live`);
  await page.waitForFunction(() => document.getElementById('status').textContent === 'live');
  await screenshot(page, 'master-1-joined');

  // New frames arrive as events: more frames, the same load.
  await waitUntil(async () => (await robotFrames('sim000')) > early + 2, 'sim000 growing on the page');
  assert.equal(await state(() => window.stereomapViewer.state.loadGeneration), loaded,
    'the robots\' map.cd were read once; the new frames came as events');
  assert.equal(await simExit, 0, simOut);
  const sent = JSON.parse(simOut.trim().split('\n').pop());
  assert.equal(sent.acknowledged, 2 * FRAMES, simOut);
  await waitUntil(async () => (await robotFrames('sim000')) === FRAMES &&
    (await robotFrames('sim001')) === FRAMES, 'every frame on the page');
  assert.equal(await state(() => window.stereomapViewer.state.loadGeneration), loaded);
  assert.match(await page.textContent('#frame-label'), /^2 robots, 80 frames$/);
  assert.match(await page.textContent('#row-robot-sim001'), /robot sim001 40 frames/);

  // Each robot's cells in its colour, where its fleet pose puts them (sim001 50 cells along x);
  // the frames that came last (39) as well as the first.
  const colours = await state(() => Object.fromEntries(
    [...window.stereomapViewer.state.robots.values()].map((r) => [r.id, r.colour])));
  assert.notEqual(colours.sim000, colours.sim001);
  for (const k of [0, 20, FRAMES - 1]) {
    assert.deepEqual(await cellPixel([k, 8]), rgb(colours.sim000), `sim000 cell (${k}, 8)`);
    assert.deepEqual(await cellPixel([k + 50, 9]), rgb(colours.sim001), `sim001 cell (${k + 50}, 9)`);
  }
  await screenshot(page, 'master-2-all-frames');

  // The master map (map.pgm, reloaded after the checkpoints) holds both robots' cells: black
  // under a robot switched off, white with the master map off too.
  await page.waitForFunction(() => {
    const m = window.stereomapViewer.state.maps.overlay;
    return m && m.placed.widthMm >= 8900;
  }, null, { timeout: 20000 });
  await page.click('#layer-robot-sim000');
  assert.deepEqual(await cellPixel([20, 8]), BLACK, 'the master map under sim000');
  assert.deepEqual(await cellPixel([70, 8]), rgb(colours.sim001), 'sim001 still on');
  await screenshot(page, 'master-3-sim000-off');
  // The legend names the master map's greys (no free space) and the robots shown; the URL keeps
  // which robots are on, and a page opened on it shows the same.
  await page.evaluate(() => window.stereomapViewer.renderNow());
  const legend = await state(() => window.stereomapViewer.state.lastLegend.map.map((r) => r.label));
  assert.deepEqual(legend, ['master map: occupied', 'master map: unknown', 'robot sim001']);
  await page.waitForFunction(() => /layers=detections,path,overlay,fov,robot:sim001$/.test(location.hash));
  const hash = await state(() => location.hash);
  assert.doesNotMatch(hash, /frame=/, 'a master has no frame slider');
  const linked = await browser.context.newPage();
  try {
    await linked.goto(`${/live map at (http:\/\/\S+)/.exec(masterErr)[1]}${hash}`);
    await linked.evaluate(() => window.stereomapViewer.ready);
    await linked.locator('#row-robot-sim000').waitFor({ state: 'visible' });
    assert.equal(await linked.locator('#layer-robot-sim000').isChecked(), false);
    assert.equal(await linked.locator('#layer-robot-sim001').isChecked(), true);
    assert.equal(await linked.locator('#layer-overlay').isChecked(), true);
  } finally {
    await linked.close();
  }
  assert.deepEqual(await cellPixel([FRAMES, 8]), UNKNOWN, 'a frame never sent, in the master map');
  assert.deepEqual(await cellPixel([20, 12]), WHITE, 'outside the master map');
  await page.click('#layer-overlay');
  assert.deepEqual(await cellPixel([20, 8]), WHITE);
  assert.deepEqual(await cellPixel([FRAMES, 8]), WHITE);
  await page.click('#layer-robot-sim000');
  assert.deepEqual(await cellPixel([20, 8]), rgb(colours.sim000));
  // The tooltip names the robot's own cell.
  assert.match(await state(() => window.stereomapViewer.tooltipText(7050, 850)), /robot sim001: its cell \(20, 8\), hits 1/);

  // SIGTERM: everything written, exit 0, and the page is told.
  master.kill('SIGTERM');
  const { code } = await masterExit;
  assert.equal(code, 0, masterErr);
  await page.waitForFunction(() => /^master stopped: 80 frames$/.test(document.getElementById('status').textContent),
    null, { timeout: 10000 });
  assert.equal(cdFrames('sim000'), FRAMES);
  assert.equal(cdFrames('sim001'), FRAMES);
  // Each robot's layer, read from its map.cd when the page joined and then from the frames
  // tagged `#robot ID N` in the stream, is what the robot's finished map.cd gives.
  for (const id of ['sim000', 'sim001']) {
    const parser = new CdParser();
    parser.push(fs.readFileSync(path.join(dir, 'master', 'robots', id, 'map.cd'), 'utf8'));
    assert.equal(parser.finish().truncated, false);
    const file = new FrameStore();
    file.appendBatch(parser.takeBatch());
    const shown = await page.evaluate(`(${storeContents})(window.stereomapViewer.state.robots.get('${id}').store)`);
    assert.deepEqual(shown, storeContents(file), id);
  }
  await screenshot(page, 'master-4-stopped');
});
