// The page's map_server readers (rosmap.mjs) and its geometry (view.mjs).

import { test } from 'node:test';
import assert from 'node:assert/strict';
import { parseMapYaml, parsePgm, PlacedMap, MapFormatError } from '../../../stereomap/viewer/assets/rosmap.mjs';
import {
  ViewTransform, gridLines, axisLabel, cellOf, DetectionRaster, scaleBar, occupancyGreyRgba,
  legendEntries, LAYER_RGB, parseViewHash, formatViewHash, fieldOfViewOf,
} from '../../../stereomap/viewer/assets/view.mjs';
import { CdParser, FrameStore } from '../../../stereomap/viewer/assets/cd.mjs';
import { cdText } from '../helpers.mjs';

test('map.yaml: the keys map_server uses, comments and quotes', () => {
  const y = parseMapYaml([
    '# written by stereomap',
    'image: "map.pgm"',
    'resolution: 0.1   # m per cell',
    'origin: [-1.5, 2.0, 0.0]',
    'negate: 0',
    'occupied_thresh: 0.65',
    'free_thresh: 0.196',
    'mode: trinary',
  ].join('\n'));
  assert.deepEqual(y, {
    image: 'map.pgm', resolution: 0.1, origin: [-1.5, 2, 0], negate: 0, occupied_thresh: 0.65,
    free_thresh: 0.196,
  });
});

test('map.yaml errors name the file, line and key', () => {
  assert.throws(() => parseMapYaml('image: a.pgm\nresolution: 0.1\n'), /map\.yaml: missing "origin"/);
  assert.throws(() => parseMapYaml('image: a.pgm\nresolution: x\norigin: [0,0,0]'),
    /map\.yaml line 2: resolution = "x": not a number/);
  assert.throws(() => parseMapYaml('image: a.pgm\nresolution: 0.1\norigin: [0, 0]'),
    /line 3: origin must be \[x, y, yaw\]/);
  assert.throws(() => parseMapYaml('image: a.pgm\nresolution: 0\norigin: [0,0,0]', 'gt/map.yaml'),
    /gt\/map\.yaml: resolution = 0: must be > 0/);
  assert.throws(() => parseMapYaml('just text'), MapFormatError);
});

function pgm(header, pixels) {
  return new Uint8Array([...Buffer.from(header, 'ascii'), ...pixels]).buffer;
}

test('PGM: header with comments; row 0 is the top of the map', () => {
  const p = parsePgm(pgm('P5\n# comment\n3 2\n# another\n255\n', [1, 2, 3, 4, 5, 6]));
  assert.equal(p.width, 3);
  assert.equal(p.height, 2);
  assert.deepEqual([...p.data], [1, 2, 3, 4, 5, 6]);
  // Origin at world (-0.1 m, 0.2 m), 0.1 m cells: map cell (0, 0), the bottom-left, is world cell
  // (-1, 2) and holds the first pixel of the last PGM row.
  const placed = new PlacedMap({ resolution: 0.1, origin: [-0.1, 0.2, 0], negate: 0 }, p);
  assert.equal(placed.valueAt(-50, 250), 4);
  assert.equal(placed.valueAt(150, 350), 3);
  assert.equal(placed.valueAt(-150, 250), undefined);
  assert.equal(placed.valueAt(0, 400), undefined);
  assert.equal(PlacedMap.probability(0, 0), 1);
  assert.equal(PlacedMap.probability(255, 0), 0);
  assert.equal(PlacedMap.probability(0, 1), 0);
});

test('PGM errors', () => {
  assert.throws(() => parsePgm(pgm('P2\n1 1\n255\n', [0])), /not a binary PGM/);
  assert.throws(() => parsePgm(pgm('P5\n2 2\n255\n', [0, 0, 0])), /truncated \(3 of 4 pixel bytes\)/);
  assert.throws(() => parsePgm(pgm('P5\n1 1\n65535\n', [0, 0])), /only 8-bit PGM/);
  assert.throws(() => parsePgm(pgm('P5\n0 1\n255\n', [])), /bad size/);
});

test('view transform: x right, y up, zoom about a point, pan', () => {
  const v = new ViewTransform(800, 600);
  v.set(1000, 2000, 100);  // 0.1 px per mm
  assert.deepEqual(v.toScreen(1000, 2000), [400, 300]);
  assert.deepEqual(v.toScreen(2000, 3000), [500, 200]);
  const w = v.toWorld(123, 456);
  const back = v.toScreen(w[0], w[1]);
  assert.ok(Math.abs(back[0] - 123) < 1e-9 && Math.abs(back[1] - 456) < 1e-9);
  const before = v.toWorld(100, 100);
  v.zoomAt(100, 100, 3);
  const after = v.toWorld(100, 100);
  assert.ok(Math.abs(before[0] - after[0]) < 1e-6 && Math.abs(before[1] - after[1]) < 1e-6);
  assert.equal(v.pxPerM, 300);
  v.panBy(30, -30);
  assert.ok(Math.abs(v.toWorld(130, 70)[0] - after[0]) < 1e-6);
  v.zoomAt(0, 0, 1e9);
  assert.equal(v.pxPerM, ViewTransform.MAX_PX_PER_M);
  v.fit(0, 0, 10000, 5000, 0);
  assert.deepEqual(v.toScreen(0, 2500), [0, 300]);
  assert.deepEqual(v.toScreen(10000, 2500), [800, 300]);
});

test('grid lines every metre, coarser only when they would crowd; labels in metres', () => {
  assert.deepEqual(gridLines(-1500, 2500, 50), { spacingMm: 1000, lines: [-1000, 0, 1000, 2000] });
  assert.equal(gridLines(0, 100000, 5).spacingMm, 5000);
  assert.equal(gridLines(0, 100000, 1).spacingMm, 20000);
  assert.equal(axisLabel(1000), '1');
  assert.equal(axisLabel(-2000), '-2');
  assert.equal(axisLabel(20000, 20000), '20');
  assert.equal(axisLabel(0), '0');
  assert.equal(axisLabel(-0.4), '0');
  // Finer spacings get decimals.
  assert.equal(axisLabel(1500, 500), '1.5');
  assert.equal(axisLabel(-250, 50), '-0.25');
  assert.equal(axisLabel(-1, 100), '0.0');
});

test('scale bar: the longest 1-2-5 length within the width, labelled in its unit', () => {
  assert.deepEqual(scaleBar(40, 120), { metres: 2, px: 80, label: '2 m' });
  assert.deepEqual(scaleBar(100, 120), { metres: 1, px: 100, label: '1 m' });
  assert.deepEqual(scaleBar(200, 120), { metres: 0.5, px: 100, label: '50 cm' });
  assert.deepEqual(scaleBar(4000, 120), { metres: 0.02, px: 80, label: '2 cm' });
  assert.deepEqual(scaleBar(0.5, 120), { metres: 200, px: 100, label: '200 m' });
  assert.deepEqual(scaleBar(0.1, 120), { metres: 1000, px: 100, label: '1 km' });
  assert.deepEqual(scaleBar(24, 120), { metres: 5, px: 120, label: '5 m' });
  for (let z = 0.5; z <= 4000; z *= 1.37) {
    const b = scaleBar(z, 120);
    assert.ok(b.px <= 120 + 1e-9 && b.px > 120 / 2.5 - 1e-9, `zoom ${z}: ${b.px} px`);
    const mantissa = Number((b.metres / 10 ** Math.floor(Math.log10(b.metres))).toPrecision(3));
    assert.ok([1, 2, 5].includes(mantissa), `zoom ${z}: ${b.metres} m`);
  }
});

test('PGM greys: occupied and unknown as they are, free tinted apart from the white background', () => {
  assert.deepEqual(occupancyGreyRgba(0), [0, 0, 0, 255]);
  assert.deepEqual(occupancyGreyRgba(205), [205, 205, 205, 255]);  // p 0.1961 > free_thresh 0.196
  assert.deepEqual(occupancyGreyRgba(254), [...LAYER_RGB.free, 255]);
  assert.deepEqual(occupancyGreyRgba(100), [100, 100, 100, 255]);
  assert.deepEqual(occupancyGreyRgba(206), [172, 188, 206, 255]);
  assert.deepEqual(occupancyGreyRgba(0, 1), [0, 0, 0, 255], 'negate: 0 is free');
  assert.notDeepEqual(LAYER_RGB.free, [255, 255, 255]);
});

test('legend: a row per thing drawn, in drawing order', () => {
  assert.deepEqual(legendEntries({}), []);
  const labels = (shown) => legendEntries(shown).map((r) => r.label);
  assert.deepEqual(labels({ overlay: true, detections: true, path: true, fov: true }), [
    'overlay: occupied', 'overlay: free', 'overlay: unknown', 'detected (map.cd)', 'robot path',
    'camera field of view',
  ]);
  assert.deepEqual(labels({ sonarTinted: true, gt: true }), ['sonar: occupied', 'ground truth: wall']);
  assert.deepEqual(labels({ sonar: true }), ['sonar: occupied', 'sonar: free', 'sonar: unknown']);
  const master = legendEntries({ overlay: true, master: true, robots: [{ id: 'a', colour: '#d62728' }] });
  assert.deepEqual(master.map((r) => r.label), ['master map: occupied', 'master map: unknown', 'robot a']);
  assert.equal(master[2].colour, '#d62728');
  assert.deepEqual(legendEntries({ overlay: true })[1].rgb, LAYER_RGB.free);
});

test('cells: [i·res, (i+1)·res), negative indexes', () => {
  assert.deepEqual(cellOf(0, 99.9, 100), [0, 0]);
  assert.deepEqual(cellOf(-0.1, -100, 100), [-1, -1]);
  assert.deepEqual(cellOf(250, -250, 50), [5, -5]);
});

test('detection raster: hits are frames, probability is the latest, replay back and forth', () => {
  const frames = [
    { pose: [0, 0, 0], objects: [{ d: 1, cells: [[2, 3, 0.6], [2, 3, 0.7]] }, { d: 1, cells: [[2, 3, 0.8]] }] },
    { pose: [0, 0, 0], objects: [] },
    { pose: [1, 0, 0], objects: [{ d: 1, cells: [[2, 3, 0.9], [-4, -4, 0.5]] }] },
  ];
  const parser = new CdParser();
  parser.push(cdText(frames));
  parser.finish();
  const store = new FrameStore();
  store.appendBatch(parser.takeBatch());
  const r = new DetectionRaster(store);
  r.showUpTo(0);
  assert.deepEqual(r.cellInfo(2, 3), { hits: 1, probability: Math.fround(0.8) });
  assert.deepEqual(r.cellInfo(-4, -4), { hits: 0, probability: null });
  r.showUpTo(2);
  assert.deepEqual(r.cellInfo(2, 3), { hits: 2, probability: Math.fround(0.9) });
  assert.equal(r.cellInfo(-4, -4).hits, 1);
  // The RGBA image is opaque exactly at hit cells (row 0 at the top).
  const at = (x, y) => r.rgba[4 * ((r.height - 1 - (y - r.minY)) * r.width + (x - r.minX)) + 3];
  assert.equal(at(2, 3), 255);
  assert.equal(at(-4, -4), 255);
  assert.equal(at(0, 0), 0);
  r.showUpTo(0);
  assert.equal(r.cellInfo(-4, -4).hits, 0);
  assert.equal(at(-4, -4), 0);
  r.showUpTo(-1);
  assert.equal(r.cellInfo(2, 3).hits, 0);
});

test('view hash: written and read back; bad values ignored', () => {
  const hash = formatViewHash({ frame: 47, x: 1200.4, y: -299.6, zoom: 80.123456,
    layers: ['detections', 'path', 'robot:a b', 'robot:c,d'], compare: 'side' });
  assert.equal(hash, '#frame=47&x=1200&y=-300&zoom=80.12&layers=detections,path,robot:a%20b,robot:c%2Cd&compare=side');
  assert.deepEqual(parseViewHash(hash), {
    frame: 47, x: 1200, y: -300, zoom: 80.12,
    layers: new Set(['detections', 'path', 'robot:a b', 'robot:c,d']), compare: 'side',
  });
  // The last frame (following) is no frame; no layers on is an empty list, not "all".
  assert.equal(formatViewHash({ frame: null, x: -0.2, y: 0, zoom: 40, layers: [] }), '#x=0&y=0&zoom=40&layers=');
  assert.deepEqual(parseViewHash('#x=0&y=0&zoom=40&layers='), { x: 0, y: 0, zoom: 40, layers: new Set() });
  assert.deepEqual(parseViewHash(''), {});
  assert.deepEqual(parseViewHash('#frame=-1&x=1&y=2&zoom=0&compare=up'), {}, 'no frame -1, no zoom 0');
  assert.deepEqual(parseViewHash('#frame=2.5&x=1&zoom=3'), {}, 'a centre needs x, y and zoom');
  assert.deepEqual(parseViewHash('frame=3&x=&y=1&zoom=2'), { frame: 3 });
  assert.deepEqual(parseViewHash('#live=0'), { live: false });
  assert.deepEqual(parseViewHash('#live=1'), {});
  assert.equal(formatViewHash({ x: 0, y: 0, zoom: 40, live: false }), '#x=0&y=0&zoom=40&layers=&live=0');
});

test('field of view: summary.json\'s fov first, else the settings of an older run', () => {
  // What `run` writes now (pipeline::field_of_view): fov beside settings, which has no camera.
  const now = { fov: { mount_yaw_deg: 90, hfov_deg: 65.24, range_mm: 5000 }, settings: { mount: { yaw_deg: 90 } } };
  assert.deepEqual(fieldOfViewOf(now), { mount_yaw_deg: 90, hfov_deg: 65.24, range_mm: 5000 });
  // An older run: settings.camera held the width and fx, distance.max_range_mm the range.
  const old = { settings: { mount: { yaw_deg: 270 }, camera: { fx: 250, width: 320 }, distance: { max_range_mm: 1500 } } };
  const f = fieldOfViewOf(old);
  assert.equal(f.mount_yaw_deg, 270);
  assert.ok(Math.abs(f.hfov_deg - 65.24) < 0.01, String(f.hfov_deg));
  assert.equal(f.range_mm, 1500);
  // A broken fov falls back too; nothing usable gives null.
  assert.equal(fieldOfViewOf({ fov: { mount_yaw_deg: 0, hfov_deg: 400 }, settings: {} }), null);
  assert.equal(fieldOfViewOf(null), null);
});
