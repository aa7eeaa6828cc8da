// The page's .cd reader (stereomap/viewer/assets/cd.mjs) on hand-written files: whole, in chunks
// split at every byte, cut short at every byte, and malformed.

import { test } from 'node:test';
import assert from 'node:assert/strict';
import {
  CdParser, CdFormatError, FrameStore, BatchBuilder, parseCdFrame, readCdStream,
} from '../../../stereomap/viewer/assets/cd.mjs';
import { cdText, storeContents, CD_HEADER } from '../helpers.mjs';

const FRAMES = [
  { pose: [0, 0, 90], objects: [{ d: 1500, cells: [[3, 4, 0.8123], [-1, -20, 1]] }] },
  { pose: [0, 1, 90], objects: [] },
  { pose: [1, 2, 359], objects: [{ d: 900, cells: [[5, 5, 0.5]] }, { d: 2000, cells: [[-7, 3, 0.25], [-7, 4, 0.0001]] }] },
  { pose: [-3, 2, 0], objects: [{ d: 10, cells: [] }] },
];

// Everything in a store, as plain arrays, to compare two ways of reading the same text.
function dump(store) {
  return storeContents(store).map(({ frame, pose, records }) => ({
    frame,
    pose,
    objects: records.map((r) => {
      const cells = [];
      for (let i = 0; i < r.cells.length; i += 3) cells.push([r.cells[i], r.cells[i + 1], Math.round(r.cells[i + 2] * 1e4) / 1e4]);
      return { n: r.object, d: r.distance, cells };
    }),
  }));
}

function expected(frames) {
  return frames.map((f, k) => ({
    frame: k,
    pose: f.pose,
    objects: f.objects.length ?
      f.objects.map((o, i) => ({ n: i + 1, d: o.d, cells: o.cells })) :
      [{ n: -1, d: -1, cells: [] }],
  }));
}

function readInChunks(text, cuts) {
  const parser = new CdParser();
  const store = new FrameStore();
  let prev = 0;
  for (const cut of [...cuts, text.length]) {
    parser.push(text.slice(prev, cut));
    prev = cut;
    store.appendBatch(parser.takeBatch());
  }
  const end = parser.finish();
  store.appendBatch(parser.takeBatch());
  return { store, end, parser };
}

test('reads a whole file: poses, objects, cells and probabilities', () => {
  const { store, end, parser } = readInChunks(cdText(FRAMES), []);
  assert.equal(end.truncated, false);
  assert.equal(parser.resolutionMm, 100);
  assert.deepEqual(dump(store), expected(FRAMES));
  assert.deepEqual(store.bounds, { minX: -7, minY: -20, maxX: 5, maxY: 5 });
  assert.equal(store.maxDistanceMm, 2000);
});

test('any split into two chunks reads the same', () => {
  const text = cdText(FRAMES);
  const want = expected(FRAMES);
  for (let cut = 0; cut <= text.length; cut++) {
    const { store, end } = readInChunks(text, [cut]);
    assert.equal(end.truncated, false, `cut at ${cut}`);
    assert.deepEqual(dump(store), want, `cut at ${cut}`);
  }
});

test('tiny chunks of random sizes read the same', () => {
  const text = cdText(FRAMES);
  let seed = 12345;
  const rand = () => {
    seed = (seed * 1103515245 + 12345) % 2147483648;
    return seed / 2147483648;
  };
  for (let trial = 0; trial < 50; trial++) {
    const cuts = [];
    for (let at = 0; at < text.length; at += 1 + Math.floor(rand() * 7)) cuts.push(at);
    assert.deepEqual(dump(readInChunks(text, cuts).store), expected(FRAMES));
  }
});

test('a file cut at any byte keeps every complete record and reports the truncated one', () => {
  const text = cdText(FRAMES);
  // Where each frame's text ends, and where each record ends (a record ends with its blank line).
  const ends = [];
  const recordEnds = [];
  let acc = CD_HEADER.length;
  for (const f of FRAMES) {
    const objects = f.objects.length ? f.objects : [null];
    objects.forEach((o, k) => {
      const one = { pose: f.pose, objects: o ? [o] : [] };
      // The record text of object k: as the first object of a one-object frame, renumbered.
      let t = cdText([one]).slice(CD_HEADER.length);
      if (o) t = t.replace(/^(\S+ \S+ \S+) 1 /, `$1 ${k + 1} `);
      acc += t.length;
      recordEnds.push(acc);
    });
    ends.push(acc);
  }
  assert.equal(acc, text.length);
  for (let cut = CD_HEADER.length; cut <= text.length; cut++) {
    const { store, end } = readInChunks(text.slice(0, cut), []);
    const complete = ends.filter((e) => e <= cut).length;
    const got = dump(store);
    // Frames fully before the cut are whole; a frame cut inside keeps its complete records.
    assert.deepEqual(got.slice(0, complete), expected(FRAMES).slice(0, complete), `cut at ${cut}`);
    assert.ok(got.length <= complete + 1, `cut at ${cut}`);
    const atBoundary = cut === CD_HEADER.length || recordEnds.includes(cut);
    assert.equal(end.truncated, !atBoundary, `cut at ${cut}: truncated = ${end.truncated}`);
    if (end.truncated) assert.match(end.message, /map\.cd: the last record is truncated after line \d+/);
  }
});

test('comment lines, CRLF line ends and extra blank lines are accepted', () => {
  const text = cdText(FRAMES).replace(/\n/g, '\r\n')
    .replace('0 1 90 -1 -1', '# a comment\r\n\r\n0 1 90 -1 -1');
  const { store, end } = readInChunks(text, [100]);
  assert.equal(end.truncated, false);
  assert.deepEqual(dump(store), expected(FRAMES));
});

test('an object with an empty cells line', () => {
  const text = `${CD_HEADER}1 1 0 1 500\n\n\n2 1 0 1 600\n4 4 0.5000;\n\n`;
  const { store } = readInChunks(text, []);
  assert.equal(store.frameCount, 2);
  assert.deepEqual(dump(store)[0].objects, [{ n: 1, d: 500, cells: [] }]);
  assert.deepEqual(dump(store)[1].objects[0].cells, [[4, 4, 0.5]]);
});

test('malformed lines are errors that name the line', () => {
  const cases = [
    ['# something else\n', /map\.cd line 1: not a stereomap \.cd file/],
    ['# stereomap-cd 2 resolution_mm=100\n', /line 1: format version 2 is not supported/],
    ['# stereomap-cd 1 units: cells\n', /line 1: the header has no resolution_mm/],
    [`${CD_HEADER}1 2 90 1\n`, /line 2: expected a pose line/],
    [`${CD_HEADER}1 2 400 1 500\n`, /line 2: robot\.theta = 400: must be in \[0, 359\]/],
    [`${CD_HEADER}1 2 90 0 500\n`, /line 2: object# = 0/],
    [`${CD_HEADER}1 2 90 1 500\n5 x 0.5;\n`, /line 3: .*cell\.y/],
    [`${CD_HEADER}1 2 90 1 500\n5 6 1.5000;\n`, /line 3: .*probability 1\.5 is above 1/],
    [`${CD_HEADER}1 2 90 1 500\n5 6 0.5\nextra\n`, /line 4: expected a blank line/],
    [`${CD_HEADER}1 2 x 1 500\n`, /line 2: expected a pose line/],
  ];
  for (const [text, re] of cases) {
    const parser = new CdParser();
    assert.throws(() => {
      parser.push(text);
      parser.finish();
    }, (e) => e instanceof CdFormatError && re.test(e.message), text);
  }
});

test('an empty file and a header-only file', () => {
  let p = new CdParser();
  p.push('');
  assert.equal(p.finish().empty, true);
  p = new CdParser();
  p.push(CD_HEADER);
  const end = p.finish();
  assert.equal(end.truncated, false);
  assert.equal(p.takeBatch().recFrame.length, 0);
});

// One frame's text as map.cd holds it (and a live `frame` event carries it): no header.
const frameText = (f) => cdText([f]).slice(CD_HEADER.length);

test('the store joins live frames after map.cd and refuses gaps', () => {
  const parser = new CdParser();
  parser.push(cdText(FRAMES.slice(0, 2)));
  parser.finish();
  const store = new FrameStore();
  store.appendBatch(parser.takeBatch());
  assert.equal(store.endFrame, 2);
  // The stream repeats frame 1 (the page asks again for the last frame it read): skipped.
  const again = parseCdFrame(frameText(FRAMES[1]), 1).take();
  assert.equal(store.appendBatch(again), true);
  assert.equal(store.frameCount, 2);
  const live = parseCdFrame(frameText(FRAMES[2]), 2).take();
  assert.equal(store.appendBatch(live), true);
  assert.deepEqual(dump(store), expected(FRAMES.slice(0, 3)));
  // Frame 5 after frame 2: a gap.
  assert.equal(store.appendBatch(parseCdFrame(frameText(FRAMES[1]), 5).take()), false);
  assert.equal(store.frameCount, 3);
});

test('live frames read one by one make the store that map.cd makes, #free lines included', () => {
  const frames = FRAMES.map((f, k) => ({ ...f, free: k === 1 ? [] : [[k, -2], [k + 1, -2], [k, 0]] }));
  const file = new CdParser();
  file.push(cdText(frames));
  assert.equal(file.finish().truncated, false);
  const fromFile = new FrameStore();
  fromFile.appendBatch(file.takeBatch());
  const fromLive = new FrameStore();
  const builder = new BatchBuilder();
  frames.forEach((f, k) => parseCdFrame(frameText(f), k, builder));
  assert.equal(fromLive.appendBatch(builder.take()), true);
  assert.deepEqual(dump(fromLive), dump(fromFile));
  assert.equal(fromLive.freeFrames, 4);
  for (let f = 0; f < 4; f++) {
    const [a, b] = fromFile.frameFree(f);
    const [c, d] = fromLive.frameFree(f);
    assert.deepEqual(fromLive.freeRuns.view().slice(3 * c, 3 * d), fromFile.freeRuns.view().slice(3 * a, 3 * b), `frame ${f}`);
  }
});

test('a master\'s frame: its #robot line is a comment to the parser', () => {
  const b = parseCdFrame(`#robot sim001 7\n${frameText(FRAMES[0])}`, 7).take();
  assert.deepEqual([...b.recFrame], [7]);
  assert.deepEqual([...b.recPose], [0, 0, 90]);
  assert.deepEqual([...b.cellXY], [3, 4, -1, -20]);
});

test('a live frame that is not exactly one whole frame is refused', () => {
  const text = frameText(FRAMES[2]);
  assert.throws(() => parseCdFrame(text.slice(0, -1), 3), /live frame 3 line \d+: the frame is cut short/);
  assert.throws(() => parseCdFrame(text.slice(0, text.indexOf('\n') + 1), 3), /cut short/);
  assert.throws(() => parseCdFrame(text + frameText(FRAMES[1]), 3), /not one whole frame/);
  assert.throws(() => parseCdFrame('#free 1 2 3\n', 3), /not one whole frame/);
  assert.throws(() => parseCdFrame('', 3), /not one whole frame/);
  assert.throws(() => parseCdFrame('1 2 3 x\n\n', 3), CdFormatError);
});

test('a frame split across batches keeps all its objects, once', () => {
  const parser = new CdParser();
  const store = new FrameStore();
  const text = cdText(FRAMES);
  // Cut between the two records of frame 2.
  const cut = text.indexOf('1 2 359 2');
  parser.push(text.slice(0, cut));
  store.appendBatch(parser.takeBatch());
  parser.push(text.slice(cut));
  parser.finish();
  store.appendBatch(parser.takeBatch());
  assert.deepEqual(dump(store), expected(FRAMES));
});

test('a live page that joined late numbers frames from the first it got', () => {
  const store = new FrameStore();
  const b = new BatchBuilder();
  parseCdFrame(frameText({ pose: [1, 1, 0], objects: [{ d: 100, cells: [[2, 2, 1]] }] }), 40, b);
  parseCdFrame(frameText({ pose: [2, 1, 0], objects: [] }), 41, b);
  assert.equal(store.appendBatch(b.take()), true);
  assert.equal(store.baseFrame, 40);
  assert.equal(store.endFrame, 42);
  assert.deepEqual(dump(store).map((f) => f.frame), [40, 41]);
});

// A ReadableStream of the text's bytes in chunks of `size` (as the network hands them over).
function chunkedStream(text, size) {
  const bytes = Buffer.from(text, 'ascii');
  let pos = 0;
  return new ReadableStream({
    pull(controller) {
      if (pos >= bytes.length) {
        controller.close();
        return;
      }
      controller.enqueue(new Uint8Array(bytes.subarray(pos, pos + size)));
      pos += size;
    },
  });
}

test('readCdStream: the page and the Worker read a body chunk by chunk into the same frames', async () => {
  const text = cdText(FRAMES) + '0 9 90 1 500\n5 10 0.7';  // a truncated last record
  const whole = new FrameStore();
  const parser = new CdParser();
  parser.push(text);
  parser.finish();
  whole.appendBatch(parser.takeBatch());
  for (const size of [1, 7, 64, 100000]) {
    const store = new FrameStore();
    let batches = 0;
    let lastBytes = 0;
    const end = await readCdStream(chunkedStream(text, size), {
      batchBytes: 50,
      onBatch: (batch, bytes) => {
        batches++;
        assert.ok(bytes >= lastBytes);
        lastBytes = bytes;
        store.appendBatch(batch);
      },
    });
    assert.deepEqual(dump(store), dump(whole), `chunks of ${size}`);
    assert.equal(end.bytes, text.length);
    assert.equal(end.truncated, true);
    assert.equal(end.resolutionMm, 100);
    assert.ok(batches >= (size < 50 ? Math.floor(text.length / 50) : 1), `${batches} batches for chunks of ${size}`);
  }
  // A malformed line: the frames before it are handed over, then the error.
  const bad = `${cdText(FRAMES.slice(0, 2))}0 2 90 1 500\nnot a cell\n\n`;
  const store = new FrameStore();
  await assert.rejects(readCdStream(chunkedStream(bad, 16), { onBatch: (b) => store.appendBatch(b) }), CdFormatError);
  assert.equal(store.frameCount, 2);
});
