// nfp view's in-page renderer: a Web Worker running the viewer's frame path
// compiled to WebAssembly (viewer/wasm/module.cc: the server's own
// PrepareField, RenderFrame, render::AutoExposure and CodeBytes), so a frame
// needs no round trip to the server. Messages in:
//   {type: 'load', id, colourMap: [[r,g,b] x 256], files: [{name, bytes: ArrayBuffer}]}
//   {type: 'render', id, level, from, at, up, fov, width, height, codes: 'srgb'|'false', exposure (0: auto)}
// and out: {id, ok, error} or {id, ok, maxLevel, loadMs} or {id, ok, bytesPerPixel (of the codes), rgba (the canvas's pixels),
//   width, height, channels, exposure, renderMs, workerMs, split: {evalMs, codesMs, copyMs}, startedAt, doneAt}.
'use strict';
// A standalone page's worker (nfp view --html, report.html) comes with the
// module's script before this one and its bytes in self.nfpWasmBase64.
if (typeof NfpWasm === 'undefined') importScripts('/nfp_wasm.js');

const ready = NfpWasm(self.nfpWasmBase64
  ? { wasmBinary: Uint8Array.from(atob(self.nfpWasmBase64), (c) => c.charCodeAt(0)) } : {});

function copyIn(m, bytes) {
  const ptr = m._malloc(Math.max(1, bytes.byteLength));
  m.HEAPU8.set(new Uint8Array(bytes), ptr);
  return ptr;
}

function cString(m, text) {
  const utf8 = new TextEncoder().encode(text);
  const ptr = m._malloc(utf8.length + 1);
  m.HEAPU8.set(utf8, ptr);
  m.HEAPU8[ptr + utf8.length] = 0;
  return ptr;
}

function load(m, msg) {
  const start = performance.now();
  const table = new Uint8Array(768);
  msg.colourMap.forEach((c, i) => table.set(c, 3 * i));
  const t = copyIn(m, table);
  m._nfp_wasm_set_colour_map(t);
  m._free(t);
  m._nfp_wasm_clear();
  for (const f of msg.files) {
    const bytes = copyIn(m, f.bytes), name = cString(m, f.name);
    const rc = m._nfp_wasm_add_file(bytes, f.bytes.byteLength, name);
    m._free(bytes);
    m._free(name);
    if (rc !== 0) {
      m._nfp_wasm_clear();
      return { ok: false, error: m.UTF8ToString(m._nfp_wasm_error()) };
    }
  }
  return { ok: true, maxLevel: m._nfp_wasm_max_level(), loadMs: performance.now() - start };
}

function render(m, r) {
  const start = performance.now();
  const rc = m._nfp_wasm_render(r.level, ...r.from, ...r.at, ...r.up, r.fov, r.width, r.height,
                                r.codes === 'false' ? 1 : 0, r.exposure);
  if (rc !== 0) return { ok: false, error: m.UTF8ToString(m._nfp_wasm_error()) };
  // The canvas's RGBA, expanded by the module: the two workers make their
  // frames' pixels in parallel and the page only puts them on the canvas. A
  // copy (the module's memory may grow), the frame's only one: the codes are
  // in it (R, G, B), and the page reads them from there.
  const pixels = m._nfp_wasm_result_width() * m._nfp_wasm_result_height(), rgbaPtr = m._nfp_wasm_result_rgba();
  const rgba = new Uint8ClampedArray(m.HEAPU8.slice(rgbaPtr, rgbaPtr + 4 * pixels).buffer);
  const bytesPerPixel = m._nfp_wasm_result_size() / pixels;
  const renderMs = performance.now() - start;
  // Where the time went, for the benchmark: the evaluation, the exposure,
  // codes and RGBA, and the copies out of the module's memory.
  const evalMs = m._nfp_wasm_result_eval_ms(), codesMs = m._nfp_wasm_result_codes_ms();
  const split = { evalMs, codesMs, copyMs: renderMs - evalMs - codesMs };
  return { ok: true, bytesPerPixel, rgba, width: m._nfp_wasm_result_width(), height: m._nfp_wasm_result_height(),
           channels: m._nfp_wasm_result_channels(), exposure: m._nfp_wasm_result_exposure(), renderMs, split,
           workerMs: performance.now() - start };
}

self.onmessage = async (event) => {
  const msg = event.data;
  const startedAt = performance.timeOrigin + performance.now();  // on the page's clock too: the message's latency
  let reply;
  try {
    const m = await ready;
    reply = msg.type === 'load' ? load(m, msg) : render(m, msg);
  } catch (e) {
    reply = { ok: false, error: `renderer: ${e && e.message ? e.message : e}` };
  }
  reply.id = msg.id;
  reply.startedAt = startedAt;
  reply.doneAt = performance.timeOrigin + performance.now();
  self.postMessage(reply, reply.rgba ? [reply.rgba.buffer] : []);
};
