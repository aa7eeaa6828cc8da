// The page's reading of summary.json's "thumbnails" (stereomap/viewer/assets/thumbs.mjs): which
// saved frame the slider's frame shows, the URLs, and the entries it refuses.

import { test } from 'node:test';
import assert from 'node:assert/strict';
import {
  parseThumbnailIndex, thumbnailFrame, thumbnailUrl, ThumbnailIndexError,
} from '../../../stereomap/viewer/assets/thumbs.mjs';

// What `stereomap run --save-thumbnails=5` writes for a run of 23 frames (pipeline/thumbnails.cpp).
const ENTRY = {
  every_frames: 5, frames: 5, bytes: 100000, max_width_px: 320,
  left: 'thumbs/%06ld-left.jpg', disparity: 'thumbs/%06ld-disparity.png',
};

test('no entry: no thumbnails', () => {
  assert.equal(parseThumbnailIndex(undefined), null);
  assert.equal(thumbnailFrame(null, 3), -1);
});

test('the slider frame shows the last frame saved at or before it', () => {
  const index = parseThumbnailIndex(ENTRY);
  assert.deepEqual([0, 4, 5, 9, 10, 20, 22].map((f) => thumbnailFrame(index, f)), [0, 0, 5, 5, 10, 20, 20]);
  assert.equal(thumbnailFrame(index, -1), -1, 'no frame yet');
  // Past the last saved frame (a frame the summary does not count): the last saved one.
  assert.equal(thumbnailFrame(index, 400), 20);
  assert.equal(thumbnailFrame(parseThumbnailIndex({ ...ENTRY, frames: 0 }), 3), -1);
});

test('URLs are the printf patterns with the frame number, under /run/', () => {
  assert.equal(thumbnailUrl(ENTRY.left, 12), '/run/thumbs/000012-left.jpg');
  assert.equal(thumbnailUrl(ENTRY.disparity, 1234567), '/run/thumbs/1234567-disparity.png');
  assert.equal(thumbnailUrl('thumbs/%04d-l.jpg', 7), '/run/thumbs/0007-l.jpg');
});

test('entries that are not what run writes are refused with the key', () => {
  const bad = [
    [{ ...ENTRY, every_frames: 0 }, /thumbnails\.every_frames = 0: must be a whole number >= 1/],
    [{ ...ENTRY, frames: 1.5 }, /thumbnails\.frames = 1\.5/],
    [{ ...ENTRY, left: '../secret/%06d.jpg' }, /thumbnails\.left = .*must be a name in thumbs\//],
    [{ ...ENTRY, left: 'thumbs/../%06d.jpg' }, /thumbnails\.left/],
    [{ ...ENTRY, left: 'thumbs/a/%06d.jpg' }, /thumbnails\.left/],
    [{ ...ENTRY, disparity: 'thumbs/%06d-%06d.png' }, /thumbnails\.disparity/],
    [{ ...ENTRY, disparity: 'thumbs/%s.png' }, /thumbnails\.disparity/],
    [{ ...ENTRY, disparity: 42 }, /thumbnails\.disparity = 42/],
    ['yes', /thumbnails: must be an object/],
  ];
  for (const [entry, re] of bad) {
    assert.throws(() => parseThumbnailIndex(entry), (e) => e instanceof ThumbnailIndexError && re.test(e.message),
      JSON.stringify(entry));
  }
});
