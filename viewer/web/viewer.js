// nfp view's page: orbits a camera around the luminaire and shows frames the
// C++ codec renders: in a Web Worker, the viewer's frame path compiled to
// WebAssembly (render_worker.js, viewer/wasm/), when the build has it and the
// files load there; else on the server (/api/frame). No evaluation of the
// tree is written in JavaScript. While
// the camera moves it asks for coarse levels of detail at fewer pixels (the
// paper's level-by-level display, section 3.7); when it stops, the full level
// at full size, which is what `nfp render` computes for the same arguments.
'use strict';

const kViewSide = 512;         // canvas pixels
const kStillAfterMs = 120;     // no input for this long: the camera is still
const kPollFilesMs = 2000;     // re-read the file list (the server re-reads changed files)
const kMaxInFlight = 2;        // frame requests at a time
// Render workers, each with its own copy of the files' decodes: two frames in
// flight render on two cores, as the server's two threads do.
const kWorkers = Math.max(1, Math.min(kMaxInFlight, navigator.hardwareConcurrency || 1));
const kLuminance = [0.2126, 0.7152, 0.0722];  // Rec. 709, as render::DisplayLuminance

const $ = (id) => document.getElementById(id);
const state = {
  files: [], loaded: [], maxLevel: 0, channels: 1, units: '',
  home: null, camera: null,    // camera: {at, distance, yaw, pitch, fov, basis: {t, b, n}}
  exposureStops: 0, baseExposure: null, exposureProvisional: false, mode: 'colour', colourMap: null,
  moving: false, lastInput: 0, inFlight: 0,
  version: 0, requested: null, sequence: 0, drawnSequence: 0,  // changes, requests and frames (pump)
  levelMs: {},                 // measured total frame time per level, for choosing while moving
  frame: null,                 // the last frame drawn: {level, width, height, channels, data, coverage, args}
  frames: 0, filesKey: '',
  frameBudgetMs: 33,           // a moving frame should fit 30 frames per second
  renderer: 'server',          // 'wasm' once the worker has the files
  workers: [], nextWorker: 0, workerId: 0, wasmLoadMs: null, wasmBytes: 0,
};
window.nfpViewer = state;      // for tests and the benchmark script

// A standalone page (nfp view --html; report.html embeds one) carries what the
// server would send: the file list, colour map, far field, the files' bytes,
// the worker and its module (viewer/standalone.cc). Frames come from the
// workers alone; what only the server computes says so.
const embedded = (() => {
  const e = document.getElementById('nfp-embedded');
  return e ? JSON.parse(e.textContent) : null;
})();
state.embedded = embedded !== null;
const kNeedsServer = 'needs nfp view\'s server (this page is a file): run nfp view with these files';

// ------------------------------------------------------------ vector helpers
const add = (a, b) => a.map((x, i) => x + b[i]);
const scale = (a, s) => a.map((x) => x * s);
const sub = (a, b) => a.map((x, i) => x - b[i]);
const norm = (a) => Math.hypot(a[0], a[1], a[2]);
const num = (x) => String(x);  // shortest text that reads back to the same double
const vec = (v) => v.map(num).join(',');

function showMessage(text) {
  $('messages').textContent = text;
}

async function getJson(url) {
  if (embedded) {
    const answer = { '/api/files': embedded.files, '/api/colormap': embedded.colormap,
                     '/api/farfield': embedded.farfield }[url];
    if (answer === undefined) throw new Error(kNeedsServer);
    return answer;
  }
  const res = await fetch(url);
  const body = await res.json();
  if (!res.ok) throw new Error(body.error || res.statusText);
  return body;
}

// A float image from the server (a slice, a receiver map): {width, height, channels, data, headers}.
async function getImage(url) {
  if (embedded) throw new Error(kNeedsServer);
  const res = await fetch(url);
  if (!res.ok) {
    const body = await res.json().catch(() => ({}));
    throw new Error(body.error || res.statusText);
  }
  const width = +res.headers.get('X-Nfp-Width');
  const height = +res.headers.get('X-Nfp-Height');
  const channels = +res.headers.get('X-Nfp-Channels');
  const bytes = await res.arrayBuffer();
  const count = width * height * channels;
  return { width, height, channels, headers: res.headers, data: new Float32Array(bytes, 0, count) };
}

// ------------------------------------------------------------------ camera
// A turntable about the patch's v axis B: yaw turns about B, pitch tilts
// towards B; yaw = pitch = 0 is `nfp render`'s default view, along N.
function cameraFrom(c) {
  const { t, b, n } = c.basis;
  const cy = Math.cos(c.yaw), sy = Math.sin(c.yaw), cp = Math.cos(c.pitch), sp = Math.sin(c.pitch);
  const dir = add(add(scale(t, cp * sy), scale(n, cp * cy)), scale(b, sp));
  return add(c.at, scale(dir, c.distance));
}

function cameraQuery(c, side) {
  const w = side || kViewSide;
  return `from=${vec(cameraFrom(c))}&at=${vec(c.at)}&up=${vec(c.basis.b)}&fov=${num(c.fov)}&size=${w}x${w}`;
}

function resetCamera() {
  const h = state.home;
  state.camera = { at: h.at.slice(), distance: norm(sub(h.from, h.at)), yaw: 0, pitch: 0, fov: h.fov, basis: h.basis };
  requestFrame();
}

// ---------------------------------------------------------------- display
function exposure() {
  return (state.baseExposure || 1) * Math.pow(2, state.exposureStops);
}

function srgb8(linear) {  // render.cc's Srgb8
  const v = Math.min(Math.max(linear, 0), 1);
  const e = v <= 0.0031308 ? 12.92 * v : 1.055 * Math.pow(v, 1 / 2.4) - 0.055;
  return Math.round(e * 255);
}

function luminance(data, i, channels) {
  return channels >= 3 ? kLuminance[0] * data[i] + kLuminance[1] * data[i + 1] + kLuminance[2] * data[i + 2] : data[i];
}

// Float image (slices, receiver maps) -> RGBA pixels: luminance in false
// colour (OpenCV's inferno, 0 to 1 / exposure).
function toPixels(image, exposureValue) {
  const { width, height, channels, data } = image;
  const out = new ImageData(width, height);
  const px = out.data;
  for (let p = 0; p < width * height; ++p) {
    const y = luminance(data, p * channels, channels) * exposureValue;
    const c = state.colourMap[Math.round(255 * Math.min(Math.max(y, 0), 1))];
    px[4 * p] = c[0]; px[4 * p + 1] = c[1]; px[4 * p + 2] = c[2]; px[4 * p + 3] = 255;
  }
  return out;
}

// A view frame's 8-bit codes (the server tone-maps it: render::ToneMap, or
// false colour) -> RGBA pixels; one byte a pixel is grey.
function codesToPixels(frame) {
  const { width, height, codes, bytesPerPixel } = frame;
  if (frame.rgba) return new ImageData(frame.rgba, width, height);  // a worker's frame comes expanded
  const out = new ImageData(width, height);
  const px = out.data;
  for (let p = 0; p < width * height; ++p) {
    if (bytesPerPixel === 1) {
      px[4 * p] = px[4 * p + 1] = px[4 * p + 2] = codes[p];
    } else {
      px[4 * p] = codes[3 * p]; px[4 * p + 1] = codes[3 * p + 1]; px[4 * p + 2] = codes[3 * p + 2];
    }
    px[4 * p + 3] = 255;
  }
  return out;
}

function drawScaled(canvas, image, exposureValue, smooth) {
  blit(canvas, toPixels(image, exposureValue), smooth);
}

function blit(canvas, pixels, smooth) {
  const ctx = canvas.getContext('2d');
  if (pixels.width === canvas.width && pixels.height === canvas.height) {
    ctx.putImageData(pixels, 0, 0);  // 1:1, exactly the tone-mapped values
    return;
  }
  const small = document.createElement('canvas');
  small.width = pixels.width;
  small.height = pixels.height;
  small.getContext('2d').putImageData(pixels, 0, 0);
  ctx.imageSmoothingEnabled = smooth;
  ctx.drawImage(small, 0, 0, canvas.width, canvas.height);
}

function drawScaleBar() {
  const bar = $('scale-bar');
  const ctx = bar.getContext('2d');
  for (let x = 0; x < bar.width; ++x) {
    const t = x / (bar.width - 1);
    let rgb;
    if (state.mode === 'false') rgb = state.colourMap[Math.round(255 * t)];
    else { const g = srgb8(t); rgb = [g, g, g]; }  // white's radiance is 1 / exposure
    ctx.fillStyle = `rgb(${rgb[0]},${rgb[1]},${rgb[2]})`;
    ctx.fillRect(x, 0, 1, bar.height);
  }
  $('scale-high').textContent = `${(1 / exposure()).toPrecision(4)} ${state.units}`;
  $('exposure-text').textContent = `${state.exposureStops >= 0 ? '+' : ''}${state.exposureStops} stops`;
}

function redraw() {
  if (!state.frame) return;
  blit($('view'), codesToPixels(state.frame), true);
  drawScaleBar();
  if (state.angular) drawScaled($('angular'), state.angular, state.angular.exposure, false);
  if (state.spatial) drawScaled($('spatial'), state.spatial, state.spatial.exposure, false);
}

// A view frame as codes: {width, height, channels, codes, bytesPerPixel,
// level, renderMs, args (nfp render's camera arguments), autoExposure}.
async function getFrame(url) {
  const res = await fetch(url);
  if (!res.ok) {
    const body = await res.json().catch(() => ({}));
    throw new Error(body.error || res.statusText);
  }
  const h = res.headers;
  const frame = { width: +h.get('X-Nfp-Width'), height: +h.get('X-Nfp-Height'), channels: +h.get('X-Nfp-Channels'),
                  bytesPerPixel: +h.get('X-Nfp-Bytes-Per-Pixel'), level: +h.get('X-Nfp-Level'),
                  renderMs: +h.get('X-Nfp-Render-Ms'), args: h.get('X-Nfp-Render-Args'),
                  autoExposure: +h.get('X-Nfp-Auto-Exposure') };
  frame.codes = new Uint8Array(await res.arrayBuffer());
  return frame;
}

// ------------------------------------------------- the in-page renderer
// One call to the worker: resolves with its reply, rejects with its error.
function workerCall(worker, message, transfer = []) {
  const id = ++state.workerId;
  return new Promise((resolve, reject) => {
    worker.calls.set(id, { resolve, reject, sentAt: performance.timeOrigin + performance.now() });
    worker.postMessage({ ...message, id }, transfer);
  });
}

// Ends a worker's pending calls with `why` (so no frame waits for ever).
function failCalls(worker, why, superseded = false) {
  for (const call of worker.calls.values()) call.reject(Object.assign(new Error(why), { superseded }));
  worker.calls.clear();
}

// The standalone page's worker: the module's script, its bytes and render_worker.js, from a blob.
let embeddedWorkerUrl = null;
function workerUrl() {
  if (!embedded) return '/render_worker.js';
  if (!embeddedWorkerUrl) {
    embeddedWorkerUrl = URL.createObjectURL(new Blob([`self.nfpWasmBase64 = '${embedded.module}';\n`, embedded.worker],
                                                     { type: 'text/javascript' }));
  }
  return embeddedWorkerUrl;
}

function fromBase64(text) {
  return Uint8Array.from(atob(text), (c) => c.charCodeAt(0)).buffer;
}

function startWorker() {
  const worker = new Worker(workerUrl());
  worker.calls = new Map();
  worker.onmessage = (event) => {
    const call = worker.calls.get(event.data.id);
    if (!call) return;
    worker.calls.delete(event.data.id);
    // The two messages' times (absolute clocks, the worker's and the page's), for the benchmark.
    const latency = { toWorkerMs: event.data.startedAt - call.sentAt,
                      fromWorkerMs: performance.timeOrigin + performance.now() - event.data.doneAt };
    if (event.data.ok) call.resolve({ ...event.data, latency }); else call.reject(new Error(event.data.error));
  };
  worker.onerror = (event) => {
    event.preventDefault();
    failCalls(worker, `renderer: ${event.message}`);
  };
  return worker;
}

function stopWasm() {
  for (const worker of state.workers) {
    worker.terminate();
    failCalls(worker, 'the files changed', true);
  }
  state.workers = [];
  state.renderer = 'server';
}

// Loads .wlf images (uncompressed sections, as /api/wlf sends them) into a
// worker: {maxLevel, loadMs}, or an error naming the file.
async function loadIntoWorker(worker, files) {
  return workerCall(worker, { type: 'load', colourMap: state.colourMap, files }, files.map((f) => f.bytes));
}
state.loadIntoNewWorker = async (files) => {  // for the tests: a worker of its own
  const worker = startWorker();
  try { return await loadIntoWorker(worker, files); } finally { worker.terminate(); }
};

// The files read into the worker, then frames from it; the server's frames
// until then, and for good if it fails (its message is shown).
async function startWasm(key) {
  stopWasm();
  const workers = [];
  try {
    const files = [];
    for (const f of state.loaded) {
      if (embedded) { files.push({ name: f.path, bytes: fromBase64(embedded.wlf[f.index]) }); continue; }
      const res = await fetch(`/api/wlf?file=${f.index}`);
      if (!res.ok) throw new Error((await res.json().catch(() => ({}))).error || res.statusText);
      files.push({ name: f.path, bytes: await res.arrayBuffer() });
    }
    state.wasmBytes = files.reduce((a, f) => a + f.bytes.byteLength, 0);
    for (let i = 0; i < kWorkers; ++i) workers.push(startWorker());
    // Each worker its own copy (transferred: the bytes go to one worker only).
    const loads = await Promise.all(workers.map((w) => loadIntoWorker(w, files.map((f) => ({ ...f, bytes: f.bytes.slice(0) })))));
    if (key !== state.filesKey) { workers.forEach((w) => w.terminate()); return; }  // the files changed meanwhile
    state.workers = workers;
    state.wasmLoadMs = Math.max(...loads.map((l) => l.loadMs));
    state.renderer = 'wasm';
    state.levelMs = {};
    changed();
  } catch (e) {
    workers.forEach((w) => w.terminate());
    showMessage(`in-page renderer: ${e.message}; frames come from the server`);
  }
}

// A frame from the worker, as getFrame returns one from the server.
async function getWasmFrame(camera, side, level, auto) {
  const from = cameraFrom(camera);
  const worker = state.workers[state.nextWorker++ % state.workers.length];
  const r = await workerCall(worker, { type: 'render', level, from, at: camera.at, up: camera.basis.b, fov: camera.fov,
                                             width: side, height: side, codes: state.mode === 'false' ? 'false' : 'srgb',
                                             exposure: auto ? 0 : exposure() });
  const frame = { width: r.width, height: r.height, channels: r.channels, bytesPerPixel: r.bytesPerPixel,
           level, renderMs: r.renderMs, workerMs: r.workerMs, split: r.split, latency: r.latency, autoExposure: r.exposure, rgba: r.rgba,
           args: `--from ${vec(from)} --at ${vec(camera.at)} --up ${vec(camera.basis.b)} --fov-deg ${num(camera.fov)} --size ${side}x${side}` };
  // The codes as the server sends them (1 or 3 bytes a pixel), read back from
  // the RGBA once, when asked for (the tests compare them).
  let codes = null;
  Object.defineProperty(frame, 'codes', { get: () => {
    if (codes) return codes;
    const n = r.width * r.height;
    codes = new Uint8Array(n * r.bytesPerPixel);
    for (let p = 0; p < n; ++p) for (let k = 0; k < r.bytesPerPixel; ++k) codes[p * r.bytesPerPixel + k] = r.rgba[4 * p + k];
    return codes;
  } });
  return frame;
}

// A frame from the page's renderer: the worker's, else the server's.
function frameFor(camera, side, level, auto, renderer = state.renderer) {
  if (renderer === 'wasm') return getWasmFrame(camera, side, level, auto);
  return getFrame(`/api/frame?${cameraQuery(camera, side)}&level=${level}${codesQuery(auto)}`);
}
state.frameFor = frameFor;  // for the tests: both renderers on one camera

// The frame query's tone mapping: the display mode and the exposure, or the
// frame's automatic one while the page has none yet.
function codesQuery(auto) {
  return `&codes=${state.mode === 'false' ? 'false' : 'srgb'}&exposure=${auto ? 'auto' : num(exposure())}`;
}

// ----------------------------------------------------------------- frames
// Level n at 512 / 2^(maxLevel - n) pixels a side: a coarser tree has less
// detail to show, and the cost is per ray.
function sideForLevel(level) {
  return Math.max(32, kViewSide >> Math.max(0, state.maxLevel - level));
}

function levelWhileMoving() {
  // The finest level whose last frame fit the budget (the full one, if it
  // does), or one not tried yet; else the mean alone.
  for (let level = state.maxLevel; level > 0; --level) {
    const ms = state.levelMs[level];
    if (ms === undefined || ms <= state.frameBudgetMs) return level;
  }
  return 0;
}

// A change of camera or display: a new frame is due.
function changed() {
  state.version += 1;
  pump();
}

function requestFrame() {
  state.lastInput = performance.now();
  changed();
}

// Asks for frames: at the moving level while the input changes, the full
// level once it has been quiet. Up to kMaxInFlight requests at a time: the
// next one goes out while the last is on its way back (on a loaded machine
// the round trip, not the render, is most of a frame: docs/viewer.md), and
// a frame older than the one on screen is dropped.
function pump() {
  if (!state.camera || state.loaded.length === 0) return;
  if (embedded && state.renderer !== 'wasm') return;  // no server: the workers' frames only
  const quietMs = performance.now() - state.lastInput;
  const still = quietMs >= kStillAfterMs;
  const last = state.requested;  // {version, level} of the newest request
  const changeDue = !last || last.version !== state.version;
  const refineDue = still && !(last && last.version === state.version && last.level === state.maxLevel);
  if (!changeDue && !refineDue) {
    // A timer may fire a little early: look again when the input has been quiet long enough.
    if (!still) setTimeout(pump, kStillAfterMs - quietMs + 1);
    else if (state.inFlight === 0) document.body.dataset.state = 'idle';
    return;
  }
  if (state.inFlight >= kMaxInFlight) return;  // an arrival pumps again
  const level = still ? state.maxLevel : levelWhileMoving();
  state.requested = { version: state.version, level };
  fetchFrame(level, ++state.sequence);
  pump();  // a second request, if one is due
}

async function fetchFrame(level, sequence) {
  const side = sideForLevel(level);
  state.inFlight += 1;
  document.body.dataset.state = 'rendering';
  const start = performance.now();
  try {
    const needExposure = state.baseExposure === null || state.exposureProvisional;
    const used = exposure();
    const renderer = state.renderer;
    const frame = await frameFor({ ...state.camera }, side, level, needExposure, renderer);
    if (sequence < state.drawnSequence) return;  // a newer frame is on screen
    state.drawnSequence = sequence;
    frame.renderer = renderer;
    frame.exposure = used;
    // The automatic exposure of the first full frame (a coarse frame's until then).
    if (needExposure) {
      state.baseExposure = frame.autoExposure || 1;
      state.exposureProvisional = frame.level < state.maxLevel;
      frame.exposure = state.baseExposure;
      if (exposure() !== frame.exposure) state.version += 1;  // drawn at the automatic exposure alone
    }
    state.frame = frame;
    redraw();
    const totalMs = performance.now() - start;
    state.levelMs[level] = totalMs;
    state.frames += 1;
    $('level').textContent = `level ${frame.level} of ${state.maxLevel} (${frame.width}x${frame.height} px)`;
    $('timing').textContent = `render ${frame.renderMs.toFixed(1)} ms, frame ${totalMs.toFixed(1)} ms ` +
      (renderer === 'wasm' ? '(in the page: WebAssembly)' : '(on the server)');
    $('render-args').textContent = frame.level === state.maxLevel && frame.width === kViewSide
      ? `nfp render ${state.files.filter((f) => f.ok).map((f) => f.path).join(' ')} -o view.png ${frame.args} --exposure ${num(frame.exposure)}`
      : '';
    showMessage('');
  } catch (e) {
    if (!e.superseded) showMessage(`frame: ${e.message}`);  // a superseded frame: the file list says why
  } finally {
    state.inFlight -= 1;
    setTimeout(pump, 0);  // the next frame: the camera's latest, or the full level once quiet
  }
}

// Frames one after another along an orbit, as while dragging but at a fixed
// level, through the same fetch and draw: for scripts/viewer_bench.sh.
// Returns per frame {totalMs, fetchMs (request to bytes), drawMs (tone
// mapping and canvas), renderMs (the renderer's), args}. renderer: 'server'
// or 'wasm' (the worker, once loaded).
state.benchmark = async (level, frames, yawStep, ahead = 0, renderer = 'server') => {
  const side = sideForLevel(level);
  const request = (i) => {
    const camera = { ...state.camera, yaw: state.camera.yaw + i * yawStep };
    return frameFor(camera, side, level, false, renderer);
  };
  // `ahead` requests go out before the frame in hand is drawn (0: one at a time).
  const pending = [];
  for (let i = 0; i <= ahead && i < frames; ++i) pending.push(request(i));
  const out = [];
  let start = performance.now();
  for (let i = 0; i < frames; ++i) {
    const frame = await pending.shift();
    if (i + ahead + 1 < frames) pending.push(request(i + ahead + 1));
    const fetched = performance.now();
    blit($('view'), codesToPixels(frame), true);
    const drawn = performance.now();
    await new Promise((resolve) => requestAnimationFrame(resolve));  // until it is on screen
    const end = performance.now();
    out.push({ totalMs: end - start, fetchMs: fetched - start, drawMs: drawn - fetched,
               renderMs: frame.renderMs, workerMs: frame.workerMs, split: frame.split, latency: frame.latency, args: frame.args, side });
    start = end;
  }
  return out;
};

// ------------------------------------------------------------------ slices
async function showAngular(pick) {
  const image = await getImage(`/api/angular?file=${pick.file}&u=${num(pick.u)}&v=${num(pick.v)}`);
  image.exposure = 1 / Math.max(1e-30, maxLuminance(image));
  image.file = pick.file;
  state.angular = image;
  const name = state.files[pick.file].patch.name;
  $('angular-caption').textContent =
    `angular image at u ${pick.u.toFixed(3)}, v ${pick.v.toFixed(3)} of ${name}: kappa right, lambda down, ` +
    `0 to ${(1 / image.exposure).toPrecision(4)} ${state.units}`;
  redraw();
}

async function showSpatial(file, kappa, lambda) {
  const image = await getImage(`/api/spatial?file=${file}&kappa=${num(kappa)}&lambda=${num(lambda)}`);
  image.exposure = 1 / Math.max(1e-30, maxLuminance(image));
  state.spatial = image;
  $('spatial-caption').textContent =
    `spatial image along kappa ${kappa.toFixed(3)}, lambda ${lambda.toFixed(3)}: u right, v down, ` +
    `0 to ${(1 / image.exposure).toPrecision(4)} ${state.units}`;
  redraw();
}

function maxLuminance(image) {
  let top = 0;
  for (let p = 0; p < image.width * image.height; ++p) top = Math.max(top, luminance(image.data, p * image.channels, image.channels));
  return top;
}

async function pickAt(x, y) {
  try {
    const pick = await getJson(`/api/pick?${cameraQuery(state.camera)}&x=${num(x)}&y=${num(y)}`);
    if (!pick.hit) { $('angular-caption').textContent = 'angular image: that pixel shows no patch'; return; }
    await showAngular(pick);
  } catch (e) {
    showMessage(`pick: ${e.message}`);
  }
}

// ------------------------------------------------- far field and receivers
// The server computes both with the photometry library (`nfp export`'s far
// field table, `nfp illuminance`'s near-field map); the page draws them.
const kPolarPlanes = [['0', '180', '#f90', []], ['90', '270', '#6cf', [5, 4]]];  // right, left, colour, dash
const kReceiverSide = 64;      // receivers a side of the map
const kReceiverSliders = ['receiver-distance', 'receiver-side', 'receiver-u', 'receiver-v'];

async function loadFarField() {
  try {
    const f = await getJson('/api/farfield');
    if (!f.available) throw new Error(f.error);
    state.farField = f;
    drawPolar();
  } catch (e) {
    // No far field (e.g. files not in cd/m^2): no receiver map either.
    state.farField = null;
    $('polar-caption').textContent = `far-field polar curves: ${e.message}`;
    $('illuminance-caption').textContent = `illuminance: ${e.message}`;
    $('polar').getContext('2d').clearRect(0, 0, $('polar').width, $('polar').height);
  }
}

// Photometric polar diagram: the luminaire at the centre, nadir (gamma 0)
// down, the radius proportional to the intensity, the peak on the outer circle.
function drawPolar() {
  const f = state.farField, canvas = $('polar'), ctx = canvas.getContext('2d');
  const cx = canvas.width / 2, cy = canvas.height / 2, radius = canvas.width / 2 - 8;
  ctx.clearRect(0, 0, canvas.width, canvas.height);
  ctx.strokeStyle = '#444';
  ctx.lineWidth = 1;
  ctx.setLineDash([]);
  for (const r of [0.25, 0.5, 0.75, 1]) { ctx.beginPath(); ctx.arc(cx, cy, r * radius, 0, 2 * Math.PI); ctx.stroke(); }
  for (let a = 0; a < 180; a += 30) {
    const t = (a * Math.PI) / 180;
    ctx.beginPath();
    ctx.moveTo(cx - radius * Math.sin(t), cy - radius * Math.cos(t));
    ctx.lineTo(cx + radius * Math.sin(t), cy + radius * Math.cos(t));
    ctx.stroke();
  }
  const top = f.max_candela > 0 ? f.max_candela : 1;
  ctx.lineWidth = 2;
  for (const [right, left, colour, dash] of kPolarPlanes) {
    ctx.strokeStyle = colour;
    ctx.setLineDash(dash);
    ctx.beginPath();
    // Right half from nadir to zenith, then the left half back to nadir.
    const points = [];
    f.gamma_deg.forEach((g, i) => points.push([g, f.planes[right][i], 1]));
    [...f.gamma_deg].reverse().forEach((g, i) => points.push([g, f.planes[left][f.gamma_deg.length - 1 - i], -1]));
    points.forEach(([g, cd, side], i) => {
      const t = (g * Math.PI) / 180, r = (radius * cd) / top;
      const x = cx + side * r * Math.sin(t), y = cy + r * Math.cos(t);
      if (i === 0) ctx.moveTo(x, y); else ctx.lineTo(x, y);
    });
    ctx.stroke();
  }
  ctx.setLineDash([]);
  $('polar-caption').textContent =
    `far-field intensity (nfp export's table): C0-C180 solid, C90-C270 dashed, nadir down; ` +
    `outer circle ${top.toPrecision(4)} cd (the peak), flux ${f.table_flux_lm.toPrecision(5)} lm`;
}

// The receiver plane, from the sliders: a square facing the patches at
// `distance` in front of their centre along their mean normal N, its sides
// along u (the first patch's T, made normal to N) and v = u x N, so that the
// receivers face back along -N, towards the luminaire. (For a downlight
// with T along C0, u and v are the C0 and C90 directions.)
function receiverPlane() {
  const r = state.receiver;
  if (!state.farField || !r) return null;
  const d = +$('receiver-distance').value, side = +$('receiver-side').value;
  const a = +$('receiver-u').value - side / 2, b = +$('receiver-v').value - side / 2;
  const origin = add(add(add(state.centre, scale(r.n, d)), scale(r.u, a)), scale(r.v, b));
  return { origin, u: r.u, v: r.v, side };
}

async function loadIlluminance() {
  const plane = receiverPlane();
  for (const id of kReceiverSliders) $(`${id}-text`).textContent = `${(+$(id).value).toFixed(2)} m`;
  if (!plane) return;
  if (state.illuminanceInFlight) { state.illuminanceDirty = true; return; }
  state.illuminanceInFlight = true;
  state.illuminanceDirty = false;
  try {
    const q = `origin=${vec(plane.origin)}&u=${vec(plane.u)}&v=${vec(plane.v)}&size=${num(plane.side)}x${num(plane.side)}` +
      `&resolution=${kReceiverSide}x${kReceiverSide}`;
    const map = await getImage(`/api/illuminance?${q}`);
    map.maxLx = +map.headers.get('X-Nfp-Max-Lx');
    map.meanLx = +map.headers.get('X-Nfp-Mean-Lx');
    map.args = map.headers.get('X-Nfp-Illuminance-Args');
    map.ms = +map.headers.get('X-Nfp-Render-Ms');
    state.illuminance = map;
    drawIlluminance();
  } catch (e) {
    state.illuminance = null;
    $('illuminance-caption').textContent = `illuminance: ${e.message}`;
    $('illuminance-args').textContent = '';
  } finally {
    state.illuminanceInFlight = false;
  }
  if (state.illuminanceDirty) loadIlluminance();
}

// False colour from 0 to the map's peak; receiver row j = ny - 1 at the top,
// as `nfp illuminance -o map.exr` writes it.
function drawIlluminance() {
  const m = state.illuminance;
  const flipped = { width: m.width, height: m.height, channels: 1, data: new Float32Array(m.width * m.height) };
  for (let j = 0; j < m.height; ++j)
    flipped.data.set(m.data.subarray(j * m.width, (j + 1) * m.width), (m.height - 1 - j) * m.width);
  drawScaled($('illuminance'), flipped, m.maxLx > 0 ? 1 / m.maxLx : 1, false);
  $('illuminance-caption').textContent =
    `near-field illuminance (nfp illuminance): mean ${m.meanLx.toPrecision(4)} lx, peak ${m.maxLx.toPrecision(4)} lx ` +
    `(white end of the colours), ${m.width}x${m.height} receivers, ${m.ms.toFixed(0)} ms; u right, v up`;
  $('illuminance-args').textContent =
    `nfp illuminance ${state.files.filter((f) => f.ok).map((f) => f.path).join(' ')} ${m.args} -o map.csv`;
}

// Slider ranges in units of the luminaire's size, so any luminaire starts
// with a sensible plane: three sizes below, six wide.
function setupReceiver() {
  const points = [];
  for (const f of state.loaded) {
    const p = f.patch;
    for (const [a, b] of [[0, 0], [1, 0], [0, 1], [1, 1]])
      points.push(add(p.origin, add(scale(p.tangent, a * p.width_m), scale(p.bitangent, b * p.height_m))));
  }
  state.centre = scale(points.reduce((s, x) => add(s, x), [0, 0, 0]), 1 / points.length);
  const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
  const unit = (a) => scale(a, 1 / norm(a));
  const summed = state.loaded.reduce((s, f) => add(s, f.patch.normal), [0, 0, 0]);
  const n = norm(summed) > 1e-6 ? unit(summed) : state.loaded[0].patch.normal;  // opposed patches: the first's
  let t = state.loaded[0].patch.tangent;
  t = sub(t, scale(n, t[0] * n[0] + t[1] * n[1] + t[2] * n[2]));
  if (norm(t) < 1e-6) t = state.loaded[0].patch.bitangent;
  const u = unit(t);
  state.receiver = { n, u, v: cross(u, n) };
  let size = 0;
  for (const x of points) for (const y of points) size = Math.max(size, norm(sub(x, y)));
  const set = (id, min, max, value) => {
    const e = $(id);
    e.min = num(min); e.max = num(max); e.step = num(size / 100); e.value = num(value);
  };
  set('receiver-distance', 0.25 * size, 20 * size, 3 * size);
  set('receiver-side', 0.5 * size, 40 * size, 6 * size);
  set('receiver-u', -10 * size, 10 * size, 0);
  set('receiver-v', -10 * size, 10 * size, 0);
}

// ------------------------------------------------------------------- input
function canvasPoint(canvas, event) {
  const r = canvas.getBoundingClientRect();
  // Pixel centres are integers (OpenCV's convention, as the server's).
  return [(event.clientX - r.left) * canvas.width / r.width - 0.5, (event.clientY - r.top) * canvas.height / r.height - 0.5];
}

function setupInput() {
  const view = $('view');
  const pointers = new Map();
  let dragged = 0, pinch = null;
  view.addEventListener('contextmenu', (e) => e.preventDefault());
  view.addEventListener('pointerdown', (e) => {
    view.setPointerCapture(e.pointerId);
    pointers.set(e.pointerId, { x: e.clientX, y: e.clientY, button: e.button, shift: e.shiftKey });
    dragged = 0;
    if (pointers.size === 2) {
      const [a, b] = [...pointers.values()];
      pinch = { d: Math.hypot(a.x - b.x, a.y - b.y), distance: state.camera.distance };
    }
  });
  view.addEventListener('pointermove', (e) => {
    const p = pointers.get(e.pointerId);
    if (!p || !state.camera) return;
    const dx = e.clientX - p.x, dy = e.clientY - p.y;
    p.x = e.clientX; p.y = e.clientY;
    dragged += Math.abs(dx) + Math.abs(dy);
    const c = state.camera;
    if (pointers.size === 2 && pinch) {
      const [a, b] = [...pointers.values()];
      c.distance = pinch.distance * pinch.d / Math.max(1, Math.hypot(a.x - b.x, a.y - b.y));
    } else if (p.button === 2 || p.shift) {
      // Pan in the image plane, by the view's scale at the target.
      const perPixel = 2 * c.distance * Math.tan((c.fov * Math.PI) / 360) / kViewSide;
      const from = cameraFrom(c);
      const forward = scale(sub(c.at, from), 1 / norm(sub(c.at, from)));
      const b = c.basis.b;
      const right = [forward[1] * b[2] - forward[2] * b[1], forward[2] * b[0] - forward[0] * b[2], forward[0] * b[1] - forward[1] * b[0]];
      const r = scale(right, 1 / norm(right));
      const down = [forward[1] * r[2] - forward[2] * r[1], forward[2] * r[0] - forward[0] * r[2], forward[0] * r[1] - forward[1] * r[0]];
      c.at = add(c.at, add(scale(r, -dx * perPixel), scale(down, -dy * perPixel)));
    } else {
      c.yaw -= dx * 0.01;
      c.pitch = Math.max(-1.45, Math.min(1.45, c.pitch + dy * 0.01));
    }
    requestFrame();
  });
  const release = (e) => {
    const p = pointers.get(e.pointerId);
    pointers.delete(e.pointerId);
    if (pointers.size < 2) pinch = null;
    if (p && e.type === 'pointerup' && dragged < 3 && p.button === 0 && !p.shift) {
      const [x, y] = canvasPoint(view, e);
      pickAt(x, y);
    }
  };
  view.addEventListener('pointerup', release);
  view.addEventListener('pointercancel', release);
  view.addEventListener('wheel', (e) => {
    e.preventDefault();
    state.camera.distance *= Math.exp(e.deltaY * 0.001);
    requestFrame();
  }, { passive: false });
  $('angular').addEventListener('click', (e) => {
    if (!state.angular) return;
    const [x, y] = canvasPoint($('angular'), e);
    const kappa = Math.min(1, Math.max(0, (x + 0.5) / $('angular').width));
    const lambda = Math.min(1, Math.max(0, (y + 0.5) / $('angular').height));
    showSpatial(state.angular.file, kappa, lambda).catch((err) => showMessage(`spatial image: ${err.message}`));
  });
  // The server tone-maps: a new exposure or display is a new frame (the camera is still: the full level).
  const retone = () => { drawScaleBar(); changed(); };
  $('exposure').addEventListener('input', (e) => { state.exposureStops = +e.target.value; retone(); });
  $('mode').addEventListener('change', (e) => { state.mode = e.target.value; retone(); });
  $('reset').addEventListener('click', resetCamera);
  for (const id of kReceiverSliders) $(id).addEventListener('input', loadIlluminance);
}


// ------------------------------------------------------------------- files
async function loadFiles() {
  let list;
  try {
    list = await getJson('/api/files');
  } catch (e) {
    showMessage(`file list: ${e.message}`);
    return;
  }
  const key = JSON.stringify(list.files.map((f) => [f.ok, f.error, f.bytes, f.kept_coefficients]));
  if (key === state.filesKey) return;
  state.filesKey = key;
  stopWasm();
  state.files = list.files;
  state.loaded = list.files.filter((f) => f.ok);
  const ul = $('files');
  ul.textContent = '';
  for (const f of list.files) {
    const li = document.createElement('li');
    li.className = f.ok ? 'ok' : 'bad';
    li.textContent = f.ok ? `${f.path}: patch ${f.patch.name}, ${f.shape.join('x')}, ${f.levels} levels` : `${f.path}: not shown`;
    ul.appendChild(li);
  }
  const errors = list.files.filter((f) => !f.ok).map((f) => f.error);
  if (state.loaded.length === 0) {
    errors.push('no file could be read: nothing to show (fix the file; this page reads it again by itself)');
    document.body.dataset.state = 'error';
  }
  showMessage(errors.join('\n'));
  if (state.loaded.length === 0) return;
  state.maxLevel = Math.max(...state.loaded.map((f) => f.levels));
  state.channels = state.loaded[0].channels;
  state.units = state.loaded[0].units;
  state.levelMs = {};
  state.frame = null;
  if (list.wasm) startWasm(key);  // frames from the server until the worker has the files
  const p = state.loaded[0].patch;
  state.home = { from: list.camera.from, at: list.camera.at, fov: list.camera.fov_deg,
                 basis: { t: p.tangent, b: list.camera.up, n: p.normal } };
  if (state.channels < 3) $('mode').options[0].textContent = 'radiance (grey, sRGB)';
  resetCamera();
  setupReceiver();
  await loadFarField();
  await loadIlluminance();
}

async function main() {
  setupInput();
  try {
    state.colourMap = await getJson('/api/colormap');
  } catch (e) {
    showMessage(`colour map: ${e.message}`);
  }
  if (embedded) {
    $('angular-caption').textContent = `angular image: ${kNeedsServer}`;
    $('spatial-caption').textContent = `spatial image: ${kNeedsServer}`;
  }
  await loadFiles();
  if (!embedded) setInterval(loadFiles, kPollFilesMs);  // a standalone page's files never change
}

main();
