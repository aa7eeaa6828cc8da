// Live mode's event stream (the server's /live/events, fed by viewer::LiveChannel). Frames are
// numbered like map.cd's frames; the page loads map.cd first, then asks for the frames after it.
// Events: hello, frame (id = frame number), images, fov, resync (this page fell behind: reload
// map.cd), end (the run finished). A frame's data is its `.cd` text, the bytes map.cd holds for
// it, read by the parser that reads map.cd (cd.mjs). A fleet master's frames start with a line
// `#robot ID N`: the robot and the frame's index in its robots/ID/map.cd; each robot's frames
// are batched apart.

import { BatchBuilder, parseCdFrame } from './cd.mjs';

const ROBOT_LINE = /^#robot (\S+) (\d+)\n/;

export class LiveClient {
  // handlers: {onHello(info), onFrames(batch, robot), onImages(version), onFov(fov), onResync(),
  // onEnd(info), onState(text)}. Frames are merged into one batch per robot ('' for a run's own
  // frames) and animation frame, so a burst of events costs one redraw.
  constructor(handlers) {
    this.h = handlers;
    this.source = null;
    this.builders = new Map();
    this.flushPending = false;
    this.lastSeq = -1;
  }

  start(fromSeq) {
    this.stop();
    const url = fromSeq === null || fromSeq === undefined ?
      '/live/events' : `/live/events?from=${Math.max(0, fromSeq)}`;
    const source = new EventSource(url);
    this.source = source;
    source.addEventListener('open', () => this.h.onState('live'));
    source.addEventListener('error', () => {
      // EventSource reconnects by itself (with Last-Event-ID); say so meanwhile.
      if (this.source === source) this.h.onState(source.readyState === 2 ? 'disconnected' : 'reconnecting');
    });
    source.addEventListener('hello', (e) => this.h.onHello(JSON.parse(e.data)));
    source.addEventListener('frame', (e) => {
      this.lastSeq = Number(e.lastEventId);
      // EventSource drops the text's last line end: put it back.
      const text = `${e.data}\n`;
      const m = ROBOT_LINE.exec(text);
      const robot = m ? m[1] : '';
      let builder = this.builders.get(robot);
      if (!builder) {
        builder = new BatchBuilder();
        this.builders.set(robot, builder);
      }
      try {
        parseCdFrame(text, m ? Number(m[2]) : this.lastSeq, builder);
      } catch (err) {
        // map.cd has every frame: start over from it rather than show a broken one.
        console.error(err);
        this.stop();
        this.h.onResync();
        return;
      }
      this.scheduleFlush();
    });
    source.addEventListener('images', (e) => this.h.onImages(JSON.parse(e.data).images));
    source.addEventListener('fov', (e) => this.h.onFov(JSON.parse(e.data)));
    source.addEventListener('resync', () => {
      this.stop();
      this.h.onResync();
    });
    source.addEventListener('end', (e) => {
      this.flush();
      this.stop();
      this.h.onEnd(JSON.parse(e.data));
    });
  }

  scheduleFlush() {
    if (this.flushPending) return;
    this.flushPending = true;
    const run = () => this.flush();
    // Hidden tabs get no animation frames; a timer keeps the store current there too.
    if (typeof document !== 'undefined' && document.hidden) setTimeout(run, 100);
    else requestAnimationFrame(run);
  }

  flush() {
    this.flushPending = false;
    for (const [robot, builder] of this.builders) {
      if (builder.recordCount > 0) this.h.onFrames(builder.take(0), robot);
    }
  }

  stop() {
    if (this.source) {
      this.source.close();
      this.source = null;
    }
    this.builders = new Map();
    this.flushPending = false;
  }
}
