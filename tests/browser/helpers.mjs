// Shared pieces of the browser tests: a run folder written by hand following contracts.md,
// `stereomap view` started on it, Debian's Chromium driven by playwright-core, and reading
// canvas pixels at known cells.

import { spawn } from 'node:child_process';
import fs from 'node:fs';
import net from 'node:net';
import os from 'node:os';
import zlib from 'node:zlib';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';

// ctest passes the paths; by hand (`node --test` in this folder) the default build/ is used.
const BUILD = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../../build');
export const STEREOMAP_BIN = process.env.STEREOMAP_BIN || path.join(BUILD, 'bin/stereomap');
export const LIVE_PRODUCER = process.env.STEREOMAP_LIVE_PRODUCER || path.join(BUILD, 'bin/viewer_live_producer');
export const ARTIFACTS = process.env.STEREOMAP_ARTIFACTS || path.join(BUILD, 'browser-artifacts');
export const CHROMIUM = process.env.STEREOMAP_CHROMIUM || '/usr/bin/chromium';
export const MOSQUITTO = process.env.STEREOMAP_MOSQUITTO || '/usr/sbin/mosquitto';

export const CD_HEADER =
  '# stereomap-cd 1 resolution_mm=100 units: robot x y in cells, theta in whole degrees 0-359, distance in mm\n';

export function tempDir(prefix) {
  return fs.mkdtempSync(path.join(os.tmpdir(), prefix));
}

// The .cd text of frames given as {pose: [x, y, theta], objects: [{d, cells: [[x, y, p], ...]}],
// free: [[x, y], ...] (optional: the frame's #free line)}.
export function cdText(frames) {
  let out = CD_HEADER;
  for (const f of frames) {
    const pose = f.pose.join(' ');
    if (!f.objects.length) {
      out += `${pose} -1 -1\n\n`;
    }
    f.objects.forEach((o, k) => {
      out += `${pose} ${k + 1} ${o.d}\n`;
      out += o.cells.map(([x, y, p]) => `${x} ${y} ${p.toFixed(4)};`).join('') + '\n\n';
    });
    if (f.free) out += freeLine(f.free);
  }
  return out;
}

// A deterministic random number generator in [0, 1) (a linear congruential generator).
export function seededRandom(seed) {
  let s = seed;
  return () => {
    s = (s * 1103515245 + 12345) % 2147483648;
    return s / 2147483648;
  };
}

// The poses [x, y, theta] of a lap round the room of cells (x0, y0) to (x1, y1), one a cell,
// counter-clockwise from (x0, y0).
export function roomLap(x0, y0, x1, y1) {
  const lap = [];
  for (let x = x0; x < x1; x++) lap.push([x, y0, 0]);
  for (let y = y0; y < y1; y++) lap.push([x1, y, 90]);
  for (let x = x1; x > x0; x--) lap.push([x, y1, 180]);
  for (let y = y1; y > y0; y--) lap.push([x0, y, 270]);
  return lap;
}

// What a FrameStore (cd.mjs) holds, frame by frame, as plain data: to compare the store of a page
// fed live frames with one read from map.cd. Self-contained (no imports, no closures), so that
// a page can run it too: page.evaluate(`(${storeContents})(window.stereomapViewer.state.store)`).
export function storeContents(store) {
  const frames = [];
  for (let f = 0; f < store.frameCount; f++) {
    const [r0, r1] = store.frameRecords(f);
    const records = [];
    for (let r = r0; r < r1; r++) {
      const c0 = store.recCellStart.data[r];
      const c1 = r + 1 < store.recObject.length ? store.recCellStart.data[r + 1] : store.cellCount;
      const cells = [];
      for (let c = c0; c < c1; c++) cells.push(store.cellXY.data[2 * c], store.cellXY.data[2 * c + 1], store.cellP.data[c]);
      records.push({ object: store.recObject.data[r], distance: store.recDistance.data[r], cells });
    }
    const free = store.frameFree(f);
    frames.push({
      frame: store.baseFrame + f,
      pose: store.pose(f),
      records,
      free: free ? Array.from(store.freeRuns.data.subarray(3 * free[0], 3 * free[1])) : null,
    });
  }
  return frames;
}

// A #free line (docs/formats.md): per row in ascending y, `y x0 n ...` with maximal runs.
export function freeLine(cells) {
  const rows = new Map();
  for (const [x, y] of cells) {
    if (!rows.has(y)) rows.set(y, new Set());
    rows.get(y).add(x);
  }
  const parts = [...rows.keys()].sort((a, b) => a - b).map((y) => {
    const xs = [...rows.get(y)].sort((a, b) => a - b);
    const runs = [];
    for (const x of xs) {
      const last = runs[runs.length - 1];
      if (last && last[0] + last[1] === x) last[1]++;
      else runs.push([x, 1]);
    }
    return [y, ...runs.flat()].join(' ');
  });
  return parts.length ? `#free ${parts.join(';')}\n` : '#free\n';
}

// A map_server pair: `cells(x, y)` gives the PGM value of map cell (x, y), y up from the origin
// cell, which sits at world cell (originX, originY).
export function writeRosMap(stem, { width, height, originX, originY, resolutionMm = 100, cells }) {
  const header = Buffer.from(`P5\n# written by the browser test\n${width} ${height}\n255\n`, 'ascii');
  const pixels = Buffer.alloc(width * height);
  for (let row = 0; row < height; row++) {
    const y = height - 1 - row;  // PGM row 0 is the top of the map
    for (let x = 0; x < width; x++) pixels[row * width + x] = cells(x + originX, y + originY);
  }
  fs.writeFileSync(`${stem}.pgm`, Buffer.concat([header, pixels]));
  const res = resolutionMm / 1000;
  fs.writeFileSync(`${stem}.yaml`, [
    `image: ${path.basename(stem)}.pgm`,
    `resolution: ${res}`,
    `origin: [${(originX * resolutionMm) / 1000}, ${(originY * resolutionMm) / 1000}, 0.0]`,
    'negate: 0',
    'occupied_thresh: 0.65',
    'free_thresh: 0.196',
    '',
  ].join('\n'));
}

// Starts `stereomap view DIR --port 0` and resolves with {url, port, process} once it prints its
// address.
export function startView(dir, extraArgs = []) {
  return startServer(STEREOMAP_BIN, ['view', dir, '--port', '0', ...extraArgs],
    /serving .* at (http:\/\/[^ ]+)/);
}

// Starts the live producer on DIR; `send(line)` writes a command, `waitFor(regex)` waits for a
// line of its output.
export function startProducer(dir, ringFrames) {
  const args = ringFrames ? [dir, String(ringFrames)] : [dir];
  return startServer(LIVE_PRODUCER, args, /^PORT (\d+)$/m, (m) => `http://127.0.0.1:${m[1]}/`);
}

function startServer(bin, args, pattern, toUrl = (m) => m[1]) {
  return new Promise((resolve, reject) => {
    const child = spawn(bin, args, { stdio: ['pipe', 'pipe', 'pipe'] });
    let out = '';
    let err = '';
    const waiters = [];
    const check = () => {
      for (let i = waiters.length - 1; i >= 0; i--) {
        const m = waiters[i].re.exec(out);
        if (m) {
          waiters[i].resolve(m);
          waiters.splice(i, 1);
        }
      }
    };
    const handle = {
      process: child,
      stdout: () => out,
      stderr: () => err,
      send: (line) => child.stdin.write(`${line}\n`),
      waitFor: (re, timeoutMs = 10000) => new Promise((res, rej) => {
        const timer = setTimeout(() => rej(new Error(`timed out waiting for ${re} in: ${out}`)), timeoutMs);
        waiters.push({ re, resolve: (m) => { clearTimeout(timer); res(m); } });
        check();
      }),
      exited: new Promise((res) => child.on('exit', (code, signal) => res({ code, signal }))),
    };
    let started = false;
    child.stdout.on('data', (d) => {
      out += d;
      check();
      const m = pattern.exec(out);
      if (m && !started) {
        started = true;
        handle.url = toUrl(m);
        handle.port = Number(new URL(handle.url).port);
        resolve(handle);
      }
    });
    child.stderr.on('data', (d) => { err += d; });
    child.on('error', reject);
    child.on('exit', (code) => {
      if (!started) reject(new Error(`${bin} exited with ${code} before serving: ${err}`));
    });
  });
}

// Stops a server with SIGINT (as Ctrl-C does) and resolves with its exit status.
export async function stopServer(handle) {
  handle.process.kill('SIGINT');
  return handle.exited;
}

export async function launchBrowser() {
  const profile = tempDir('stereomap-chromium-');
  const context = await chromium.launchPersistentContext(profile, {
    executablePath: CHROMIUM,
    headless: true,
    viewport: { width: 1200, height: 800 },
    deviceScaleFactor: 1,
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
      '--disable-background-networking', '--disable-component-update', '--disable-sync'],
  });
  return {
    context,
    close: async () => {
      await context.close();
      fs.rmSync(profile, { recursive: true, force: true });
    },
  };
}

export async function screenshot(page, name) {
  fs.mkdirSync(ARTIFACTS, { recursive: true });
  const file = path.join(ARTIFACTS, `${name}.png`);
  await page.screenshot({ path: file });
  return file;
}

// Screen position (CSS px within the canvas) of the centre of cell (i, j), computed here from
// the view the test set, not with the page's own code: x right, y up, resolution 100 mm.
export function cellCentreOnCanvas(view, canvasSize, i, j, resolutionMm = 100) {
  const s = view.pxPerM / 1000;
  const x = canvasSize.width / 2 + ((i + 0.5) * resolutionMm - view.cxMm) * s;
  const y = canvasSize.height / 2 - ((j + 0.5) * resolutionMm - view.cyMm) * s;
  return { x: Math.floor(x), y: Math.floor(y) };
}

// RGBA of the canvas pixel at (x, y) CSS px (the tests run at device scale 1).
export async function pixel(page, canvasId, x, y) {
  return page.evaluate(([id, px, py]) => {
    const c = document.getElementById(id);
    return Array.from(c.getContext('2d').getImageData(px, py, 1, 1).data);
  }, [canvasId, x, y]);
}

export async function canvasSize(page, canvasId) {
  return page.evaluate((id) => {
    const r = document.getElementById(id).getBoundingClientRect();
    return { width: r.width, height: r.height, left: r.left, top: r.top };
  }, canvasId);
}

// A free TCP port on the loopback (the kernel's choice, released at once).
export function freePort() {
  return new Promise((resolve, reject) => {
    const server = net.createServer();
    server.on('error', reject);
    server.listen(0, '127.0.0.1', () => {
      const { port } = server.address();
      server.close(() => resolve(port));
    });
  });
}

// A Mosquitto broker of the test's own, configured as tests/fleet/fleet_e2e_test.cpp's Broker
// does: loopback, a free port, persistence in its folder, `user root` when run as root.
export async function startBroker(dir) {
  fs.mkdirSync(dir, { recursive: true });
  const port = await freePort();
  const conf = path.join(dir, 'mosquitto.conf');
  fs.writeFileSync(conf, [
    `listener ${port} 127.0.0.1`,
    'allow_anonymous true',
    'persistence true',
    `persistence_location ${dir}/`,
    `log_dest file ${path.join(dir, 'mosquitto.log')}`,
    'max_queued_messages 100000',
    'set_tcp_nodelay true',
    ...(process.getuid && process.getuid() === 0 ? ['user root'] : []),
    '',
  ].join('\n'));
  const child = spawn(MOSQUITTO, ['-c', conf], { stdio: 'ignore' });
  const exited = new Promise((res) => child.on('exit', (code, signal) => res({ code, signal })));
  const deadline = Date.now() + 10000;
  for (;;) {
    const open = await new Promise((res) => {
      const s = net.connect(port, '127.0.0.1', () => { s.destroy(); res(true); });
      s.on('error', () => res(false));
    });
    if (open) break;
    if (Date.now() > deadline) {
      child.kill('SIGKILL');
      throw new Error(`mosquitto did not listen on ${port}`);
    }
    await new Promise((res) => setTimeout(res, 50));
  }
  return { url: `mqtt://127.0.0.1:${port}`, port, process: child, exited };
}

// Decodes a PNG file (8-bit RGB or RGBA, not interlaced, as Chromium writes them) into
// {width, height, rgba(x, y)}: enough to check pixels of a downloaded or screenshot PNG.
export function readPng(file) {
  const buf = fs.readFileSync(file);
  if (buf.subarray(0, 8).toString('latin1') !== '\x89PNG\r\n\x1a\n') throw new Error(`${file}: not a PNG`);
  let pos = 8;
  let width = 0;
  let height = 0;
  let bitDepth = 0;
  let colourType = 0;
  let interlace = 0;
  const idat = [];
  while (pos < buf.length) {
    const len = buf.readUInt32BE(pos);
    const type = buf.subarray(pos + 4, pos + 8).toString('latin1');
    const data = buf.subarray(pos + 8, pos + 8 + len);
    if (type === 'IHDR') {
      width = data.readUInt32BE(0);
      height = data.readUInt32BE(4);
      [bitDepth, colourType] = [data[8], data[9]];
      interlace = data[12];
    } else if (type === 'IDAT') {
      idat.push(data);
    } else if (type === 'IEND') {
      break;
    }
    pos += 12 + len;
  }
  const channels = { 2: 3, 6: 4 }[colourType];
  if (bitDepth !== 8 || !channels || interlace) {
    throw new Error(`${file}: bit depth ${bitDepth}, colour type ${colourType}, interlace ${interlace}: not read here`);
  }
  const raw = zlib.inflateSync(Buffer.concat(idat));
  const stride = width * channels;
  const out = Buffer.alloc(height * stride);
  for (let y = 0; y < height; y++) {
    const filter = raw[y * (stride + 1)];
    const line = raw.subarray(y * (stride + 1) + 1, (y + 1) * (stride + 1));
    for (let i = 0; i < stride; i++) {
      const a = i >= channels ? out[y * stride + i - channels] : 0;
      const b = y > 0 ? out[(y - 1) * stride + i] : 0;
      const c = i >= channels && y > 0 ? out[(y - 1) * stride + i - channels] : 0;
      let v = line[i];
      if (filter === 1) v += a;
      else if (filter === 2) v += b;
      else if (filter === 3) v += (a + b) >> 1;
      else if (filter === 4) {
        const p = a + b - c;
        const pa = Math.abs(p - a);
        const pb = Math.abs(p - b);
        const pc = Math.abs(p - c);
        v += pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
      } else if (filter !== 0) {
        throw new Error(`${file}: row ${y}: filter ${filter}`);
      }
      out[y * stride + i] = v & 255;
    }
  }
  return {
    width,
    height,
    rgba: (x, y) => {
      const o = y * stride + x * channels;
      return channels === 4 ? [...out.subarray(o, o + 4)] : [...out.subarray(o, o + 3), 255];
    },
  };
}
