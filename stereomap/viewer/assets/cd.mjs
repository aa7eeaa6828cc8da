// Reader of stereomap's `.cd` plane data (docs/formats.md, contracts.md) and the store the page
// keeps the frames in. No DOM here: the page runs CdParser in a Worker, node's tests run it
// directly.
//
// A `.cd` file is a `# stereomap-cd 1 resolution_mm=R ...` header, then records of three lines:
//   robot.x robot.y robot.theta object# distance_mm
//   cell.x cell.y probability;cell.x cell.y probability;...
//   <blank>
// A frame with no object is its pose line with object# and distance -1, then the blank line.
// With the overlay, each frame's records are followed by its `#free` line: the frame's misses
// (free cells seen through) as runs along x per row, `#free y x0 n x1 n;y x0 n` (overlay.mjs
// replays them); other `#` lines are comments.
// Text arrives in chunks of any size; only complete records are handed on, and a record cut short
// at the end of the file is reported as truncated, not as an error.

const CH_NL = 10;
const CH_CR = 13;
const CH_SPACE = 32;
const CH_TAB = 9;
const CH_SEMI = 59;
const CH_MINUS = 45;
const CH_PLUS = 43;
const CH_DOT = 46;
const CH_0 = 48;
const CH_9 = 57;

// Growable typed arrays: the page holds millions of numbers for a long run, and plain JS arrays
// of numbers cost several times more memory and time.
export class GrowableArray {
  constructor(Type, capacity = 1024) {
    this.Type = Type;
    this.data = new Type(capacity);
    this.length = 0;
  }
  push(v) {
    if (this.length === this.data.length) this.reserve(this.length + 1);
    this.data[this.length++] = v;
  }
  reserve(n) {
    if (n <= this.data.length) return;
    let cap = this.data.length || 1;
    while (cap < n) cap *= 2;
    const next = new this.Type(cap);
    next.set(this.data.subarray(0, this.length));
    this.data = next;
  }
  appendArray(src) {
    this.reserve(this.length + src.length);
    this.data.set(src, this.length);
    this.length += src.length;
  }
  view() {
    return this.data.subarray(0, this.length);
  }
  clear() {
    this.length = 0;
  }
}

// A batch of complete records, the unit that travels from the Worker (or the live stream) to the
// store. Per record: its frame index (global, 0-based), object# (-1 for an empty frame), distance
// in mm, the robot pose (cell x, cell y, theta degrees) and its number of cells; the cells follow
// in record order as (x, y) pairs and probabilities. Per `#free` line: its frame index and its
// number of runs; the runs follow as (y, x0, n) triples.
export class BatchBuilder {
  constructor() {
    this.recFrame = new GrowableArray(Int32Array, 256);
    this.recObject = new GrowableArray(Int32Array, 256);
    this.recDistance = new GrowableArray(Int32Array, 256);
    this.recPose = new GrowableArray(Int32Array, 768);
    this.recCells = new GrowableArray(Int32Array, 256);
    this.cellXY = new GrowableArray(Int32Array, 4096);
    this.cellP = new GrowableArray(Float32Array, 2048);
    this.freeFrame = new GrowableArray(Int32Array, 64);
    this.freeRunCount = new GrowableArray(Int32Array, 64);
    this.freeRuns = new GrowableArray(Int32Array, 3 * 1024);
  }
  get recordCount() {
    return this.recFrame.length;
  }
  addRecord(frame, object, distance, x, y, theta) {
    this.recFrame.push(frame);
    this.recObject.push(object);
    this.recDistance.push(distance);
    this.recPose.push(x);
    this.recPose.push(y);
    this.recPose.push(theta);
    this.recCells.push(0);
  }
  addCell(x, y, p) {
    this.cellXY.push(x);
    this.cellXY.push(y);
    this.cellP.push(p);
    this.recCells.data[this.recCells.length - 1]++;
  }
  // Starts frame `frame`'s `#free` line; its runs follow with addFreeRun.
  addFreeLine(frame) {
    this.freeFrame.push(frame);
    this.freeRunCount.push(0);
  }
  addFreeRun(y, x0, n) {
    this.freeRuns.push(y);
    this.freeRuns.push(x0);
    this.freeRuns.push(n);
    this.freeRunCount.data[this.freeRunCount.length - 1]++;
  }
  // Drops the last record and its cells (a record that turned out to be truncated).
  dropLastRecord() {
    const n = this.recCells.data[this.recCells.length - 1];
    this.cellXY.length -= 2 * n;
    this.cellP.length -= n;
    this.recFrame.length--;
    this.recObject.length--;
    this.recDistance.length--;
    this.recPose.length -= 3;
    this.recCells.length--;
  }
  // Takes the records collected so far, up to but excluding `keepLast` trailing records, as plain
  // typed arrays (transferable to another thread), and every `#free` line (a line is only
  // added after its frame's records are complete).
  take(keepLast = 0) {
    const n = this.recordCount - keepLast;
    let cellCount = 0;
    for (let r = 0; r < n; r++) cellCount += this.recCells.data[r];
    const batch = {
      recFrame: this.recFrame.data.slice(0, n),
      recObject: this.recObject.data.slice(0, n),
      recDistance: this.recDistance.data.slice(0, n),
      recPose: this.recPose.data.slice(0, 3 * n),
      recCells: this.recCells.data.slice(0, n),
      cellXY: this.cellXY.data.slice(0, 2 * cellCount),
      cellP: this.cellP.data.slice(0, cellCount),
      freeFrame: this.freeFrame.data.slice(0, this.freeFrame.length),
      freeRunCount: this.freeRunCount.data.slice(0, this.freeRunCount.length),
      freeRuns: this.freeRuns.data.slice(0, this.freeRuns.length),
    };
    this.freeFrame.clear();
    this.freeRunCount.clear();
    this.freeRuns.clear();
    // Move what is kept to the front.
    const move = (g, from, count) => {
      g.data.copyWithin(0, from, from + count);
      g.length = count;
    };
    move(this.recFrame, n, keepLast);
    move(this.recObject, n, keepLast);
    move(this.recDistance, n, keepLast);
    move(this.recPose, 3 * n, 3 * keepLast);
    move(this.recCells, n, keepLast);
    move(this.cellXY, 2 * cellCount, this.cellXY.length - 2 * cellCount);
    move(this.cellP, cellCount, this.cellP.length - cellCount);
    return batch;
  }
}

export function batchTransferables(batch) {
  return [batch.recFrame.buffer, batch.recObject.buffer, batch.recDistance.buffer,
    batch.recPose.buffer, batch.recCells.buffer, batch.cellXY.buffer, batch.cellP.buffer,
    batch.freeFrame.buffer, batch.freeRunCount.buffer, batch.freeRuns.buffer];
}

export class CdFormatError extends Error {}

const STATE_HEADER = 0;
const STATE_POSE = 1;   // expecting a pose line (blank lines between records are tolerated)
const STATE_CELLS = 2;  // expecting the cells line of an object record
const STATE_BLANK = 3;  // expecting the blank line that ends a record

// Parses a line of integers separated by spaces into `out`; returns how many were read, or -1
// when the line has anything else in it.
function parseInts(line, out) {
  let n = 0;
  let i = 0;
  const len = line.length;
  while (i < len) {
    let c = line.charCodeAt(i);
    if (c === CH_SPACE || c === CH_TAB || c === CH_CR) {
      i++;
      continue;
    }
    let sign = 1;
    if (c === CH_MINUS || c === CH_PLUS) {
      if (c === CH_MINUS) sign = -1;
      i++;
      c = line.charCodeAt(i);
    }
    if (!(c >= CH_0 && c <= CH_9)) return -1;
    let v = 0;
    while (i < len) {
      c = line.charCodeAt(i);
      if (c < CH_0 || c > CH_9) break;
      v = v * 10 + (c - CH_0);
      i++;
    }
    if (i < len && c !== CH_SPACE && c !== CH_TAB && c !== CH_CR) return -1;
    if (n < out.length) out[n] = sign * v;
    n++;
  }
  return n;
}

// Incremental parser. push(text) as chunks arrive, then finish(). Completed records go into
// `this.batch` (a BatchBuilder); take them with takeBatch() whenever convenient.
export class CdParser {
  constructor(fileName = 'map.cd') {
    this.fileName = fileName;
    this.resolutionMm = null;
    this.header = null;
    this.batch = new BatchBuilder();
    this.state = STATE_HEADER;
    this.lineNo = 0;
    this.carry = '';      // the partial last line of the previous chunk
    this.frameCount = 0;  // frames started so far (complete or not)
    this.lastObject = 0;
    this.lastPose = [0, 0, 0];
    this.openRecords = 0; // records of the current frame not yet complete (0 or 1)
    this.bytes = 0;
    this.ints = new Int32Array(5);
  }

  // Feeds a chunk of text. Throws CdFormatError (message "map.cd line N: ...") on a line that is
  // complete but malformed; records completed before it stay in the batch.
  push(text) {
    this.bytes += text.length;
    let start = 0;
    let data = text;
    if (this.carry) {
      data = this.carry + text;
      this.carry = '';
    }
    const len = data.length;
    while (start < len) {
      const nl = data.indexOf('\n', start);
      if (nl < 0) {
        this.carry = data.slice(start);
        return;
      }
      this.lineNo++;
      this.line(data, start, nl);
      start = nl + 1;
    }
  }

  fail(problem) {
    throw new CdFormatError(`${this.fileName} line ${this.lineNo}: ${problem}`);
  }

  line(data, start, end) {
    if (end > start && data.charCodeAt(end - 1) === CH_CR) end--;
    const first = start < end ? data.charCodeAt(start) : -1;
    if (this.state === STATE_HEADER) {
      const text = data.slice(start, end);
      const m = /^# stereomap-cd (\d+)\b(.*)$/.exec(text);
      if (!m) this.fail('not a stereomap .cd file (the first line must start with "# stereomap-cd 1")');
      if (m[1] !== '1') this.fail(`format version ${m[1]} is not supported (this viewer reads version 1)`);
      const r = /resolution_mm=(\d+)/.exec(m[2]);
      if (!r || Number(r[1]) <= 0) this.fail('the header has no resolution_mm=<positive integer>');
      this.resolutionMm = Number(r[1]);
      this.header = text;
      this.state = STATE_POSE;
      return;
    }
    if (first === 35 /* # */) {
      // Comment lines may appear anywhere; a `#free` line between records belongs to the frame
      // before it.
      if (this.state === STATE_POSE && this.frameCount > 0 && isFreeLine(data, start, end)) {
        this.freeLine(data, start + 5, end);
      }
      return;
    }
    const blank = isBlank(data, start, end);
    switch (this.state) {
      case STATE_POSE:
        if (blank) return;
        this.poseLine(data.slice(start, end));
        return;
      case STATE_CELLS:
        // An object whose cells line is empty: the cells line is this blank line.
        if (!blank) this.cellsLine(data, start, end);
        this.state = STATE_BLANK;
        return;
      case STATE_BLANK:
        if (blank) {
          this.openRecords = 0;
          this.state = STATE_POSE;
          return;
        }
        // A pose line where the blank was expected can only follow an empty cells line that was
        // taken for the separator; accept it as the start of the next record.
        if (parseInts(data.slice(start, end), this.ints) === 5) {
          this.openRecords = 0;
          this.poseLine(data.slice(start, end));
          return;
        }
        this.fail('expected a blank line after the record');
    }
  }

  poseLine(text) {
    const ints = this.ints;
    const n = parseInts(text, ints);
    if (n !== 5) {
      this.fail('expected a pose line "robot.x robot.y robot.theta object# distance_mm" (5 integers)');
    }
    const [x, y, theta, object, distance] = ints;
    if (theta < 0 || theta > 359) this.fail(`robot.theta = ${theta}: must be in [0, 359]`);
    if (object === 0 || object < -1) this.fail(`object# = ${object}: must be -1 or 1, 2, ...`);
    // A new frame starts at object# 1 or -1, and whenever the numbering or the pose says so.
    const lp = this.lastPose;
    const newFrame = this.frameCount === 0 || object <= 1 || object <= this.lastObject ||
        x !== lp[0] || y !== lp[1] || theta !== lp[2];
    if (newFrame) this.frameCount++;
    this.lastObject = object;
    lp[0] = x;
    lp[1] = y;
    lp[2] = theta;
    this.batch.addRecord(this.frameCount - 1, object, distance, x, y, theta);
    this.openRecords = 1;
    this.state = object === -1 ? STATE_BLANK : STATE_CELLS;
  }

  cellsLine(data, start, end) {
    // "x y p;x y p;..." with an optional trailing ';'. Hand-rolled: a long run has millions of
    // cells and splitting strings would allocate for each.
    let i = start;
    const batch = this.batch;
    while (i < end) {
      let c = data.charCodeAt(i);
      if (c === CH_SPACE || c === CH_SEMI || c === CH_TAB) {
        i++;
        continue;
      }
      // x
      let sign = 1;
      if (c === CH_MINUS) {
        sign = -1;
        c = data.charCodeAt(++i);
      }
      if (!(c >= CH_0 && c <= CH_9)) this.fail(`cell ${i - start + 1}: expected "x y probability"`);
      let x = 0;
      while (i < end && (c = data.charCodeAt(i)) >= CH_0 && c <= CH_9) {
        x = x * 10 + (c - CH_0);
        i++;
      }
      x *= sign;
      if (c !== CH_SPACE) this.fail(`column ${i - start + 1}: expected a space after cell.x`);
      i++;
      // y
      sign = 1;
      c = data.charCodeAt(i);
      if (c === CH_MINUS) {
        sign = -1;
        c = data.charCodeAt(++i);
      }
      if (!(c >= CH_0 && c <= CH_9)) this.fail(`column ${i - start + 1}: expected cell.y`);
      let y = 0;
      while (i < end && (c = data.charCodeAt(i)) >= CH_0 && c <= CH_9) {
        y = y * 10 + (c - CH_0);
        i++;
      }
      y *= sign;
      if (c !== CH_SPACE) this.fail(`column ${i - start + 1}: expected a space after cell.y`);
      i++;
      // probability: digits [. digits]
      c = data.charCodeAt(i);
      if (!(c >= CH_0 && c <= CH_9)) this.fail(`column ${i - start + 1}: expected a probability`);
      let whole = 0;
      while (i < end && (c = data.charCodeAt(i)) >= CH_0 && c <= CH_9) {
        whole = whole * 10 + (c - CH_0);
        i++;
      }
      let frac = 0;
      let scale = 1;
      if (i < end && c === CH_DOT) {
        i++;
        while (i < end && (c = data.charCodeAt(i)) >= CH_0 && c <= CH_9) {
          frac = frac * 10 + (c - CH_0);
          scale *= 10;
          i++;
        }
      }
      const p = whole + frac / scale;
      if (i < end && c !== CH_SEMI && c !== CH_SPACE) {
        this.fail(`column ${i - start + 1}: unexpected character after a probability`);
      }
      if (p > 1) this.fail(`column ${i - start}: probability ${p} is above 1`);
      batch.addCell(x, y, p);
    }
  }

  // The runs of a `#free` line after its tag: rows `y x0 n x1 n ...` separated by ';', runs of
  // n >= 1 cells along +x (docs/formats.md). Checked as io::parse_cd_free_line checks it.
  freeLine(data, start, end) {
    const batch = this.batch;
    batch.addFreeLine(this.frameCount - 1);
    const ints = this.freeInts || (this.freeInts = new Int32Array(1024));
    let lastY = -Infinity;
    let row = 0;
    while (start <= end) {
      let semi = start;
      while (semi < end && data.charCodeAt(semi) !== CH_SEMI) semi++;
      row++;
      const text = data.slice(start, semi);
      start = semi + 1;
      if (isBlank(text, 0, text.length)) continue;
      let n = parseInts(text, ints);
      if (n > ints.length) {
        this.freeInts = new Int32Array(2 * n);
        n = parseInts(text, this.freeInts);
      }
      const v = this.freeInts;
      if (n < 0) this.fail(`#free row ${row}: expected integers "y x0 n ..."`);
      if (n < 3 || n % 2 !== 1) this.fail(`#free row ${row}: expected "y" then "x0 n" pairs`);
      const y = v[0];
      if (y <= lastY) this.fail(`#free row ${row}: rows must be in ascending y, each once`);
      lastY = y;
      let next = -Infinity;  // one past the previous run
      for (let k = 1; k < n; k += 2) {
        const x0 = v[k];
        const len = v[k + 1];
        if (len < 1) this.fail(`#free row ${row}: a run's length must be >= 1`);
        if (x0 <= next) this.fail(`#free row ${row}: runs must ascend without touching`);
        next = x0 + len;
        batch.addFreeRun(y, x0, len);
      }
    }
  }

  // Records complete so far, as a batch (see BatchBuilder); an incomplete last record stays.
  takeBatch() {
    return this.batch.take(this.openRecords);
  }

  // Ends the input. Returns {truncated, message}: truncated when the text stopped inside a
  // record (a run that is still writing, or was killed); that record is dropped.
  finish() {
    const partial = this.carry.trim().length > 0;
    if (this.state === STATE_HEADER) {
      if (partial) this.fail('not a stereomap .cd file (the first line must start with "# stereomap-cd 1")');
      return { truncated: false, empty: true, message: `${this.fileName} is empty` };
    }
    const truncated = partial || this.openRecords > 0;
    if (this.openRecords > 0) {
      this.batch.dropLastRecord();
      this.openRecords = 0;
    }
    this.state = STATE_POSE;
    this.carry = '';
    return {
      truncated,
      empty: false,
      message: truncated ?
        `${this.fileName}: the last record is truncated after line ${this.lineNo} (it was left out)` : '',
    };
  }
}

// Whether the line [start, end) is a `#free` line: the tag, then a blank or the line's end.
function isFreeLine(data, start, end) {
  if (end - start < 5 || data.slice(start, start + 5) !== '#free') return false;
  if (end - start === 5) return true;
  const c = data.charCodeAt(start + 5);
  return c === CH_SPACE || c === CH_TAB;
}

function isBlank(data, start, end) {
  for (let i = start; i < end; i++) {
    const c = data.charCodeAt(i);
    if (c !== CH_SPACE && c !== CH_TAB && c !== CH_CR) return false;
  }
  return true;
}

// All frames of a run, in flat typed arrays: per frame its pose and its first record; per record
// its object#, distance and first cell; per cell x, y and probability; per frame with a `#free`
// line its first run and run count (-1 and 0 without), per run y, x0 and n. Frames are numbered from
// `baseFrame` (0 for a run read from map.cd; a live page that joined late starts higher).
export class FrameStore {
  constructor() {
    this.clear();
  }
  clear() {
    this.baseFrame = 0;
    this.framePose = new GrowableArray(Int32Array, 3 * 1024);
    this.frameRecStart = new GrowableArray(Int32Array, 1024);
    this.recObject = new GrowableArray(Int32Array, 1024);
    this.recDistance = new GrowableArray(Int32Array, 1024);
    this.recCellStart = new GrowableArray(Int32Array, 1024);
    this.cellXY = new GrowableArray(Int32Array, 8192);
    this.cellP = new GrowableArray(Float32Array, 4096);
    this.bounds = null;  // {minX, minY, maxX, maxY} in cells over poses and cells
    this.maxDistanceMm = 0;
    this.frameFreeStart = new GrowableArray(Int32Array, 1024);
    this.frameFreeCount = new GrowableArray(Int32Array, 1024);
    this.freeRuns = new GrowableArray(Int32Array, 3 * 4096);
    this.freeFrames = 0;     // frames that have a #free line
    this.freeBounds = null;  // {minX, minY, maxX, maxY} in cells over the #free lines' cells
  }
  get frameCount() {
    return this.frameRecStart.length;
  }
  // Makes room for a file of `bytes` bytes at once. Growing by doubling instead allocates and
  // copies ever larger arrays, which for a long run takes tens of milliseconds on the page's
  // thread each time. The ratios are generous figures for .cd text: a cell takes at least 8 bytes
  // ("1 2 0.5;"), a record line at least 12, a frame at least one record.
  reserveForBytes(bytes) {
    const cells = Math.ceil(bytes / 12);
    const records = Math.ceil(bytes / 60);
    this.cellXY.reserve(2 * cells);
    this.cellP.reserve(cells);
    this.recObject.reserve(records);
    this.recDistance.reserve(records);
    this.recCellStart.reserve(records);
    this.frameRecStart.reserve(records);
    this.framePose.reserve(3 * records);
  }
  get cellCount() {
    return this.cellP.length;
  }
  // Global index one past the last frame held.
  get endFrame() {
    return this.baseFrame + this.frameCount;
  }
  growBounds(x, y, key = 'bounds') {
    const b = this[key];
    if (!b) {
      this[key] = { minX: x, minY: y, maxX: x, maxY: y };
      return;
    }
    if (x < b.minX) b.minX = x;
    if (x > b.maxX) b.maxX = x;
    if (y < b.minY) b.minY = y;
    if (y > b.maxY) b.maxY = y;
  }
  // Appends a batch. Its first record must continue the last frame or start frame `endFrame`
  // (records of earlier frames are skipped: a live page gets some twice when it joins). Returns
  // false, appending nothing more, at a gap in the frame numbers (the caller resynchronises).
  appendBatch(batch) {
    const n = batch.recFrame.length;
    if (n === 0) {
      this.appendFree(batch);  // the #free line of a frame whose records came before
      return true;
    }
    if (this.frameCount === 0 && this.recObject.length === 0) {
      this.baseFrame = batch.recFrame[0];  // an empty store starts wherever its input starts
    }
    // Records already held: frames before the last one, and objects of the last frame up to
    // the last object number held.
    let r = 0;
    let cell = 0;
    for (; r < n; r++) {
      const f = batch.recFrame[r];
      const held = f < this.endFrame - 1 ||
        (f === this.endFrame - 1 && batch.recObject[r] <= this.lastObjectOfLastFrame());
      if (!held) break;
      cell += batch.recCells[r];
    }
    // The rest must be contiguous: each record in the current frame or the next one.
    let end = r;
    let expected = this.endFrame;
    for (; end < n; end++) {
      const f = batch.recFrame[end];
      if (f === expected) expected++;
      else if (f !== expected - 1) break;
    }
    const recStart = this.recObject.length;
    let cellStart = this.cellP.length;
    const firstCell = cell;
    this.recObject.appendArray(batch.recObject.subarray(r, end));
    this.recDistance.appendArray(batch.recDistance.subarray(r, end));
    this.recCellStart.reserve(recStart + end - r);
    let lastFrame = this.endFrame - 1;
    for (let k = r; k < end; k++) {
      const f = batch.recFrame[k];
      if (f !== lastFrame) {
        const x = batch.recPose[3 * k];
        const y = batch.recPose[3 * k + 1];
        this.framePose.push(x);
        this.framePose.push(y);
        this.framePose.push(batch.recPose[3 * k + 2]);
        this.frameRecStart.push(recStart + k - r);
        this.frameFreeStart.push(-1);
        this.frameFreeCount.push(0);
        this.growBounds(x, y);
        lastFrame = f;
      }
      this.recCellStart.push(cellStart);
      cellStart += batch.recCells[k];
      if (batch.recDistance[k] > this.maxDistanceMm) this.maxDistanceMm = batch.recDistance[k];
    }
    const cellCount = cellStart - this.cellP.length;
    const xy = batch.cellXY.subarray(2 * firstCell, 2 * (firstCell + cellCount));
    this.cellXY.appendArray(xy);
    this.cellP.appendArray(batch.cellP.subarray(firstCell, firstCell + cellCount));
    for (let i = 0; i < xy.length; i += 2) this.growBounds(xy[i], xy[i + 1]);
    this.appendFree(batch);
    return end === n;
  }
  // The batch's #free lines, each to its frame if that is held and has none yet.
  appendFree(batch) {
    if (!batch.freeFrame) return;
    let run = 0;
    for (let k = 0; k < batch.freeFrame.length; k++) {
      const count = batch.freeRunCount[k];
      const f = batch.freeFrame[k] - this.baseFrame;
      if (f >= 0 && f < this.frameCount && this.frameFreeStart.data[f] < 0) {
        this.frameFreeStart.data[f] = this.freeRuns.length / 3;
        this.frameFreeCount.data[f] = count;
        const runs = batch.freeRuns.subarray(3 * run, 3 * (run + count));
        this.freeRuns.appendArray(runs);
        for (let i = 0; i < runs.length; i += 3) {
          this.growBounds(runs[i + 1], runs[i], 'freeBounds');
          this.growBounds(runs[i + 1] + runs[i + 2] - 1, runs[i], 'freeBounds');
        }
        this.freeFrames++;
      }
      run += count;
    }
  }
  // Runs [begin, end) (in freeRuns, 3 numbers each) of local frame f's #free line; null when the
  // frame has none.
  frameFree(f) {
    const start = this.frameFreeStart.data[f];
    if (start < 0) return null;
    return [start, start + this.frameFreeCount.data[f]];
  }
  lastObjectOfLastFrame() {
    if (this.recObject.length === 0) return 0;
    return this.recObject.data[this.recObject.length - 1];
  }
  // Cell index range [begin, end) of local frame f.
  frameCells(f) {
    const r0 = this.frameRecStart.data[f];
    const r1 = f + 1 < this.frameCount ? this.frameRecStart.data[f + 1] : this.recObject.length;
    const c0 = r0 < this.recCellStart.length ? this.recCellStart.data[r0] : this.cellP.length;
    const c1 = r1 < this.recCellStart.length ? this.recCellStart.data[r1] : this.cellP.length;
    return [c0, c1];
  }
  // Object records [begin, end) of local frame f.
  frameRecords(f) {
    const r0 = this.frameRecStart.data[f];
    const r1 = f + 1 < this.frameCount ? this.frameRecStart.data[f + 1] : this.recObject.length;
    return [r0, r1];
  }
  pose(f) {
    const d = this.framePose.data;
    return [d[3 * f], d[3 * f + 1], d[3 * f + 2]];
  }
}

// Parses the `.cd` text of frame `frame` alone (a live `frame` event: the bytes the run appended
// to map.cd for that frame, records and `#free` line) into `builder`, with the parser that reads
// map.cd, so that live frames and map.cd frames take the same path into the store. Throws
// CdFormatError when the text is malformed or is not exactly one whole frame; the builder may
// then hold part of it (the live page drops its builders and reloads map.cd).
export function parseCdFrame(text, frame, builder = new BatchBuilder(), name = `live frame ${frame}`) {
  const parser = new CdParser(name);
  // A body without the file's header, whose first record starts frame `frame` (its object# is
  // 1 or -1, so the parser counts a new frame there).
  parser.state = STATE_POSE;
  parser.frameCount = frame;
  parser.batch = builder;
  const records = builder.recordCount;
  parser.push(text);
  const end = parser.finish();
  if (end.truncated) parser.fail('the frame is cut short');
  if (builder.recordCount === records || parser.frameCount !== frame + 1) {
    parser.fail('the text is not one whole frame');
  }
  return builder;
}

// Reads a .cd body (a ReadableStream of bytes) chunk by chunk; `onBatch(batch, bytes)` gets the
// complete records parsed at least every `batchBytes` of text and at the end. Resolves with
// {truncated, empty, message, resolutionMm, bytes}; a malformed line rejects with its
// CdFormatError after the records before it were handed over. Used by the Worker and, for
// small files, by the page itself (app.mjs readCd says why).
export async function readCdStream(body, { name = 'map.cd', batchBytes = 512 * 1024, onBatch }) {
  const parser = new CdParser(name);
  const reader = body.getReader();
  const decoder = new TextDecoder('ascii');
  let sinceBatch = 0;
  let bytes = 0;
  const post = () => {
    onBatch(parser.takeBatch(), bytes, parser.resolutionMm);
    sinceBatch = 0;
  };
  for (;;) {
    const { done, value } = await reader.read();
    if (done) break;
    bytes += value.byteLength;
    sinceBatch += value.byteLength;
    try {
      parser.push(decoder.decode(value, { stream: true }));
    } catch (e) {
      // Records before the bad line are still worth showing.
      post();
      throw e;
    }
    if (sinceBatch >= batchBytes) post();
  }
  parser.push(decoder.decode());
  const end = parser.finish();
  post();
  return { truncated: end.truncated, empty: end.empty, message: end.message, resolutionMm: parser.resolutionMm, bytes };
}
