// A finished run's camera thumbnails: `stereomap run --save-thumbnails` on a short simulated
// corridor, `stereomap view` on its folder, and the page's images panel following the slider
// (thumbs.mjs). A run without thumbnails shows no panel.

import { after, before, test } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { STEREOMAP_BIN, launchBrowser, startView, stopServer, screenshot, tempDir } from './helpers.mjs';
import { writeRun } from './fixture.mjs';

const FRAMES = 12;
let dir;
let server;
let browser;
let page;
const requested = [];  // paths of /run/thumbs/ requests, in order

before(async () => {
  dir = tempDir('stereomap-thumbs-test-');
  execFileSync(STEREOMAP_BIN, ['simulate', '--scene', 'corridor', '--frames', String(FRAMES),
    '--seed', '7', '-o', path.join(dir, 'data')], { stdio: 'ignore' });
  execFileSync(STEREOMAP_BIN, ['run', path.join(dir, 'data'), '-o', path.join(dir, 'run'),
    '--save-thumbnails', '-q'], { stdio: 'ignore' });
  server = await startView(path.join(dir, 'run'));
  browser = await launchBrowser();
  page = await browser.context.newPage();
  page.on('pageerror', (e) => { throw e; });
  page.on('request', (r) => {
    const p = new URL(r.url()).pathname;
    if (p.startsWith('/run/thumbs/')) requested.push(p);
  });
  await page.goto(server.url);
  await page.evaluate(() => window.stereomapViewer.ready);
});

after(async () => {
  if (browser) await browser.close();
  if (server) await stopServer(server);
  fs.rmSync(dir, { recursive: true, force: true });
});

// The panel's two images once they show `frame`: their URLs and decoded sizes.
async function shown(frame) {
  await page.waitForFunction((f) => ['thumb-left', 'thumb-disparity'].every((id) => {
    const img = document.getElementById(id);
    return img.dataset.frame === String(f) && img.complete;
  }), frame, { timeout: 10000 });
  return page.evaluate(() => ['thumb-left', 'thumb-disparity'].map((id) => {
    const img = document.getElementById(id);
    return { path: new URL(img.src).pathname, width: img.naturalWidth, height: img.naturalHeight };
  }));
}

async function slide(frame) {
  await page.evaluate((f) => {
    const s = document.getElementById('frame');
    s.value = String(f);
    s.dispatchEvent(new Event('input'));
  }, frame);
}

test('the panel shows the last frame, loaded, at the names summary.json gives', async () => {
  assert.equal(await page.locator('#thumbs-section').isVisible(), true);
  const summary = JSON.parse(fs.readFileSync(path.join(dir, 'run', 'summary.json'), 'utf8'));
  assert.equal(summary.thumbnails.frames, FRAMES);
  const [left, disparity] = await shown(FRAMES - 1);
  assert.equal(left.path, `/run/thumbs/0000${FRAMES - 1}-left.jpg`);
  assert.equal(disparity.path, `/run/thumbs/0000${FRAMES - 1}-disparity.png`);
  assert.ok(left.width > 0 && left.width <= 320, `left image ${left.width} px wide`);
  assert.equal(disparity.width, left.width);
  assert.equal(await page.textContent('#thumbs-frame'), `frame ${FRAMES - 1}`);
  await screenshot(page, 'thumbnails-1-last-frame');
});

test('moving the slider shows that frame\'s images', async () => {
  await slide(3);
  const [left, disparity] = await shown(3);
  assert.equal(left.path, '/run/thumbs/000003-left.jpg');
  assert.equal(disparity.path, '/run/thumbs/000003-disparity.png');
  assert.ok(left.width > 0 && disparity.width > 0, 'both decoded');
  assert.equal(await page.textContent('#thumbs-frame'), 'frame 3');
  await screenshot(page, 'thumbnails-2-frame-3');
});

test('a fast slide skips frames instead of loading each one', async () => {
  const before = requested.length;
  // Eleven moves in one task: the page can only start the first load before the last move.
  await page.evaluate(() => {
    const s = document.getElementById('frame');
    for (let f = 0; f <= 10; f++) {
      s.value = String(f);
      s.dispatchEvent(new Event('input'));
    }
  });
  const [left] = await shown(10);
  assert.equal(left.path, '/run/thumbs/000010-left.jpg');
  const during = requested.slice(before);
  // At most the first move's pair and the last's.
  assert.ok(during.length <= 4, `requested ${during.join(' ')}`);
  assert.ok(during.includes('/run/thumbs/000010-left.jpg'));
});

test('a link with #frame= opens on that frame\'s images', async () => {
  const other = await browser.context.newPage();
  await other.goto(`${server.url}#frame=5`);
  await other.evaluate(() => window.stereomapViewer.ready);
  await other.waitForFunction(() => document.getElementById('thumb-left').dataset.frame === '5' &&
    document.getElementById('thumb-left').naturalWidth > 0, null, { timeout: 10000 });
  assert.equal(await other.textContent('#frame-label'), `frame 5 / ${FRAMES - 1}`);
  await other.close();
});

test('a run without thumbnails shows no panel and asks for none', async () => {
  const plain = tempDir('stereomap-thumbs-none-');
  writeRun(plain);
  const view = await startView(plain);
  const other = await browser.context.newPage();
  const asked = [];
  other.on('request', (r) => { if (new URL(r.url()).pathname.startsWith('/run/thumbs/')) asked.push(r.url()); });
  await other.goto(view.url);
  await other.evaluate(() => window.stereomapViewer.ready);
  await other.evaluate(() => window.stereomapViewer.setFrame(2));
  assert.equal(await other.locator('#thumbs-section').isVisible(), false);
  assert.deepEqual(asked, []);
  await other.close();
  await stopServer(view);
  fs.rmSync(plain, { recursive: true, force: true });
});
