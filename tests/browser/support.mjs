// Shared by the browser tests and the benchmark: test files, the nfp view
// server, Debian's chromium through playwright-core, and a PNG reader.
import { spawn, spawnSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import zlib from 'node:zlib';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';

const here = path.dirname(fileURLToPath(import.meta.url));
export const nfpBinary = process.env.NFP_BINARY || path.join(here, '..', '..', 'build', 'cli', 'nfp');
export const chromiumPath = process.env.NFP_CHROMIUM || '/usr/bin/chromium';

export function tempDir(name) {
  return fs.mkdtempSync(path.join(os.tmpdir(), `nfp_browser_${name}_`));
}

// A .npy light field (Nl, Nk, Nv, Nu, 3) of float32: spatial stripes and a
// forward-peaked angular lobe, colour varying across the patch, zero outside
// the direction disk. Analytic, so the test needs no capture.
// n^2 positions by nk^2 directions (default n^4); one channel: the green one.
export function writeFieldNpy(file, n = 16, nk = n, channels = 3) {
  const data = new Float32Array(n * n * nk * nk * channels);
  let i = 0;
  for (let l = 0; l < nk; ++l) for (let k = 0; k < nk; ++k) for (let v = 0; v < n; ++v) for (let u = 0; u < n; ++u) {
    const mx = 2 * (k + 0.5) / nk - 1, my = 2 * (l + 0.5) / nk - 1;
    const r2 = mx * mx + my * my;
    const lobe = r2 < 1 ? Math.pow(1 - r2, 2) * (1 + 0.5 * mx) : 0;
    const stripes = 0.6 + 0.4 * Math.cos(2 * Math.PI * 3 * (v + 0.5) / n);
    const x = (u + 0.5) / n;
    const radiance = 1000 * lobe * stripes;
    if (channels === 1) { data[i++] = radiance; continue; }
    data[i++] = radiance * (0.5 + x);
    data[i++] = radiance;
    data[i++] = radiance * (1.5 - x);
  }
  let header = `{'descr': '<f4', 'fortran_order': False, 'shape': (${nk}, ${nk}, ${n}, ${n}, ${channels}), }`;
  while ((10 + header.length + 1) % 64 !== 0) header += ' ';
  header += '\n';
  const prefix = Buffer.alloc(10);
  prefix.write('\x93NUMPY', 0, 'latin1');
  prefix[6] = 1; prefix[7] = 0;
  prefix.writeUInt16LE(header.length, 8);
  fs.writeFileSync(file, Buffer.concat([prefix, Buffer.from(header, 'latin1'), Buffer.from(data.buffer)]));
}

export function nfp(args, timeoutMs = 120000) {
  const r = spawnSync(nfpBinary, args, { encoding: 'utf8', timeout: timeoutMs, killSignal: 'SIGINT' });
  return { status: r.status, output: `${r.stdout}${r.stderr}` };
}

// A .wlf of the analytic field on a 0.6 m x 0.3 m patch, kept to a budget
// so the tree has levels of every depth.
export function makeWlf(dir, name = 'field.wlf') {
  const npy = path.join(dir, 'field.npy');
  writeFieldNpy(npy);
  const wlf = path.join(dir, name);
  const r = nfp(['encode', npy, '-o', wlf, '--patch-size', '0.6', '0.3', '--rel-rms', '0.02']);
  if (r.status !== 0) throw new Error(`nfp encode failed: ${r.output}`);
  return wlf;
}

// The same field at the demo's grid (16x16x32x32, one channel), encoded to
// about the demo's opening.wlf size: the benchmark's default file.
export function makeDemoGridWlf(dir, name = 'demo_grid.wlf') {
  const npy = path.join(dir, 'demo_grid.npy');
  writeFieldNpy(npy, 16, 32, 1);
  const wlf = path.join(dir, name);
  const r = nfp(['encode', npy, '-o', wlf, '--patch-size', '0.6', '0.3', '--rel-rms', '0.004']);
  if (r.status !== 0) throw new Error(`nfp encode failed: ${r.output}`);
  return wlf;
}

// Starts `nfp view FILES... ARGS...` and resolves once it prints its URL;
// rejects with the terminal output if it exits first.
export function startViewer(files, args = ['--port', '0']) {
  const child = spawn(nfpBinary, ['view', ...files, ...args], { stdio: ['ignore', 'pipe', 'pipe'] });
  const server = { child, stdout: '', stderr: '', url: null, exit: null };
  server.exited = new Promise((resolve) => child.on('exit', (code, signal) => { server.exit = { code, signal }; resolve(server.exit); }));
  return new Promise((resolve, reject) => {
    child.stdout.on('data', (d) => {
      server.stdout += d;
      const m = server.stdout.match(/http:\/\/127\.0\.0\.1:\d+\//);
      if (m && !server.url) { server.url = m[0]; resolve(server); }
    });
    child.stderr.on('data', (d) => { server.stderr += d; });
    server.exited.then(() => { if (!server.url) reject(new Error(`nfp view exited ${JSON.stringify(server.exit)}: ${server.stdout}${server.stderr}`)); });
  });
}

export async function stopViewer(server) {
  if (server.exit) return server.exit;
  server.child.kill('SIGINT');
  return server.exited;
}

// Debian's chromium, headless, in a fresh profile (no browser download).
export async function launchBrowser() {
  const profile = tempDir('profile');
  const context = await chromium.launchPersistentContext(profile, {
    executablePath: chromiumPath,
    headless: true,
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
      '--disable-background-networking', '--disable-component-update', '--disable-sync',
      '--force-color-profile=srgb'],
    viewport: { width: 1100, height: 800 },
    deviceScaleFactor: 1,
  });
  const close = async () => { await context.close(); fs.rmSync(profile, { recursive: true, force: true }); };
  return { context, close };
}

// Opens the viewer and collects console errors and page errors.
export async function openViewer(context, url) {
  const page = await context.newPage();
  const errors = [];
  page.on('console', (m) => { if (m.type() === 'error') errors.push(`console: ${m.text()}`); });
  page.on('pageerror', (e) => errors.push(`page: ${e.message}`));
  await page.goto(url);
  return { page, errors };
}

// The full level drawn and nothing pending.
export async function waitIdle(page, timeout = 30000) {
  try {
    await page.waitForFunction(() => document.body.dataset.state === 'idle' && window.nfpViewer.frame
      && window.nfpViewer.frame.level === window.nfpViewer.maxLevel && !window.nfpViewer.inFlight, null, { timeout, polling: 100 });
  } catch (e) {
    const seen = await page.evaluate(() => JSON.stringify({
      state: document.body.dataset.state, frames: window.nfpViewer.frames, level: window.nfpViewer.frame?.level,
      maxLevel: window.nfpViewer.maxLevel, inFlight: window.nfpViewer.inFlight, dirty: window.nfpViewer.dirty,
      messages: document.getElementById('messages').textContent }));
    throw new Error(`the viewer did not settle on its full level: ${seen}`);
  }
}

// ------------------------------------------------------------- PNG reader
// 8-bit greyscale, RGB or RGBA, non-interlaced (what chromium and OpenCV
// write): {width, height, rgb: Uint8Array of width * height * 3}.
export function readPng(buffer) {
  const signature = Buffer.from([0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a]);
  if (buffer.length < 8 || !buffer.subarray(0, 8).equals(signature)) throw new Error('not a PNG');
  let width = 0, height = 0, colourType = 0;
  const idat = [];
  for (let at = 8; at + 8 <= buffer.length;) {
    const length = buffer.readUInt32BE(at);
    const type = buffer.toString('latin1', at + 4, at + 8);
    const body = buffer.subarray(at + 8, at + 8 + length);
    if (type === 'IHDR') {
      width = body.readUInt32BE(0); height = body.readUInt32BE(4);
      const depth = body[8]; colourType = body[9];
      if (depth !== 8 || body[12] !== 0 || ![0, 2, 6].includes(colourType)) throw new Error('unsupported PNG layout');
    } else if (type === 'IDAT') idat.push(body);
    else if (type === 'IEND') break;
    at += 12 + length;
  }
  const channels = { 0: 1, 2: 3, 6: 4 }[colourType];
  const raw = zlib.inflateSync(Buffer.concat(idat));
  const stride = width * channels;
  const pixels = new Uint8Array(height * stride);
  for (let y = 0; y < height; ++y) {
    const filter = raw[y * (stride + 1)];
    const line = raw.subarray(y * (stride + 1) + 1, (y + 1) * (stride + 1));
    for (let x = 0; x < stride; ++x) {
      const a = x >= channels ? pixels[y * stride + x - channels] : 0;
      const b = y > 0 ? pixels[(y - 1) * stride + x] : 0;
      const c = x >= channels && y > 0 ? pixels[(y - 1) * stride + x - channels] : 0;
      let p = line[x];
      if (filter === 1) p += a;
      else if (filter === 2) p += b;
      else if (filter === 3) p += (a + b) >> 1;
      else if (filter === 4) {
        const q = a + b - c, pa = Math.abs(q - a), pb = Math.abs(q - b), pc = Math.abs(q - c);
        p += pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
      }
      pixels[y * stride + x] = p & 255;
    }
  }
  const rgb = new Uint8Array(width * height * 3);
  for (let i = 0; i < width * height; ++i)
    for (let c = 0; c < 3; ++c) rgb[3 * i + c] = pixels[i * channels + (channels >= 3 ? c : 0)];
  return { width, height, rgb };
}

// Per-channel absolute differences of two pictures of one size.
export function comparePictures(a, b) {
  if (a.width !== b.width || a.height !== b.height) throw new Error(`sizes ${a.width}x${a.height} vs ${b.width}x${b.height}`);
  let max = 0, differing = 0;
  for (let i = 0; i < a.rgb.length; ++i) {
    const d = Math.abs(a.rgb[i] - b.rgb[i]);
    if (d > 0) differing += 1;
    max = Math.max(max, d);
  }
  return { max, differingFraction: differing / a.rgb.length };
}

// The candela table of an IES LM-63 file as `nfp export` writes it
// (photometric type C, TILT=NONE): {gamma, c, candela: {C: [values by gamma]}}.
// Only what the tests compare; the strict reader is the C++ one.
export function readIesCandela(text) {
  const lines = text.split(/\r?\n/);
  const tilt = lines.findIndex((l) => l.startsWith('TILT='));
  if (tilt < 0 || lines[tilt] !== 'TILT=NONE') throw new Error('IES: no TILT=NONE line');
  const t = lines.slice(tilt + 1).join(' ').trim().split(/\s+/).map(Number);
  const multiplier = t[2], nv = t[3], nh = t[4];
  let at = 13;  // 10 numbers of the lamp line, then ballast factor, file generation type, input watts
  const gamma = t.slice(at, at += nv), c = t.slice(at, at += nh);
  const candela = {};
  for (const plane of c) candela[plane] = t.slice(at, at += nv).map((x) => x * multiplier);
  if (at !== t.length || t.some((x) => !Number.isFinite(x))) throw new Error(`IES: ${t.length} numbers, expected ${at}`);
  return { gamma, c, candela };
}

// The E_lx column of `nfp illuminance -o map.csv`, in receiver order.
export function readIlluminanceCsv(text) {
  const [header, ...rows] = text.trim().split('\n');
  const column = header.split(',').indexOf('E_lx');
  if (column < 0) throw new Error(`no E_lx column in ${header}`);
  return rows.map((r) => Number(r.split(',')[column]));
}
