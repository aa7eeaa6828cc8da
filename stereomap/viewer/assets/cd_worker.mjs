// Parses a long map.cd off the page's thread, so that tens of MB never freeze the page: the
// page fetches the file and transfers its body here (a ReadableStream), which is parsed chunk by
// chunk (cd.mjs readCdStream), and complete records are posted back in batches (typed arrays,
// transferred without copying).
//
// Message from the page: {body: ReadableStream, total: bytes or 0, name}. Messages to the page:
// {type: 'batch', batch, bytes, total}, then {type: 'done', truncated, message, resolutionMm,
// bytes} or {type: 'error', message}.

import { CdFormatError, batchTransferables, readCdStream } from './cd.mjs';

// Post a batch at least this often (bytes of text parsed), so the page can show progress.
const BATCH_BYTES = 512 * 1024;

self.onmessage = async (event) => {
  const { body, total, name } = event.data;
  try {
    const end = await readCdStream(body, {
      name: name || 'map.cd',
      batchBytes: BATCH_BYTES,
      onBatch: (batch, bytes, resolutionMm) => {
        self.postMessage({ type: 'batch', batch, bytes, total, resolutionMm }, batchTransferables(batch));
      },
    });
    self.postMessage({ type: 'done', ...end });
  } catch (e) {
    self.postMessage({ type: 'error', message: e instanceof CdFormatError ? e.message : String(e.message || e) });
  }
};
