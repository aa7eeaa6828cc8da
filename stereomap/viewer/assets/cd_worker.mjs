// Loads and parses map.cd off the page's thread, so that a long run (tens of MB) never freezes
// the page: the file is streamed, parsed chunk by chunk, and complete records are posted back
// in batches (typed arrays, transferred without copying).
//
// Messages to the page: {type: 'batch', batch, bytes, total}, then one of
// {type: 'done', truncated, message, resolutionMm, bytes}, {type: 'missing'} (404) or
// {type: 'error', message}.

import { CdParser, CdFormatError, batchTransferables } from './cd.mjs';

// Post a batch at least this often (bytes of text parsed), so the page can show progress.
const BATCH_BYTES = 512 * 1024;

self.onmessage = async (event) => {
  const { url, name } = event.data;
  try {
    const response = await fetch(url, { cache: 'no-store' });
    if (response.status === 404) {
      self.postMessage({ type: 'missing' });
      return;
    }
    if (!response.ok) throw new Error(`${url}: HTTP ${response.status}`);
    const total = Number(response.headers.get('Content-Length')) || 0;
    const parser = new CdParser(name || 'map.cd');
    const reader = response.body.getReader();
    const decoder = new TextDecoder('ascii');
    let sinceBatch = 0;
    let bytes = 0;
    const post = () => {
      const batch = parser.takeBatch();
      self.postMessage({ type: 'batch', batch, bytes, total, resolutionMm: parser.resolutionMm },
        batchTransferables(batch));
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
      if (sinceBatch >= BATCH_BYTES) post();
    }
    parser.push(decoder.decode());
    const end = parser.finish();
    post();
    self.postMessage({ type: 'done', truncated: end.truncated, empty: end.empty, message: end.message,
      resolutionMm: parser.resolutionMm, bytes });
  } catch (e) {
    self.postMessage({ type: 'error', message: e instanceof CdFormatError ? e.message : String(e.message || e) });
  }
};
