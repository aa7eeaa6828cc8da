// Live mode's event stream (the server's /live/events, fed by viewer::LiveChannel). Frames are
// numbered like map.cd's frames; the page loads map.cd first, then asks for the frames after it.
// Events: hello, frame (id = frame number), images, fov, resync (this page fell behind: reload
// map.cd), end (the run finished).

import { BatchBuilder, batchFromLiveFrame } from './cd.mjs';

export class LiveClient {
  // handlers: {onHello(info), onFrames(batch), onImages(version), onFov(fov), onResync(),
  // onEnd(info), onState(text)}. Frames are merged into one batch per animation frame, so a burst
  // of events costs one redraw.
  constructor(handlers) {
    this.h = handlers;
    this.source = null;
    this.builder = new BatchBuilder();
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
      const seq = Number(e.lastEventId);
      this.lastSeq = seq;
      batchFromLiveFrame(seq, JSON.parse(e.data), this.builder);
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
    if (this.builder.recordCount === 0) return;
    this.h.onFrames(this.builder.take(0));
  }

  stop() {
    if (this.source) {
      this.source.close();
      this.source = null;
    }
    this.builder = new BatchBuilder();
    this.flushPending = false;
  }
}
