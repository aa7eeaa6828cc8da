// The overlay replayed from map.cd (stereomap/viewer/assets/overlay.mjs) and the #free lines it
// reads (cd.mjs): hand-drawn grids for the rules, a plain reference on seeded random runs for
// every slider move, forward and back.

import { test } from 'node:test';
import assert from 'node:assert/strict';
import { CdParser, FrameStore } from '../../../stereomap/viewer/assets/cd.mjs';
import {
  OverlayReplay, overlaySettings, PGM_FREE, PGM_OCCUPIED, PGM_UNKNOWN,
} from '../../../stereomap/viewer/assets/overlay.mjs';
import { cdText, freeLine, seededRandom, CD_HEADER } from '../helpers.mjs';

const MODEL = { hit: 0.7, miss: 0.4, min: 0.12, max: 0.97 };  // OccupancyOptions' defaults

function storeOf(text, chunk = text.length) {
  const parser = new CdParser();
  const store = new FrameStore();
  for (let i = 0; i < text.length; i += chunk) {
    parser.push(text.slice(i, i + chunk));
    store.appendBatch(parser.takeBatch());
  }
  const end = parser.finish();
  store.appendBatch(parser.takeBatch());
  return { store, end };
}

// The rules written out plainly (mapping/occupancy.cpp, frame_cells.h): per frame the set of
// hit cells and the misses that are not hits, each adding its float log-odds once, clamped.
function reference(frames, upTo, model = MODEL) {
  const f32 = Math.fround;
  const logit = (p) => f32(Math.log(p / (1 - p)));
  const [hit, miss, lo, hi] = [logit(model.hit), logit(model.miss), logit(model.min), logit(model.max)];
  const grid = new Map();
  const add = (key, d) => {
    const l = f32((grid.has(key) ? grid.get(key) : 0) + d);
    grid.set(key, Math.min(hi, Math.max(lo, l)));
  };
  for (let f = 0; f <= upTo; f++) {
    const hits = new Set();
    for (const o of frames[f].objects) for (const [x, y] of o.cells) hits.add(`${x},${y}`);
    for (const k of hits) add(k, hit);
    const misses = new Set((frames[f].free || []).map(([x, y]) => `${x},${y}`));
    for (const k of misses) if (!hits.has(k)) add(k, miss);
  }
  return grid;
}

const pgmOf = (l) => {
  const p = 1 / (1 + Math.exp(-l));
  return p > 0.65 ? PGM_OCCUPIED : p < 0.196 ? PGM_FREE : PGM_UNKNOWN;
};

test('#free lines reach the store, in any chunking, and are checked', () => {
  const frames = [
    { pose: [0, 0, 90], objects: [{ d: 500, cells: [[2, 3, 0.7]] }], free: [[0, 1], [0, 2], [1, 2], [-3, 2]] },
    { pose: [0, 1, 90], objects: [], free: [] },
    { pose: [0, 1, 90], objects: [{ d: 500, cells: [[2, 4, 0.7]] }, { d: 900, cells: [[5, 5, 0.7]] }], free: [[1, 1]] },
    { pose: [0, 2, 90], objects: [] },  // a frame without a line: hits only
  ];
  const text = cdText(frames);
  assert.match(text, /\n#free 1 0 1;2 -3 1 0 2\n/);
  for (const chunk of [1, 3, 7, 64, text.length]) {
    const { store, end } = storeOf(text, chunk);
    assert.equal(end.truncated, false);
    assert.equal(store.frameCount, 4);
    assert.equal(store.freeFrames, 3);
    assert.deepEqual(store.frameFree(0), [0, 3]);
    assert.deepEqual([...store.freeRuns.view().subarray(0, 9)], [1, 0, 1, 2, -3, 1, 2, 0, 2]);
    assert.deepEqual(store.frameFree(1), [3, 3]);
    assert.deepEqual(store.frameFree(2), [3, 4]);
    assert.equal(store.frameFree(3), null);
    assert.deepEqual(store.freeBounds, { minX: -3, minY: 1, maxX: 1, maxY: 2 });
  }
  // A #free line before any frame, or inside a record, is a comment as before.
  const early = storeOf(CD_HEADER + '#free 1 0 1\n0 0 0 -1 -1\n\n');
  assert.equal(early.store.freeFrames, 0);
  const bad = (line, why) => {
    assert.throws(() => storeOf(CD_HEADER + '0 0 0 -1 -1\n\n' + line + '\n'), (e) => {
      assert.match(e.message, why);
      return true;
    });
  };
  bad('#free 1 0', /#free row 1: expected "y" then "x0 n" pairs/);
  bad('#free 1 0 0', /a run's length must be >= 1/);
  bad('#free 1 0 2 2 1', /runs must ascend without touching/);
  bad('#free 2 0 1;1 0 1', /#free row 2: rows must be in ascending y/);
  bad('#free 1 a 1', /expected integers/);
  // Not the tag: a comment.
  assert.equal(storeOf(CD_HEADER + '0 0 0 -1 -1\n\n#freely 1 2\n').store.freeFrames, 0);
});

test('hits win over misses, a cell counts once per frame, log-odds clamp', () => {
  // Frame 0: cell (1, 0) is hit by two objects and also on a ray: one hit. Frames 1-9 hit (3, 0)
  // again and again: it stops at logit(0.97). Frames 0-9 see (0, 0) free: it stops at
  // logit(0.12).
  const frames = [];
  for (let k = 0; k < 10; k++) {
    frames.push({
      pose: [0, 0, 0],
      objects: k === 0 ? [{ d: 100, cells: [[1, 0, 0.7]] }, { d: 100, cells: [[1, 0, 0.7], [3, 0, 0.7]] }] :
        [{ d: 300, cells: [[3, 0, 0.7]] }],
      free: k === 0 ? [[0, 0], [1, 0], [2, 0]] : [[0, 0]],
    });
  }
  const { store } = storeOf(cdText(frames));
  const r = new OverlayReplay(store, MODEL);
  const l = (x, y) => r.logOdds[r.index(x, y)];
  r.showUpTo(0);
  assert.equal(l(1, 0), Math.fround(Math.log(0.7 / 0.3)));
  assert.equal(l(2, 0), Math.fround(Math.log(0.4 / 0.6)));
  assert.equal(r.index(-1, 0), -1);  // outside the run's box
  r.showUpTo(9);
  assert.equal(l(3, 0), Math.fround(Math.log(0.97 / 0.03)));
  assert.equal(l(0, 0), Math.fround(Math.log(0.12 / 0.88)));
  // The grid, as map.pgm draws it: x from 0 to 3 on the one row (the robot's cell is (0, 0));
  // (2, 0), missed once, is at p = 0.4: unknown.
  assert.deepEqual([r.minX, r.minY, r.width, r.height], [0, 0, 4, 1]);
  assert.deepEqual([...r.values], [PGM_FREE, PGM_OCCUPIED, PGM_UNKNOWN, PGM_OCCUPIED]);
  // Back to frame 0: (3, 0) after one hit is 0.7 > 0.65, (0, 0) after one miss 0.4: unknown.
  r.showUpTo(0);
  assert.deepEqual([...r.values], [PGM_UNKNOWN, PGM_OCCUPIED, PGM_UNKNOWN, PGM_OCCUPIED]);
  r.showUpTo(-1);
  assert.deepEqual([...r.values], [PGM_UNKNOWN, PGM_UNKNOWN, PGM_UNKNOWN, PGM_UNKNOWN]);
});

test('every slider move gives the reference grid, bit for bit', () => {
  const rand = seededRandom(7);
  const int = (a, b) => a + Math.floor(rand() * (b - a + 1));
  const frames = [];
  for (let k = 0; k < 120; k++) {
    const pose = [int(-5, 5), int(-5, 5), int(0, 359)];
    const objects = [];
    for (let o = int(0, 3); o > 0; o--) {
      const cells = [];
      for (let c = int(1, 6); c > 0; c--) cells.push([int(-12, 12), int(-12, 12), 0.5]);
      objects.push({ d: 1000, cells });
    }
    const free = [];
    for (let c = int(0, 60); c > 0; c--) free.push([int(-12, 12), int(-12, 12)]);
    frames.push({ pose, objects, free });
  }
  const { store } = storeOf(cdText(frames), 999);
  const r = new OverlayReplay(store, MODEL);
  const check = (frame) => {
    r.showUpTo(frame);
    const want = reference(frames, frame);
    for (let y = r.minY; y < r.minY + r.height; y++) {
      for (let x = r.minX; x < r.minX + r.width; x++) {
        const key = `${x},${y}`;
        const got = r.logOdds[r.index(x, y)];
        if (want.has(key)) assert.equal(got, want.get(key), `frame ${frame}, cell ${key}`);
        else assert.ok(Number.isNaN(got), `frame ${frame}, cell ${key} should be unknown`);
        assert.equal(r.valueAt(x, y), want.has(key) ? pgmOf(want.get(key)) : PGM_UNKNOWN, `frame ${frame}, ${key}`);
      }
    }
  };
  for (const f of [0, 1, 2, 50, 49, 119, 3, 3, 77, 119, 0, 118]) check(f);
  for (let k = 0; k < 20; k++) check(int(-1, 119));
});

test('overlaySettings reads summary.json, and says no without an overlay', () => {
  const settings = { overlay: { enabled: true, hit_probability: 0.7, miss_probability: 0.4, min_probability: 0.12, max_probability: 0.97 } };
  assert.deepEqual(overlaySettings(settings), MODEL);
  assert.equal(overlaySettings({ overlay: { ...settings.overlay, enabled: false } }), null);
  assert.equal(overlaySettings({ overlay: { ...settings.overlay, hit_probability: 'x' } }), null);
  assert.equal(overlaySettings(null), null);
  assert.equal(overlaySettings({}), null);
});

test('the helpers write the line the run writes', () => {
  // io::format_cd_free_line's own example (plane_data_test.cpp).
  assert.equal(freeLine([[2, 1], [0, -3], [-1, 1], [3, -3], [1, -3], [0, 1], [2, -3]]), '#free -3 0 4;1 -1 2 2 1\n');
  assert.equal(freeLine([]), '#free\n');
});
