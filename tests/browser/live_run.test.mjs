// Live mode with the real thing: `stereomap run DATA --serve --realtime` on a short simulated
// corridor, the page open while it maps. The frames the page knows must grow while the run is
// going, and end as many as map.cd holds; each frame event must carry the bytes map.cd holds for
// that frame (records and #free line), and the page fed them must hold what map.cd gives.

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { spawn, execFileSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { STEREOMAP_BIN, tempDir, launchBrowser, screenshot, storeContents } from './helpers.mjs';
import { CdParser, FrameStore } from '../../stereomap/viewer/assets/cd.mjs';

const FRAMES = 80;  // 8 s at the simulated 10 Hz: time for the page to join
let dir;
let run;
let browser;

function frameCount(label) {
  const m = /frame (\d+) \/ (\d+)/.exec(label);
  return m ? Number(m[2]) + 1 : 0;
}

before(() => {
  dir = tempDir('stereomap-live-run-');
  execFileSync(STEREOMAP_BIN, ['simulate', '--scene', 'corridor', '--frames', String(FRAMES),
    '-o', path.join(dir, 'data')], { stdio: 'ignore' });
  return launchBrowser().then((b) => { browser = b; });
});

after(async () => {
  if (browser) await browser.close();
  if (run && run.exitCode === null) run.kill('SIGKILL');
  fs.rmSync(dir, { recursive: true, force: true });
});

test('the page shows the map growing while run --serve maps', async () => {
  const out = path.join(dir, 'run');
  run = spawn(STEREOMAP_BIN, ['run', path.join(dir, 'data'), '-o', out, '--serve', '--port', '0',
    '--realtime', '-q'], { stdio: ['ignore', 'ignore', 'pipe'] });
  let err = '';
  const exited = new Promise((res) => run.on('exit', (code) => res(code)));
  const url = await new Promise((resolve, reject) => {
    const timer = setTimeout(() => reject(new Error(`no live URL in: ${err}`)), 20000);
    run.stderr.on('data', (d) => {
      err += d;
      const m = /live map at (http:\/\/\S+)/.exec(err);
      if (m) {
        clearTimeout(timer);
        resolve(m[1]);
      }
    });
  });
  const page = await browser.context.newPage();
  await page.goto(url);
  await page.waitForFunction(() => window.stereomapViewer !== undefined, null, { timeout: 20000 });
  await page.evaluate(() => window.stereomapViewer.ready);
  // Every frame event from the first, as the browser's EventSource hands them to a page.
  await page.evaluate(() => {
    const got = { frames: [], ended: false };
    window.liveRunTest = got;
    const source = new EventSource('/live/events?from=0');
    source.addEventListener('frame', (e) => got.frames.push([Number(e.lastEventId), e.data]));
    source.addEventListener('end', () => {
      got.ended = true;
      source.close();
    });
  });
  const label = () => page.textContent('#frame-label');
  // Some frames arrive, and more follow while the run is still going.
  await page.waitForFunction(() => /frame \d+ \/ ([3-9]|\d\d+)/.test(
    document.querySelector('#frame-label').textContent), null, { timeout: 20000 });
  const early = frameCount(await label());
  assert.ok(early < FRAMES, `already all ${early} frames: the run was not live`);
  await screenshot(page, 'live-run-during');
  await page.waitForFunction((n) => {
    const m = /frame (\d+) \/ (\d+)/.exec(document.querySelector('#frame-label').textContent);
    return m && Number(m[2]) + 1 > n;
  }, early, { timeout: 20000 });
  const code = await exited;
  assert.equal(code, 0, err);
  await screenshot(page, 'live-run-end');
  // The file read with the page's own parser: every frame there, none cut short.
  const cd = fs.readFileSync(path.join(out, 'map.cd'), 'utf8');
  const parser = new CdParser();
  const store = new FrameStore();
  parser.push(cd);
  const end = parser.finish();
  store.appendBatch(parser.takeBatch());
  assert.equal(end.truncated, false, end.message);
  assert.equal(store.frameCount, FRAMES);
  assert.equal(store.freeFrames, FRAMES, 'the run keeps the overlay: a #free line a frame');
  assert.ok(frameCount(await label()) <= FRAMES);

  // The events, one a frame in order, are map.cd's bytes after its header (EventSource drops
  // each text's last line end, which the page puts back).
  await page.waitForFunction(() => window.liveRunTest.ended, null, { timeout: 10000 });
  const events = await page.evaluate(() => window.liveRunTest.frames);
  assert.deepEqual(events.map(([id]) => id), [...Array(FRAMES).keys()]);
  assert.equal(events.map(([, data]) => `${data}\n`).join(''), cd.slice(cd.indexOf('\n') + 1));

  // The page read map.cd once, when it joined, and took the later frames from the events: its
  // store is the one map.cd gives, cells and #free lines.
  await page.waitForFunction((n) => window.stereomapViewer.state.store.frameCount === n, FRAMES);
  assert.equal(await page.evaluate(() => window.stereomapViewer.state.loadGeneration), 1);
  const live = await page.evaluate(`(${storeContents})(window.stereomapViewer.state.store)`);
  assert.deepEqual(live, storeContents(store));
});
