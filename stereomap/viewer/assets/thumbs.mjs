// The camera and disparity thumbnails a finished run saved (`run --save-thumbnails`), shown for
// the slider's frame. summary.json's "thumbnails" says how often they were saved, how many and
// their names (docs/formats.md, "Thumbnails"), so the page asks only for files that exist.

export class ThumbnailIndexError extends Error {}

// The names are printf patterns of the frame number ("thumbs/%06ld-left.jpg"): exactly one
// zero-padded integer conversion, inside thumbs/, nothing that could leave it.
const PATTERN = /^thumbs\/[A-Za-z0-9_.-]*%0([1-9])l?d[A-Za-z0-9_.-]*$/;

function checkPattern(key, value) {
  if (typeof value !== 'string' || !PATTERN.test(value) || value.includes('..')) {
    throw new ThumbnailIndexError(`summary.json: thumbnails.${key} = ${JSON.stringify(value)}: ` +
      'must be a name in thumbs/ with one %0Nd');
  }
  return value;
}

function checkCount(key, value, min) {
  if (!Number.isInteger(value) || value < min) {
    throw new ThumbnailIndexError(`summary.json: thumbnails.${key} = ${JSON.stringify(value)}: ` +
      `must be a whole number >= ${min}`);
  }
  return value;
}

// summary.json's "thumbnails" (undefined: the run saved none, null is returned), checked.
export function parseThumbnailIndex(entry) {
  if (entry === undefined || entry === null) return null;
  if (typeof entry !== 'object') throw new ThumbnailIndexError('summary.json: thumbnails: must be an object');
  return {
    every: checkCount('every_frames', entry.every_frames, 1),
    frames: checkCount('frames', entry.frames, 0),
    left: checkPattern('left', entry.left),
    disparity: checkPattern('disparity', entry.disparity),
  };
}

// The saved frame to show for map.cd frame `frame`: the last one saved at or before it; -1 when
// none is (no frame yet, or none saved).
export function thumbnailFrame(index, frame) {
  if (!index || index.frames === 0 || !(frame >= 0)) return -1;
  const last = (index.frames - 1) * index.every;
  return Math.min(Math.floor(frame / index.every) * index.every, last);
}

// The URL of a saved frame's file under the viewer's /run/.
export function thumbnailUrl(pattern, frame) {
  return '/run/' + pattern.replace(/%0([1-9])l?d/, (_, width) => String(frame).padStart(Number(width), '0'));
}

// The two <img> of the panel follow show(frame). One pair of loads at a time: while it runs, a
// newer frame only replaces the wanted one, so a slider moved fast (or playing) skips frames
// instead of queueing their loads. A loaded image takes its element's place (id, alt, and
// dataset.frame = the frame it shows), so it is not fetched a second time.
export class ThumbnailPanel {
  // ids: {left: 'thumb-left', disparity: 'thumb-disparity'}; onShown(frame) after a pair is
  // shown; onError(url) at the first file that fails to load (not once per frame while playing).
  constructor(index, ids, { onShown, onError }) {
    this.index = index;
    this.ids = ids;
    this.onShown = onShown;
    this.onError = onError;
    this.failed = false;
    this.want = -1;
    this.shown = -1;
    this.loading = false;
  }

  show(frame) {
    this.want = thumbnailFrame(this.index, frame);
    this.pump();
  }

  pump() {
    if (this.loading || this.want < 0 || this.want === this.shown) return;
    const frame = this.want;
    this.loading = true;
    const loads = Object.entries(this.ids).map(([kind, id]) => new Promise((resolve) => {
      const img = new Image();
      img.onload = () => resolve({ id, img, ok: true });
      img.onerror = () => resolve({ id, img, ok: false });
      img.src = thumbnailUrl(this.index[kind], frame);
    }));
    Promise.all(loads).then((done) => {
      this.loading = false;
      // Shown even when the slider has moved on meanwhile: a frame near the wanted one is better
      // than a blank panel, and the wanted one follows at once.
      for (const { id, img, ok } of done) {
        if (!ok) {
          if (!this.failed) this.onError(new URL(img.src).pathname);
          this.failed = true;
          continue;
        }
        const old = document.getElementById(id);
        img.id = id;
        img.alt = old.alt;
        img.dataset.frame = String(frame);
        old.replaceWith(img);
      }
      this.shown = frame;
      this.onShown(frame);
      this.pump();
    });
  }
}
