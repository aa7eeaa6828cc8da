// Readers for maps in the ROS map_server convention (map.pgm + map.yaml, sonar.pgm, gt/map.pgm):
// a binary PGM whose first row is the top of the map, and a small YAML file with the image name,
// the resolution in metres per cell and the world position of the lower-left corner. No DOM.

export class MapFormatError extends Error {}

// Reads the keys map_server uses from its YAML file. Only that flat subset of YAML is accepted
// (key: value, origin as a [x, y, yaw] list, # comments); anything else is an error naming the line.
export function parseMapYaml(text, fileName = 'map.yaml') {
  const out = { negate: 0, occupied_thresh: 0.65, free_thresh: 0.196 };
  const lines = text.split('\n');
  lines.forEach((raw, k) => {
    const line = raw.replace(/\s+#.*$/, '').replace(/^#.*$/, '').trim();
    if (!line) return;
    const m = /^([A-Za-z_][A-Za-z0-9_]*)\s*:\s*(.*)$/.exec(line);
    if (!m) throw new MapFormatError(`${fileName} line ${k + 1}: expected "key: value"`);
    const [, key, value] = m;
    const number = (v) => {
      const x = Number(v);
      if (v === '' || !Number.isFinite(x)) {
        throw new MapFormatError(`${fileName} line ${k + 1}: ${key} = "${v}": not a number`);
      }
      return x;
    };
    switch (key) {
      case 'image':
        out.image = value.replace(/^["']|["']$/g, '');
        break;
      case 'resolution':
      case 'negate':
      case 'occupied_thresh':
      case 'free_thresh':
        out[key] = number(value);
        break;
      case 'origin': {
        const list = /^\[(.*)\]$/.exec(value);
        if (!list) throw new MapFormatError(`${fileName} line ${k + 1}: origin must be [x, y, yaw]`);
        const parts = list[1].split(',').map((s) => number(s.trim()));
        if (parts.length !== 3) throw new MapFormatError(`${fileName} line ${k + 1}: origin must be [x, y, yaw]`);
        out.origin = parts;
        break;
      }
      default:
        break;  // mode, etc.: not needed to draw the map
    }
  });
  for (const key of ['image', 'resolution', 'origin']) {
    if (out[key] === undefined) throw new MapFormatError(`${fileName}: missing "${key}"`);
  }
  if (!(out.resolution > 0)) throw new MapFormatError(`${fileName}: resolution = ${out.resolution}: must be > 0`);
  return out;
}

// Reads a binary (P5) 8-bit PGM. Returns {width, height, data} with data row-major, row 0 at the
// top as in the file.
export function parsePgm(buffer, fileName = 'map.pgm') {
  const bytes = new Uint8Array(buffer);
  let pos = 0;
  const token = () => {
    // Whitespace and # comments separate header tokens.
    for (;;) {
      while (pos < bytes.length && isSpace(bytes[pos])) pos++;
      if (bytes[pos] === 35) {
        while (pos < bytes.length && bytes[pos] !== 10) pos++;
        continue;
      }
      break;
    }
    const start = pos;
    while (pos < bytes.length && !isSpace(bytes[pos])) pos++;
    return String.fromCharCode(...bytes.subarray(start, pos));
  };
  if (token() !== 'P5') throw new MapFormatError(`${fileName}: not a binary PGM (P5)`);
  const width = Number(token());
  const height = Number(token());
  const maxval = Number(token());
  if (!(Number.isInteger(width) && width > 0 && Number.isInteger(height) && height > 0)) {
    throw new MapFormatError(`${fileName}: bad size ${width}x${height}`);
  }
  if (!(maxval > 0 && maxval <= 255)) {
    throw new MapFormatError(`${fileName}: maxval ${maxval}: only 8-bit PGM is read`);
  }
  pos++;  // the single whitespace byte after maxval
  const need = width * height;
  if (bytes.length - pos < need) {
    throw new MapFormatError(`${fileName}: truncated (${bytes.length - pos} of ${need} pixel bytes)`);
  }
  return { width, height, maxval, data: bytes.slice(pos, pos + need) };
}

function isSpace(b) {
  return b === 32 || b === 9 || b === 10 || b === 13;
}

// A map placed in the world: its raster plus the world rectangle it covers, in mm.
export class PlacedMap {
  constructor(yaml, pgm) {
    this.yaml = yaml;
    this.pgm = pgm;
    this.cellMm = yaml.resolution * 1000;
    this.x0Mm = yaml.origin[0] * 1000;
    this.y0Mm = yaml.origin[1] * 1000;
    this.widthMm = pgm.width * this.cellMm;
    this.heightMm = pgm.height * this.cellMm;
  }
  // The PGM value under world point (x, y) in mm, or undefined outside the map.
  valueAt(xMm, yMm) {
    const col = Math.floor((xMm - this.x0Mm) / this.cellMm);
    const rowUp = Math.floor((yMm - this.y0Mm) / this.cellMm);
    if (col < 0 || rowUp < 0 || col >= this.pgm.width || rowUp >= this.pgm.height) return undefined;
    return this.pgm.data[(this.pgm.height - 1 - rowUp) * this.pgm.width + col];
  }
  // Occupancy probability map_server reads from a value: (255 - v) / 255, or v / 255 with negate.
  static probability(value, negate) {
    return negate ? value / 255 : (255 - value) / 255;
  }
}
