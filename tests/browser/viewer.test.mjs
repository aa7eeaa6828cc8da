// The viewer on a finished run: `stereomap view` serves a run folder that this test writes, and
// Chromium shows it. Detected cells must be drawn where map.cd says, layers must toggle, the
// slider must replay frames, the tooltip must name the cell's hits and probability.

import { after, before, test } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { spawnSync } from 'node:child_process';
import {
  STEREOMAP_BIN, launchBrowser, startView, stopServer, screenshot, tempDir,
  cellCentreOnCanvas, pixel, canvasSize, readPng, ARTIFACTS, CHROMIUM,
} from './helpers.mjs';
import {
  FRAMES, writeRun, expectedCell, detectedCells, OVERLAY_GREY_CELL, SONAR_ONLY_CELL, GT_ONLY_CELL,
} from './fixture.mjs';

const BLACK = [0, 0, 0, 255];
const WHITE = [255, 255, 255, 255];
const FREE = [220, 236, 254, 255];      // map.pgm's 254, tinted (view.mjs LAYER_RGB.free)
const UNKNOWN = [205, 205, 205, 255];
// rgba(255, 196, 0, 0.22) over white, as Chromium blends it.
const FOV_TINT = [255, 242, 199, 255];
// 20 px per cell: cell centres are far from the grid lines on the cell edges.
const VIEW = { cxMm: 0, cyMm: 500, pxPerM: 200 };
const LAST = FRAMES.length - 1;

let dir;
let server;
let browser;
let page;

before(async () => {
  dir = tempDir('stereomap-view-test-');
  writeRun(dir);
  server = await startView(dir);
  browser = await launchBrowser();
  page = await browser.context.newPage();
  page.on('pageerror', (e) => { throw e; });
  await page.goto(server.url);
  await page.evaluate(() => window.stereomapViewer.ready);
  await page.evaluate((v) => window.stereomapViewer.setView(v.cxMm, v.cyMm, v.pxPerM), VIEW);
});

after(async () => {
  if (browser) await browser.close();
  if (server) {
    const { code } = await stopServer(server);
    // Ctrl-C is the normal way to stop the viewer: it exits cleanly with 0.
    assert.equal(code, 0, `stereomap view exited with ${code}: ${server.stderr()}`);
    assert.match(server.stdout(), /stopped/);
  }
  fs.rmSync(dir, { recursive: true, force: true });
});

async function cellPixel(canvasId, [i, j]) {
  const size = await canvasSize(page, canvasId);
  const view = await page.evaluate(() => {
    const v = window.stereomapViewer.state.view;
    return { cxMm: v.cxMm, cyMm: v.cyMm, pxPerM: v.pxPerM };
  });
  const { x, y } = cellCentreOnCanvas(view, size, i, j);
  return pixel(page, canvasId, x, y);
}

async function setChecked(id, on) {
  await page.locator(`#${id}`).setChecked(on);
  await page.evaluate(() => window.stereomapViewer.renderNow());
}

test('loads every layer of the run and reports the truncated last record', async () => {
  for (const row of ['detections', 'path', 'overlay', 'sonar', 'gt', 'fov']) {
    assert.equal(await page.locator(`#row-${row}`).isVisible(), true, `layer ${row} is offered`);
  }
  assert.equal(await page.locator('#compare-section').isVisible(), true);
  assert.equal(await page.locator('#frame-label').textContent(), `frame ${LAST} / ${LAST}`);
  const messages = await page.locator('#messages').textContent();
  assert.match(messages, /map\.cd: the last record is truncated/);
  assert.equal(await page.evaluate(() => window.stereomapViewer.state.store.frameCount), FRAMES.length);
  await screenshot(page, 'viewer-1-loaded');
});

test('detected cells are black where map.cd puts them, other cells white', async () => {
  const cells = detectedCells(LAST);
  assert.ok(cells.length > 10);
  for (const cell of cells) {
    assert.deepEqual(await cellPixel('map', cell), BLACK, `cell ${cell} is drawn`);
  }
  for (const cell of [[3, 4], [-5, 4], [4, 2], [-2, 7]]) {
    assert.deepEqual(await cellPixel('map', cell), WHITE, `cell ${cell} is empty`);
  }
});

test('robot path is blue at the robot cells', async () => {
  const [r, g, b] = await cellPixel('map', [0, 4]);
  assert.ok(b > 200 && r < 100 && g < 130, `path pixel ${[r, g, b]}`);
  await setChecked('layer-path', false);
  assert.deepEqual(await cellPixel('map', [0, 4]), WHITE);
  await setChecked('layer-path', true);
});

test('layers toggle: detections, overlay greys, ground truth, sonar', async () => {
  await setChecked('layer-detections', false);
  assert.deepEqual(await cellPixel('map', [5, 4]), WHITE);
  await screenshot(page, 'viewer-2-detections-off');
  await setChecked('layer-detections', true);
  assert.deepEqual(await cellPixel('map', [5, 4]), BLACK);

  await setChecked('layer-overlay', true);
  assert.deepEqual(await cellPixel('map', OVERLAY_GREY_CELL), [100, 100, 100, 255]);
  // Free (PGM 254) is tinted, so that it does not look like the white background around the map.
  assert.deepEqual(await cellPixel('map', [3, 4]), FREE);
  assert.deepEqual(await cellPixel('map', [-7, -2]), UNKNOWN);
  assert.deepEqual(await cellPixel('map', [-12, 2]), WHITE, 'outside map.pgm');
  await screenshot(page, 'viewer-3-overlay');
  await setChecked('layer-overlay', false);
  assert.deepEqual(await cellPixel('map', OVERLAY_GREY_CELL), WHITE);

  await setChecked('layer-gt', true);
  const [gr, gg, gb] = await cellPixel('map', GT_ONLY_CELL);
  assert.ok(gg > gr + 60 && gg > gb + 60, `ground truth is green: ${[gr, gg, gb]}`);
  await screenshot(page, 'viewer-4-ground-truth');
  await setChecked('layer-gt', false);
  assert.deepEqual(await cellPixel('map', GT_ONLY_CELL), WHITE);

  await setChecked('layer-sonar', true);
  assert.deepEqual(await cellPixel('map', SONAR_ONLY_CELL), [230, 120, 0, 255]);
  await screenshot(page, 'viewer-5-sonar-overlay');
});

// The legend's swatch centres must have the colour of what its row names, on the canvas itself
// (so that an exported PNG carries it).
async function legend(canvasId) {
  await page.evaluate(() => window.stereomapViewer.renderNow());
  const rows = await page.evaluate((id) => window.stereomapViewer.state.lastLegend[id], canvasId);
  const out = {};
  for (const r of rows) {
    out[r.label] = await pixel(page, canvasId, Math.floor(r.x + r.w / 2), Math.floor(r.y + r.h / 2));
  }
  return out;
}

test('the legend names what is drawn, with the colours drawn', async () => {
  await setChecked('layer-sonar', false);
  const base = await legend('map');
  assert.deepEqual(Object.keys(base), ['detected (map.cd)', 'robot path', 'camera field of view']);
  assert.deepEqual(base['detected (map.cd)'], BLACK);
  const [r, g, b] = base['robot path'];
  assert.ok(b > 200 && r < 100 && g < 130, `path swatch ${[r, g, b]}`);
  await setChecked('layer-overlay', true);
  await setChecked('layer-gt', true);
  await setChecked('layer-sonar', true);
  const all = await legend('map');
  assert.deepEqual(Object.keys(all), ['overlay: occupied', 'overlay: free', 'overlay: unknown',
    'sonar: occupied', 'ground truth: wall', 'detected (map.cd)', 'robot path', 'camera field of view']);
  assert.deepEqual(all['overlay: occupied'], BLACK);
  assert.deepEqual(all['overlay: free'], FREE);
  assert.deepEqual(all['overlay: unknown'], UNKNOWN);
  assert.deepEqual(all['sonar: occupied'], [230, 120, 0, 255]);
  assert.deepEqual(all['ground truth: wall'], [31, 157, 58, 255]);
  await screenshot(page, 'viewer-5b-legend');
  await setChecked('layer-overlay', false);
  await setChecked('layer-gt', false);
  await setChecked('layer-detections', false);
  assert.deepEqual(Object.keys(await legend('map')), ['sonar: occupied', 'robot path', 'camera field of view']);
  await setChecked('layer-detections', true);
});

test('the scale bar is as long as its label says; axes are labelled in metres', async () => {
  await page.evaluate(() => window.stereomapViewer.renderNow());
  const bar = await page.evaluate(() => window.stereomapViewer.state.lastScaleBar);
  // 200 px per metre: half a metre is 100 px, the longest 1-2-5 length within 120 px.
  assert.equal(bar.label, '50 cm');
  assert.equal(bar.x1 - bar.x0, 100);
  // The bar is dark from end to end on the canvas, and white just past its ends.
  for (const x of [bar.x0, bar.x0 + 50, bar.x1 - 1]) {
    const [r, g, b] = await pixel(page, 'map', x, bar.y + 1);
    assert.ok(r < 60 && g < 60 && b < 60, `scale bar at x ${x}: ${[r, g, b]}`);
  }
  assert.deepEqual(await pixel(page, 'map', bar.x0 - 3, bar.y + 1), WHITE);
  // The axis labels are metres: at 200 px per metre the grid line at x = 1 m is labelled "1"
  // (hundreds of mm would say "10"). Read back through the canvas's text calls.
  const labels = await page.evaluate(() => {
    const canvas = document.getElementById('map');
    const ctx = canvas.getContext('2d');
    const texts = [];
    const fillText = ctx.fillText;
    ctx.fillText = function (t, ...rest) {
      texts.push(String(t));
      return fillText.call(this, t, ...rest);
    };
    window.stereomapViewer.renderNow();
    ctx.fillText = fillText;
    return texts;
  });
  for (const t of ['-2', '-1', '0', '1', '2', 'x, y in metres']) assert.ok(labels.includes(t), `label ${t} in ${labels}`);
  assert.ok(!labels.includes('10'), 'no hundreds of mm');
});

test('side by side puts the sonar map in its own pane (fig. 4.2)', async () => {
  await page.locator('#compare-side').check();
  await page.waitForFunction(() => !document.getElementById('pane-sonar').hidden);
  await page.evaluate(() => window.stereomapViewer.renderNow());
  assert.deepEqual(await cellPixel('map-sonar', SONAR_ONLY_CELL), BLACK);  // greys: occupied
  assert.deepEqual(await cellPixel('map', SONAR_ONLY_CELL), WHITE);        // vision pane
  assert.deepEqual(await cellPixel('map', [5, 4]), BLACK);
  await screenshot(page, 'viewer-6-side-by-side');
  await page.locator('#compare-overlay').check();
  await setChecked('layer-sonar', false);
});

test('the slider replays the run frame by frame', async () => {
  await page.locator('#frame').fill('2');
  await page.evaluate(() => window.stereomapViewer.renderNow());
  assert.equal(await page.locator('#frame-label').textContent(), `frame 2 / ${LAST}`);
  for (const cell of detectedCells(2)) assert.deepEqual(await cellPixel('map', cell), BLACK);
  // (5, 4) is first hit in frame 4; at frame 2 it lies in the camera's field of view (tinted).
  assert.deepEqual(await cellPixel('map', [5, 4]), FOV_TINT, 'frame 4 is not shown yet');
  assert.deepEqual(await cellPixel('map', [-5, 5]), WHITE);
  await screenshot(page, 'viewer-7-frame-2');
  // Frame 3 detected nothing; arrow keys step.
  await page.locator('#map').focus();
  await page.keyboard.press('ArrowRight');
  await page.keyboard.press('ArrowRight');
  await page.keyboard.press('ArrowRight');
  await page.evaluate(() => window.stereomapViewer.renderNow());
  assert.equal(await page.locator('#frame-label').textContent(), `frame 5 / ${LAST}`);
  assert.deepEqual(await cellPixel('map', [-5, 5]), BLACK);
  assert.deepEqual(await cellPixel('map', [5, 9]), WHITE, 'first hit in frame 8');
});

test('the camera field of view is drawn at the current pose', async () => {
  // Frame 2: robot at cell (0, 2) heading 90°, camera yaw 270 (summary.json): it looks along +x,
  // 60° wide, 1500 mm far.
  await page.locator('#frame').fill('2');
  await page.evaluate(() => window.stereomapViewer.renderNow());
  assert.deepEqual(await cellPixel('map', [3, 2]), FOV_TINT, 'in front of the camera');
  assert.deepEqual(await cellPixel('map', [3, 5]), WHITE, 'outside the 60° wedge');
  assert.deepEqual(await cellPixel('map', [-3, 2]), WHITE, 'behind the camera');
  assert.deepEqual(await cellPixel('map', [17, 2]), WHITE, 'beyond the range');
  await setChecked('layer-fov', false);
  assert.deepEqual(await cellPixel('map', [3, 2]), WHITE);
  await setChecked('layer-fov', true);
});

test('play runs to the last frame and stops', async () => {
  await page.locator('#frame').fill('0');
  await page.locator('#play').click();
  await page.waitForFunction((last) => window.stereomapViewer.state.frame === last &&
    !window.stereomapViewer.state.playing, LAST, { timeout: 10000 });
  await page.evaluate(() => window.stereomapViewer.renderNow());
  assert.deepEqual(await cellPixel('map', [5, 9]), BLACK);
});

test('hovering a cell shows its coordinates, hit count and probability', async () => {
  const cell = [5, 2];
  const want = expectedCell(...cell, LAST);
  assert.equal(want.hits, 2);
  const size = await canvasSize(page, 'map');
  const { x, y } = cellCentreOnCanvas(VIEW, size, ...cell);
  await page.mouse.move(size.left + x, size.top + y);
  const tip = page.locator('#tooltip');
  await tip.waitFor({ state: 'visible' });
  const text = await tip.textContent();
  assert.match(text, /cell \(5, 2\)/);
  assert.match(text, /x 500…600 mm, y 200…300 mm/);
  assert.match(text, new RegExp(`hits ${want.hits} · p ${want.p.toFixed(4)}`));
  assert.match(text, /overlay p 1\.00 \(occupied\)/);
  await screenshot(page, 'viewer-8-tooltip');
  // A cell never detected says so.
  const empty = cellCentreOnCanvas(VIEW, size, 3, 4);
  await page.mouse.move(size.left + empty.x, size.top + empty.y);
  assert.match(await tip.textContent(), /cell \(3, 4\)[\s\S]*not detected \(hits 0\)/);
  await page.mouse.move(5, 5);
});

test('wheel zooms about the cursor and dragging pans', async () => {
  const size = await canvasSize(page, 'map');
  const at = { x: size.left + 300, y: size.top + 200 };
  const worldBefore = await page.evaluate(([x, y]) => window.stereomapViewer.state.view.toWorld(x, y), [300, 200]);
  await page.mouse.move(at.x, at.y);
  await page.mouse.wheel(0, -300);
  await page.waitForFunction((p) => window.stereomapViewer.state.view.pxPerM > p, VIEW.pxPerM);
  const after = await page.evaluate(([x, y]) => ({
    world: window.stereomapViewer.state.view.toWorld(x, y),
    pxPerM: window.stereomapViewer.state.view.pxPerM,
  }), [300, 200]);
  assert.ok(after.pxPerM > VIEW.pxPerM * 1.2);
  assert.ok(Math.abs(after.world[0] - worldBefore[0]) < 1 && Math.abs(after.world[1] - worldBefore[1]) < 1,
    'the point under the cursor stays put');
  const cBefore = await page.evaluate(() => [window.stereomapViewer.state.view.cxMm, window.stereomapViewer.state.view.cyMm]);
  await page.mouse.down();
  await page.mouse.move(at.x + 100, at.y + 50, { steps: 5 });
  await page.mouse.up();
  const cAfter = await page.evaluate(() => [window.stereomapViewer.state.view.cxMm, window.stereomapViewer.state.view.cyMm]);
  const mmPerPx = 1000 / after.pxPerM;
  assert.ok(Math.abs((cBefore[0] - cAfter[0]) - 100 * mmPerPx) < 1, 'dragged right: the centre moves left');
  assert.ok(Math.abs((cAfter[1] - cBefore[1]) - 50 * mmPerPx) < 1, 'dragged down: the centre moves up');
  await screenshot(page, 'viewer-9-zoomed');
});

test('a two-finger pinch zooms (touch)', async () => {
  const size = await canvasSize(page, 'map');
  const before = await page.evaluate(() => window.stereomapViewer.state.view.pxPerM);
  const cdp = await browser.context.newCDPSession(page);
  const cx = size.left + size.width / 2;
  const cy = size.top + size.height / 2;
  const touch = (type, spread) => cdp.send('Input.dispatchTouchEvent', {
    type,
    touchPoints: type === 'touchEnd' ? [] : [
      { x: cx - spread, y: cy, id: 1 },
      { x: cx + spread, y: cy, id: 2 },
    ],
  });
  await touch('touchStart', 40);
  for (const spread of [50, 60, 70, 80]) await touch('touchMove', spread);
  await touch('touchEnd', 0);
  const after = await page.evaluate(() => window.stereomapViewer.state.view.pxPerM);
  assert.ok(after > before * 1.5, `pinch zoomed from ${before} to ${after}`);
  await cdp.detach();
});

test('the summary panel shows summary.json', async () => {
  const text = await page.locator('#summary').textContent();
  assert.match(text, /frames\s*10/);
  assert.match(text, /fps\s*12\.5\s*frames\/s/);
  assert.match(text, /bytes per frame\s*812/);
  assert.match(text, /input: corridor-sim/);
  assert.match(text, /match\s*40\.2\s*39\.9\s*55\.1/);
  // Fit back for a full picture of the run.
  await page.locator('#fit').click();
  await page.locator('#layer-overlay').setChecked(true);
  await page.evaluate(() => window.stereomapViewer.renderNow());
  await screenshot(page, 'viewer-10-summary-fit');
});

test('the URL keeps frame, centre, zoom and layers, without a history entry per change', async () => {
  const historyBefore = await page.evaluate(() => history.length);
  await page.evaluate(() => window.stereomapViewer.setView(100, 500, 200));
  await page.locator('#frame').fill('4');
  await setChecked('layer-overlay', false);
  await setChecked('layer-path', false);
  await setChecked('layer-fov', false);
  await setChecked('layer-gt', true);
  const want = '#frame=4&x=100&y=500&zoom=200&layers=detections,gt';
  await page.waitForFunction((h) => location.hash === h, want, { timeout: 5000 })
    .catch(async () => assert.fail(`hash ${await page.evaluate(() => location.hash)}, want ${want}`));
  // The wheel and the slider change it again, in place.
  await page.mouse.move(400, 300);
  await page.mouse.wheel(0, -100);
  await page.waitForFunction(() => !/zoom=200&/.test(location.hash), null, { timeout: 5000 });
  assert.equal(await page.evaluate(() => history.length), historyBefore, 'replaceState, not pushState');
  await page.evaluate((v) => window.stereomapViewer.setView(v.cxMm, v.cyMm, v.pxPerM), VIEW);
  await page.locator('#frame').fill(String(LAST));
  // The last frame is left out (it follows new frames).
  await page.waitForFunction(() => location.hash === '#x=0&y=500&zoom=200&layers=detections,gt');

  // A new page opened on the link shows that view: frame 4, the centre and zoom (no fit), only
  // the detections and the ground truth.
  const other = await browser.context.newPage();
  try {
    await other.goto(`${server.url}${want}`);
    await other.evaluate(() => window.stereomapViewer.ready);
    await other.evaluate(() => window.stereomapViewer.renderNow());
    const view = await other.evaluate(() => {
      const v = window.stereomapViewer.state.view;
      return { cxMm: v.cxMm, cyMm: v.cyMm, pxPerM: v.pxPerM };
    });
    assert.deepEqual(view, { cxMm: 100, cyMm: 500, pxPerM: 200 });
    assert.equal(await other.locator('#frame-label').textContent(), `frame 4 / ${LAST}`);
    for (const [name, on] of Object.entries({ detections: true, path: false, overlay: false, sonar: false, gt: true, fov: false })) {
      assert.equal(await other.locator(`#layer-${name}`).isChecked(), on, `layer ${name}`);
    }
    const at = async (cell) => {
      const size = await canvasSize(other, 'map');
      const { x, y } = cellCentreOnCanvas(view, size, ...cell);
      return pixel(other, 'map', x, y);
    };
    assert.deepEqual(await at([5, 4]), BLACK, 'hit in frame 4');
    const [r, g, b] = await at([5, 6]);
    assert.ok(g > r + 60 && g > b + 60, `(5, 6): first hit in frame 5, so only the green wall: ${[r, g, b]}`);
    assert.deepEqual(await at([0, 2]), WHITE, 'no path');
    assert.equal(await other.evaluate(() => location.hash), want, 'the hash is kept as it came');
    await screenshot(other, 'viewer-11-from-link');
    // A hash pasted into the address bar (the same page: hashchange): side by side opens the
    // sonar pane, no frame goes to the last one.
    await other.goto(`${server.url}#x=0&y=500&zoom=200&layers=detections&compare=side`);
    await other.evaluate(() => window.stereomapViewer.ready);
    assert.equal(await other.locator('#pane-sonar').isVisible(), true);
    assert.equal(await other.locator('#frame-label').textContent(), `frame ${LAST} / ${LAST}`);
    assert.equal(await other.locator('#layer-gt').isChecked(), false);
  } finally {
    await other.close();
  }
});

test('Save PNG downloads the map as shown, legend and scale bar included', async () => {
  await page.evaluate((v) => window.stereomapViewer.setView(v.cxMm, v.cyMm, v.pxPerM), VIEW);
  await setChecked('layer-path', true);
  const save = async (name) => {
    const [download] = await Promise.all([page.waitForEvent('download'), page.locator('#export').click()]);
    const file = path.join(ARTIFACTS, name);
    fs.mkdirSync(ARTIFACTS, { recursive: true });
    await download.saveAs(file);
    return { png: readPng(file), name: download.suggestedFilename() };
  };
  const { png, name } = await save('viewer-12-export.png');
  assert.equal(name, `${path.basename(dir)}-frame-${LAST}.png`);
  const size = await canvasSize(page, 'map');
  // The canvas's own pixels (its CSS size rounded; device scale 1).
  const pixels = await page.evaluate(() => [document.getElementById('map').width, document.getElementById('map').height]);
  assert.deepEqual([png.width, png.height], pixels);
  assert.ok(Math.abs(png.width - size.width) <= 1 && Math.abs(png.height - size.height) <= 1);
  for (const cell of detectedCells(LAST)) {
    const { x, y } = cellCentreOnCanvas(VIEW, size, ...cell);
    assert.deepEqual(png.rgba(x, y), BLACK, `cell ${cell} in the PNG`);
  }
  const empty = cellCentreOnCanvas(VIEW, size, 3, 4);
  assert.deepEqual(png.rgba(empty.x, empty.y), WHITE);
  // The PNG is the canvas: every 7th pixel of each 7th row equal.
  const canvasSample = await page.evaluate(() => {
    const c = document.getElementById('map');
    const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
    const out = [];
    for (let y = 0; y < c.height; y += 7) for (let x = 0; x < c.width; x += 7) out.push(d.slice(4 * (y * c.width + x), 4 * (y * c.width + x) + 4).join());
    return out;
  });
  const pngSample = [];
  for (let y = 0; y < png.height; y += 7) for (let x = 0; x < png.width; x += 7) pngSample.push(png.rgba(x, y).join());
  const differing = pngSample.filter((v, k) => v !== canvasSample[k]).length;
  assert.equal(differing, 0, `${differing} of ${pngSample.length} sampled pixels differ from the canvas`);
  // The legend and the scale bar are in it.
  const legendRows = await page.evaluate(() => window.stereomapViewer.state.lastLegend.map);
  assert.deepEqual(legendRows.map((r) => r.label), ['ground truth: wall', 'detected (map.cd)', 'robot path']);
  const gt = legendRows[0];
  const [r, g, b] = png.rgba(gt.x + 6, gt.y + 6);
  assert.ok(g > r + 60 && g > b + 60, `legend's ground truth swatch in the PNG: ${[r, g, b]}`);
  assert.deepEqual(png.rgba(legendRows[1].x + 6, legendRows[1].y + 6), BLACK);
  const bar = await page.evaluate(() => window.stereomapViewer.state.lastScaleBar);
  const [br, bg, bb] = png.rgba(bar.x0 + 50, bar.y + 1);
  assert.ok(br < 60 && bg < 60 && bb < 60, `scale bar in the PNG: ${[br, bg, bb]}`);

  // Side by side: both panes, the sonar map on the left.
  await setChecked('layer-sonar', true);
  await page.locator('#compare-side').check();
  await page.waitForFunction(() => !document.getElementById('pane-sonar').hidden);
  const side = (await save('viewer-13-export-side.png')).png;
  const left = await canvasSize(page, 'map-sonar');
  const right = await canvasSize(page, 'map');
  const panes = await page.evaluate(() => ['map-sonar', 'map'].map((id) => document.getElementById(id).width));
  assert.equal(side.width, panes[0] + panes[1]);
  assert.ok(Math.abs(side.width - (left.width + right.width)) <= 2);
  const view = await page.evaluate(() => {
    const v = window.stereomapViewer.state.view;
    return { cxMm: v.cxMm, cyMm: v.cyMm, pxPerM: v.pxPerM };
  });
  const s = cellCentreOnCanvas(view, left, ...SONAR_ONLY_CELL);
  assert.deepEqual(side.rgba(s.x, s.y), BLACK, 'the sonar pane (greys: occupied)');
  const v = cellCentreOnCanvas(view, right, 5, 4);
  assert.deepEqual(side.rgba(panes[0] + v.x, v.y), BLACK, 'the vision pane, to its right');
  await page.locator('#compare-overlay').check();
  await setChecked('layer-sonar', false);
});

test('a fetch that fails or times out says so, not "no summary.json"', async () => {
  const other = await browser.context.newPage();
  try {
    await other.addInitScript(() => { window.stereomapFetchTimeoutMs = 500; });
    await other.route('**/run/summary.json', () => {});  // never answered
    await other.route('**/run/sonar.yaml', (route) => route.abort('failed'));
    await other.route('**/run/gt/map.yaml', (route) => route.fulfill({ status: 500, body: 'boom' }));
    await other.goto(server.url);
    await other.evaluate(() => window.stereomapViewer.ready);
    const summary = await other.locator('#summary').textContent();
    assert.equal(summary, 'summary.json timed out (no answer within 0.5 s).');
    const messages = await other.locator('#messages').textContent();
    assert.match(messages, /summary\.json timed out \(no answer within 0\.5 s\)/);
    assert.match(messages, /sonar\.yaml could not be fetched \(Failed to fetch: the server stopped or the network failed\)/);
    assert.match(messages, /gt\/map\.yaml answered HTTP 500/);
    // What did load is shown.
    assert.equal(await other.locator('#row-overlay').isVisible(), true);
    assert.equal(await other.locator('#row-sonar').isVisible(), false);
    assert.equal(await other.locator('#frame-label').textContent(), `frame ${LAST} / ${LAST}`);
    await screenshot(other, 'viewer-14-fetch-failures');
  } finally {
    await other.close();
  }
});

// `chromium --headless --screenshot --virtual-time-budget=…` is how a page is captured for a
// report. Virtual time runs ahead while the page waits for nothing it counts (a Worker is not
// counted), so a map parsed only in a Worker was captured empty.
test('a headless chromium --screenshot shows the map: walls black where map.cd has them', async () => {
  const hash = '#x=0&y=500&zoom=200&layers=detections,gt';
  const file = path.join(ARTIFACTS, 'viewer-15-headless-screenshot.png');
  fs.mkdirSync(ARTIFACTS, { recursive: true });
  fs.rmSync(file, { force: true });
  const profile = tempDir('stereomap-chromium-shot-');
  try {
    const r = spawnSync(CHROMIUM, ['--headless', '--no-sandbox', '--disable-gpu', '--no-first-run',
      `--user-data-dir=${profile}`, '--window-size=1200,800', `--screenshot=${file}`,
      '--virtual-time-budget=10000', `${server.url}${hash}`], { encoding: 'utf8', timeout: 60000 });
    assert.ok(fs.existsSync(file), `no screenshot: exit ${r.status}, ${r.stderr}`);
  } finally {
    fs.rmSync(profile, { recursive: true, force: true });
  }
  const png = readPng(file);
  assert.deepEqual([png.width, png.height], [1200, 800]);
  // Where the canvas is in a 1200×800 window, from the same page in the test's browser (same
  // Chromium, same CSS).
  const other = await browser.context.newPage();
  let size;
  try {
    await other.setViewportSize({ width: 1200, height: 800 });
    await other.goto(`${server.url}${hash}`);
    await other.evaluate(() => window.stereomapViewer.ready);
    size = await canvasSize(other, 'map');
  } finally {
    await other.close();
  }
  const view = { cxMm: 0, cyMm: 500, pxPerM: 200 };
  const at = (i, j) => {
    const { x, y } = cellCentreOnCanvas(view, size, i, j);
    return png.rgba(Math.round(size.left + x), Math.round(size.top + y));
  };
  for (const cell of detectedCells(LAST)) assert.deepEqual(at(...cell), BLACK, `map.cd cell ${cell}`);
  // The ground truth's walls where map.cd has nothing: green, so the black is map.cd's.
  for (const cell of [[-5, 4], [-5, 0], [5, 11]]) {
    const [r, g, b] = at(...cell);
    assert.ok(g > r + 60 && g > b + 60, `ground truth at ${cell}: ${[r, g, b]}`);
  }
  for (const cell of [[3, 4], [-2, 7], [0, 4]]) assert.deepEqual(at(...cell), WHITE, `empty cell ${cell}`);
});

test('a missing OUTDIR is one clear line and exit code 2', () => {
  const r = spawnSync(STEREOMAP_BIN, ['view', '/nonexistent/run', '--port', '0'], { encoding: 'utf8' });
  assert.equal(r.status, 2);
  assert.equal(r.stderr,
    'stereomap view: /nonexistent/run: no such folder (OUTDIR must be a run\'s output folder)\n');
});

test('a port out of range is refused by the option parser', () => {
  const r = spawnSync(STEREOMAP_BIN, ['view', dir, '--port', '70000'], { encoding: 'utf8' });
  assert.equal(r.status, 2);
  assert.match(r.stderr, /--port/);
});
