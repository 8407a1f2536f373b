// End-to-end tests of `nfp view` in Debian's chromium (headless, through
// playwright-core): the page, its frames against `nfp render`, the slices,
// bad input and what the server refuses. Run: node --test (scripts/test.sh).
import assert from 'node:assert/strict';
import fs from 'node:fs';
import http from 'node:http';
import path from 'node:path';
import { after, before, describe, test } from 'node:test';
import {
  comparePictures, launchBrowser, makeWlf, nfp, openViewer, readIesCandela, readIlluminanceCsv, readPng, startViewer,
  stopViewer, tempDir, waitIdle,
} from './support.mjs';

// The server tone-maps the page's frames with render::ToneMap, as nfp render
// does for its PNG, and the page puts the codes on the canvas 1:1: the
// screenshot must be nfp render's PNG exactly.
// An orbit of 0.3 rad changes most of the patch's pixels; a tenth of the
// image is far below that and far above rounding noise (none: same frame).
const kMinChangedFraction = 0.02;

let dir, wlf, browser;
before(async () => {
  dir = tempDir('viewer');
  wlf = makeWlf(dir);
  browser = await launchBrowser();
});
after(async () => {
  await browser.close();
  fs.rmSync(dir, { recursive: true, force: true });
});

// The canvas as the screen shows it (its CSS box is 512 x 512 at whole pixels).
async function viewShot(page, frame = page) {
  const box = await frame.locator('#view').boundingBox();
  assert.ok(Number.isInteger(box.x) && Number.isInteger(box.y), `canvas at whole pixels: ${JSON.stringify(box)}`);
  return readPng(await page.screenshot({ clip: box }));
}

// Opens a page, runs fn(page, errors), closes the page whatever happens.
async function withPage(url, fn) {
  const { page, errors } = await openViewer(browser.context, url);
  try {
    await fn(page, errors);
  } finally {
    await page.close();
  }
}

async function drag(page, dx, dy, steps = 12, frame = page) {
  const box = await frame.locator('#view').boundingBox();
  const x = box.x + box.width / 2, y = box.y + box.height / 2;
  await page.mouse.move(x, y);
  await page.mouse.down();
  for (let i = 1; i <= steps; ++i) {
    await page.mouse.move(x + (dx * i) / steps, y + (dy * i) / steps);
    await page.waitForTimeout(30);
  }
  await page.mouse.up();
}

function get(url, headers = {}) {
  return new Promise((resolve, reject) => {
    const u = new URL(url);
    // A raw path: no normalisation of "..", as a hostile client would send it.
    const req = http.request({ host: u.hostname, port: u.port, path: url.slice(u.origin.length), headers }, (res) => {
      let body = '';
      res.on('data', (d) => { body += d; });
      res.on('end', () => resolve({ status: res.statusCode, body }));
    });
    req.on('error', reject);
    req.end();
  });
}

describe('nfp view', () => {
  let server;
  before(async () => { server = await startViewer([wlf]); });
  after(async () => {
    const exit = await stopViewer(server);
    assert.equal(exit.code, 0, `Ctrl-C ends the server cleanly: ${server.stdout}${server.stderr}`);
    assert.match(server.stdout, /stopped \(interrupt\)/);
  });

  test('the page loads, orbits, refines level by level and matches nfp render', async (t) => {
    await withPage(server.url, async (page, errors) => {
    await waitIdle(page);
    assert.match(await page.locator('#files').textContent(), /field\.wlf: patch patch, 16x16x16x16, 4 levels/);
    const before = await viewShot(page);

    // Levels drawn while the mouse moves, under a frame budget no level
    // meets: coarser and coarser ones, then the full one once still.
    const watchLevels = () => page.evaluate(() => {
      window.levelsSeen = [];
      const drawn = window.nfpViewer;
      let last = drawn.frames;
      window.levelWatch = setInterval(() => {
        if (drawn.frames !== last) { last = drawn.frames; window.levelsSeen.push(drawn.frame.level); }
      }, 5);
    });
    const levelsSeen = () => page.evaluate(() => { clearInterval(window.levelWatch); return window.levelsSeen; });
    await page.evaluate(() => { window.nfpViewer.frameBudgetMs = 0; });
    await watchLevels();
    await drag(page, 60, -40);
    await waitIdle(page);
    const levels = await levelsSeen();
    assert.ok(levels.some((l) => l < 4), `a coarse level was shown while moving: ${levels}`);
    assert.equal(levels.at(-1), 4, `the full level when still: ${levels}`);
    // Under a budget every level meets, the full level all along.
    await page.evaluate(() => { window.nfpViewer.frameBudgetMs = 1e9; });
    await watchLevels();
    await drag(page, -20, 10);
    await waitIdle(page);
    const full = await levelsSeen();
    assert.ok(full.length > 0 && full.every((l) => l === 4), `the full level while moving: ${full}`);
    assert.match(await page.locator('#level').textContent(), /level 4 of 4 \(512x512 px\)/);
    assert.match(await page.locator('#timing').textContent(), /render [\d.]+ ms, frame [\d.]+ ms/);

    const after = await viewShot(page);
    const change = comparePictures(before, after);
    assert.ok(change.differingFraction > kMinChangedFraction, `the orbit changed ${change.differingFraction} of the values`);

    // The same camera and exposure through `nfp render`, pixel by pixel.
    const args = (await page.locator('#render-args').textContent()).trim().split(/\s+/);
    assert.equal(args[0], 'nfp');
    const out = path.join(dir, 'view.png');
    const o = args.indexOf('-o');
    args[o + 1] = out;
    const r = nfp(args.slice(1));
    assert.equal(r.status, 0, r.output);
    const rendered = readPng(fs.readFileSync(out));
    const match = comparePictures(after, rendered);
    t.diagnostic(`screenshot vs nfp render: largest difference ${match.max} codes, ${match.differingFraction} of the values differ; levels drawn ${levels}`);
    assert.equal(match.max, 0, `largest difference ${match.max} codes`);
    assert.deepEqual(errors, []);
    });
  });

  test('a click on the patch shows its angular image, a click there the spatial image', async () => {
    await withPage(server.url, async (page, errors) => {
    await waitIdle(page);
    await page.locator('#view').click({ position: { x: 256, y: 256 } });
    await page.waitForFunction(() => window.nfpViewer.angular);
    assert.match(await page.locator('#angular-caption').textContent(), /angular image at u 0\.5\d*, v 0\.5\d* of patch/);
    const angular = await page.evaluate(() => ({ w: window.nfpViewer.angular.width, h: window.nfpViewer.angular.height }));
    assert.deepEqual(angular, { w: 16, h: 16 }, 'Nk x Nl of the file');
    const shot = readPng(await page.locator('#angular').screenshot());
    assert.ok(shot.rgb.some((x) => x > 64), 'the angular image shows light');
    await page.locator('#angular').click({ position: { x: 128, y: 128 } });
    await page.waitForFunction(() => window.nfpViewer.spatial);
    assert.match(await page.locator('#spatial-caption').textContent(), /spatial image along kappa 0\.(49|50)\d, lambda 0\.(49|50)\d/);
    // A click off the patch says so instead.
    await page.locator('#view').click({ position: { x: 5, y: 5 } });
    await page.waitForFunction(() => /shows no patch/.test(document.getElementById('angular-caption').textContent));
    assert.deepEqual(errors, []);
    });
  });

  test('the far-field curves are nfp export\'s table, the receiver map nfp illuminance\'s', async () => {
    await withPage(server.url, async (page, errors) => {
    await waitIdle(page);
    await page.waitForFunction(() => window.nfpViewer.farField && window.nfpViewer.illuminance);
    // The curves against the IES file `nfp export` writes for the same file (every plane: no symmetry).
    const ies = path.join(dir, 'far.ies');
    const r = nfp(['export', wlf, '--ies', ies, '--symmetry', 'none']);
    assert.equal(r.status, 0, r.output);
    const table = readIesCandela(fs.readFileSync(ies, 'latin1'));
    const far = await page.evaluate(() => window.nfpViewer.farField);
    assert.deepEqual(far.gamma_deg, table.gamma);
    const peak = Math.max(...Object.values(table.candela).flat());
    assert.ok(peak > 0, 'the luminaire shines');
    // The IES file holds 7 significant digits (photometry/ies.cc).
    const kIesRelative = 1e-6;
    for (const plane of ['0', '90', '180', '270']) {
      far.planes[plane].forEach((cd, g) => assert.ok(Math.abs(cd - table.candela[plane][g]) <= kIesRelative * peak,
        `C${plane} gamma ${far.gamma_deg[g]}: page ${cd}, IES ${table.candela[plane][g]}`));
    }
    assert.match(await page.locator('#polar-caption').textContent(), /outer circle [\d.]+ cd \(the peak\), flux [\d.]+ lm/);
    // Both curves are drawn: pixels of their colours (#f90 and #6cf) on the dark canvas.
    const polar = readPng(await page.locator('#polar').screenshot());
    const count = (rgb) => { let n = 0; for (let i = 0; i < polar.rgb.length; i += 3) n += rgb.every((x, c) => Math.abs(polar.rgb[i + c] - x) < 40); return n; };
    assert.ok(count([255, 153, 0]) > 50, 'the C0-C180 curve is drawn');
    assert.ok(count([102, 204, 255]) > 50, 'the C90-C270 curve is drawn');

    // The map against `nfp illuminance` with the arguments the page shows.
    const mapOf = async () => page.evaluate(() => ({ data: [...window.nfpViewer.illuminance.data],
      args: document.getElementById('illuminance-args').textContent }));
    const check = async (map) => {
      const args = map.args.trim().split(/\s+/);
      assert.equal(args[0], 'nfp');
      const csv = path.join(dir, 'map.csv');
      args[args.indexOf('-o') + 1] = csv;
      const run = nfp(args.slice(1));
      assert.equal(run.status, 0, run.output);
      const expected = readIlluminanceCsv(fs.readFileSync(csv, 'utf8'));
      assert.equal(map.data.length, expected.length);
      const top = Math.max(...expected);
      assert.ok(top > 0, 'the receivers are lit');
      // The CSV holds 7 significant digits, the page float32 (6e-8).
      const kCsvRelative = 1e-6;
      map.data.forEach((e, i) => assert.ok(Math.abs(e - expected[i]) <= kCsvRelative * top, `receiver ${i}: ${e} vs ${expected[i]}`));
    };
    const first = await mapOf();
    await check(first);
    // Moving the receiver (further, off to one side) gives a new map, again nfp illuminance's.
    await page.evaluate(() => {
      for (const [id, f] of [['receiver-distance', 0.5], ['receiver-v', 0.3]]) {
        const e = document.getElementById(id);
        e.value = String(+e.min + f * (+e.max - +e.min));
        e.dispatchEvent(new Event('input'));
      }
    });
    await page.waitForFunction((old) => document.getElementById('illuminance-args').textContent !== old
      && !window.nfpViewer.illuminanceInFlight, first.args);
    const moved = await mapOf();
    assert.notDeepEqual(moved.data, first.data);
    await check(moved);
    assert.deepEqual(errors, []);
    });
  });

  test('the exposure and display controls: new frames, still nfp render\'s', async () => {
    await withPage(server.url, async (page, errors) => {
    await waitIdle(page);
    const frames = await page.evaluate(() => window.nfpViewer.frames);
    await page.locator('#exposure').fill('1.5');  // stops
    await page.waitForFunction((n) => window.nfpViewer.frames > n, frames);
    await waitIdle(page);
    assert.match(await page.locator('#exposure-text').textContent(), /\+1\.5 stops/);
    const args = (await page.locator('#render-args').textContent()).trim().split(/\s+/);
    const exposure = Number(args[args.indexOf('--exposure') + 1]);
    const base = await page.evaluate(() => window.nfpViewer.baseExposure);
    assert.ok(Math.abs(exposure / base - 2 ** 1.5) < 1e-12, `--exposure ${exposure} is 1.5 stops over ${base}`);
    const out = path.join(dir, 'bright.png');
    args[args.indexOf('-o') + 1] = out;
    const r = nfp(args.slice(1));
    assert.equal(r.status, 0, r.output);
    const match = comparePictures(await viewShot(page), readPng(fs.readFileSync(out)));
    assert.equal(match.max, 0, 'the server tone-maps with render::ToneMap: the same codes');
    // False colour: the patch in inferno's colours (not grey), the background black.
    await page.locator('#mode').selectOption('false');
    await page.waitForFunction(() => window.nfpViewer.frame && window.nfpViewer.frame.bytesPerPixel === 3);
    await waitIdle(page);
    const shot = await viewShot(page);
    let coloured = 0;
    for (let i = 0; i < shot.rgb.length; i += 3) coloured += Math.max(shot.rgb[i], shot.rgb[i + 1], shot.rgb[i + 2]) - Math.min(shot.rgb[i], shot.rgb[i + 1], shot.rgb[i + 2]) > 30;
    assert.ok(coloured > 1000, `${coloured} coloured pixels in false colour`);
    assert.deepEqual([...shot.rgb.slice(0, 3)], [0, 0, 0], 'the corner shows no patch: black');
    assert.deepEqual(errors, []);
    });
  });

  test('loopback only, its own routes only', async () => {
    // The listening socket is bound to 127.0.0.1 (0100007F in /proc/net/tcp).
    const port = Number(new URL(server.url).port);
    const hex = port.toString(16).toUpperCase().padStart(4, '0');
    const listening = fs.readFileSync('/proc/net/tcp', 'utf8').split('\n')
      .map((l) => l.trim().split(/\s+/)).filter((f) => f[1] && f[1].endsWith(`:${hex}`) && f[3] === '0A');
    assert.deepEqual(listening.map((f) => f[1]), [`0100007F:${hex}`]);
    for (const p of ['/../../etc/passwd', '/%2e%2e/%2e%2e/etc/passwd', '/viewer.js/../../etc/passwd',
      `/${encodeURIComponent(wlf)}`, '/api/file?path=/etc/passwd']) {
      const r = await get(server.url + p.slice(1));
      assert.equal(r.status, 404, `${p}: ${r.body}`);
      assert.doesNotMatch(r.body, /root:/);
    }
    const bad = await get(`${server.url}api/angular?file=7&u=0.5&v=0.5`);
    assert.equal(bad.status, 400);
    assert.match(JSON.parse(bad.body).error, /no such file/);
    const outside = await get(`${server.url}api/angular?file=0&u=1.5&v=0.5`);
    assert.match(JSON.parse(outside.body).error, /u = 1\.5: must be in \[0, 1\]/);
    const rebound = await get(server.url, { Host: 'attacker.example:80' });
    assert.equal(rebound.status, 403);
  });
});

// The page's WebAssembly renderer (viewer/wasm/, in a Web Worker): the
// server's frame path compiled from the same sources. Its frames are the
// server's codes and nfp render's PNG. CI installs emscripten
// (scripts/setup.sh) and sets NFP_REQUIRE_WASM=1, so a build without the
// renderer fails there instead of skipping.
describe('in-page renderer (WebAssembly)', () => {
  let server, available;
  before(async () => {
    server = await startViewer([wlf]);
    available = JSON.parse((await get(`${server.url}api/files`)).body).wasm;
    if (process.env.NFP_REQUIRE_WASM === '1') assert.equal(available, true, 'this nfp was built without the WebAssembly renderer');
  });
  after(async () => { await stopViewer(server); });

  // Frames of both renderers for one camera (an orbit away from the start),
  // at every level, in both display modes: {level, mode, max, differing}.
  const compareRenderers = (page) => page.evaluate(async () => {
    const v = window.nfpViewer;
    const camera = { ...v.camera, yaw: v.camera.yaw + 0.4, pitch: v.camera.pitch - 0.2 };
    const out = [];
    for (const mode of ['colour', 'false']) {
      v.mode = mode;
      for (let level = 0; level <= v.maxLevel; ++level) {
        const side = 512 >> (v.maxLevel - level);
        const [a, b] = [await v.frameFor(camera, side, level, false, 'wasm'), await v.frameFor(camera, side, level, false, 'server')];
        let max = 0, differing = 0;
        for (let i = 0; i < a.codes.length; ++i) { const d = Math.abs(a.codes[i] - b.codes[i]); max = Math.max(max, d); differing += d > 0; }
        out.push({ level, mode, max, differing, sizes: [a.codes.length, b.codes.length], args: [a.args, b.args] });
      }
    }
    v.mode = 'colour';
    return out;
  });

  test('frames from the worker: the server\'s codes at every level and nfp render\'s PNG', async (t) => {
    if (!available) { t.skip('no WebAssembly renderer in this build (no emscripten)'); return; }
    await withPage(server.url, async (page, errors) => {
      await page.waitForFunction(() => window.nfpViewer.renderer === 'wasm', null, { timeout: 60000 });
      await drag(page, 40, 25);
      await waitIdle(page);
      assert.equal(await page.evaluate(() => window.nfpViewer.frame.renderer), 'wasm');
      assert.match(await page.locator('#timing').textContent(), /render [\d.]+ ms, frame [\d.]+ ms \(in the page: WebAssembly\)/);
      // The same C++ on both sides, IEEE float arithmetic in both (wasm has
      // no fused multiply-add, nor does x86-64 GCC without -march), the same
      // camera doubles (the page's query text reads back to them): equal codes.
      for (const r of await compareRenderers(page)) {
        assert.deepEqual(r.sizes[0], r.sizes[1]);
        // The same camera: its numbers read back to the same doubles (the server prints 17 digits, the page the shortest).
        const numbers = (args) => args.split(/[\s,x]+/).map((w) => (/^[-\d.e]+$/.test(w) ? Number(w) : w));
        assert.deepEqual(numbers(r.args[0]), numbers(r.args[1]), `the same nfp render arguments: ${r.args.join(' | ')}`);
        assert.equal(r.max, 0, `level ${r.level} ${r.mode}: ${r.differing} codes differ, by up to ${r.max}`);
      }
      const args = (await page.locator('#render-args').textContent()).trim().split(/\s+/);
      const out = path.join(dir, 'wasm_view.png');
      args[args.indexOf('-o') + 1] = out;
      const r = nfp(args.slice(1));
      assert.equal(r.status, 0, r.output);
      const match = comparePictures(await viewShot(page), readPng(fs.readFileSync(out)));
      t.diagnostic(`worker's frame vs nfp render: largest difference ${match.max} codes, ${match.differingFraction} of the values differ`);
      assert.equal(match.max, 0, `largest difference ${match.max} codes`);
      assert.deepEqual(errors, []);
    });
  });

  test('bad bytes in the worker: the reader\'s message naming the file, the page goes on', async (t) => {
    if (!available) { t.skip('no WebAssembly renderer in this build (no emscripten)'); return; }
    await withPage(server.url, async (page, errors) => {
      await page.waitForFunction(() => window.nfpViewer.renderer === 'wasm', null, { timeout: 60000 });
      const tryLoad = (kind) => page.evaluate(async (k) => {
        const raw = await (await fetch('/api/wlf?file=0')).arrayBuffer();
        const bytes = k === 'truncated' ? raw.slice(0, Math.floor(raw.byteLength / 2)) : raw;
        try {
          const r = await window.nfpViewer.loadIntoNewWorker([{ name: `${k}.wlf`, bytes }]);
          return { ok: true, maxLevel: r.maxLevel };
        } catch (e) {
          return { ok: false, error: e.message };
        }
      }, kind);
      const good = await tryLoad('good');
      assert.deepEqual(good, { ok: true, maxLevel: 4 });
      const cut = await tryLoad('truncated');
      assert.equal(cut.ok, false);
      assert.match(cut.error, /truncated\.wlf: section (TOPO|VALS|\d+)/);
      // The file as it is on disk has zstd sections, which the worker has no zstd for: named, not a crash.
      const zstd = await page.evaluate(async (b64) => {
        const bytes = Uint8Array.from(atob(b64), (c) => c.charCodeAt(0)).buffer;
        try { await window.nfpViewer.loadIntoNewWorker([{ name: 'on_disk.wlf', bytes }]); return 'parsed'; } catch (e) { return e.message; }
      }, fs.readFileSync(wlf).toString('base64'));
      assert.match(zstd, /on_disk\.wlf: section (TOPO|VALS).*zstd section, which this build \(without zstd\) cannot read/);
      // The page's own renderer still draws.
      const frames = await page.evaluate(() => window.nfpViewer.frames);
      await drag(page, -30, 0);
      await page.waitForFunction((n) => window.nfpViewer.frames > n, frames);
      await waitIdle(page);
      assert.equal(await page.evaluate(() => window.nfpViewer.frame.renderer), 'wasm');
      assert.deepEqual(errors, []);
    });
  });
});

// The viewer as one file (nfp view --html; report.html holds the same page
// in an iframe's srcdoc, which pipeline_test checks): opened from file://,
// no server anywhere, frames from the page's workers.
describe('standalone page (no server)', () => {
  let available;
  before(async () => {
    const r = nfp(['view', wlf, '--html', path.join(dir, 'standalone.html')]);
    available = r.status === 0;
    if (!available) assert.match(r.output, /not in this build/, r.output);  // a build without emscripten says so
    if (process.env.NFP_REQUIRE_WASM === '1') assert.equal(available, true, r.output);
  });

  // Loads `file`, finds the viewer (in the iframe `frameId`, or the page
  // itself), orbits, and checks the frame against nfp render's PNG.
  async function orbitMatchesRender(t, file, frameId) {
    const page = await browser.context.newPage();
    const errors = [];
    page.on('console', (m) => { if (m.type() === 'error') errors.push(`console: ${m.text()}`); });
    page.on('pageerror', (e) => errors.push(`page: ${e.message}`));
    try {
      await page.goto(`file://${file}`);
      const frame = frameId ? await (await page.waitForSelector(`#${frameId}`)).contentFrame() : page;
      await frame.waitForFunction(() => window.nfpViewer && window.nfpViewer.renderer === 'wasm', null, { timeout: 60000 });
      assert.equal(await frame.evaluate(() => window.nfpViewer.embedded), true);
      await waitIdle(frame);
      const before = await viewShot(page, frame);
      await drag(page, 50, -30, 12, frame);
      await waitIdle(frame);
      const after = await viewShot(page, frame);
      assert.ok(comparePictures(before, after).differingFraction > kMinChangedFraction, 'the orbit changed the view');
      assert.equal(await frame.evaluate(() => window.nfpViewer.frame.renderer), 'wasm');
      const args = (await frame.locator('#render-args').textContent()).trim().split(/\s+/);
      const out = path.join(dir, 'standalone_view.png');
      args[args.indexOf('-o') + 1] = out;
      const r = nfp(args.slice(1));
      assert.equal(r.status, 0, r.output);
      const match = comparePictures(after, readPng(fs.readFileSync(out)));
      t.diagnostic(`standalone page vs nfp render: largest difference ${match.max} codes`);
      assert.equal(match.max, 0, `largest difference ${match.max} codes`);
      // The far field travels with the page; slices need the server, and say so.
      assert.match(await frame.locator('#polar-caption').textContent(), /far-field intensity \(nfp export's table\)/);
      const box = await frame.locator('#view').boundingBox();
      await page.mouse.click(box.x + box.width / 2, box.y + box.height / 2);
      await frame.waitForFunction(() => /needs nfp view's server/.test(document.getElementById('messages').textContent));
      assert.match(await frame.locator('#illuminance-caption').textContent(), /needs nfp view's server/);
      assert.deepEqual(errors, []);
    } finally {
      await page.close();
    }
  }

  test('from file://: orbits with the workers\' frames, nfp render\'s pixels, no console errors', async (t) => {
    if (!available) { t.skip('no WebAssembly renderer in this build (no emscripten)'); return; }
    await orbitMatchesRender(t, path.join(dir, 'standalone.html'));
  });

  test('inside an iframe\'s srcdoc from file://, as report.html holds it', async (t) => {
    if (!available) { t.skip('no WebAssembly renderer in this build (no emscripten)'); return; }
    const page = fs.readFileSync(path.join(dir, 'standalone.html'), 'utf8');
    const escaped = page.replace(/&/g, '&amp;').replace(/</g, '&lt;').replace(/>/g, '&gt;').replace(/"/g, '&quot;');
    const file = path.join(dir, 'report_like.html');
    // At the page's corner, so that the canvas lies on whole pixels for the screenshot.
    fs.writeFileSync(file, `<!DOCTYPE html><html><body style="margin:0"><iframe id="viewer" style="border:0;width:1200px;height:1180px" srcdoc="${escaped}"></iframe></body></html>`);
    await orbitMatchesRender(t, file, 'viewer');
  });
});

describe('bad input', () => {
  test('a truncated .wlf: a message in the terminal and the page, then the fixed file is shown', async () => {
    const bad = path.join(dir, 'damaged.wlf');
    const bytes = fs.readFileSync(wlf);
    fs.writeFileSync(bad, bytes.subarray(0, Math.floor(bytes.length / 2)));
    const server = await startViewer([bad]);
    try {
      assert.match(server.stderr, /error: .*damaged\.wlf/);
      await withPage(server.url, async (page, errors) => {
      await page.waitForFunction(() => document.body.dataset.state === 'error');
      const message = await page.locator('#messages').textContent();
      assert.match(message, /damaged\.wlf/);
      assert.match(message, /no file could be read/);
      // The server stays up: the repaired file appears without a restart.
      fs.writeFileSync(`${bad}.tmp`, bytes);
      fs.renameSync(`${bad}.tmp`, bad);
      await waitIdle(page);
      assert.equal(await page.locator('#messages').textContent(), '');
      assert.match(server.stderr, /read .*damaged\.wlf: 16x16x16x16/);
      assert.deepEqual(errors, []);
      });
    } finally {
      await stopViewer(server);
    }
  });

  test('a file above --max-file-mb is refused with the limit named', async () => {
    const server = await startViewer([wlf], ['--port', '0', '--max-file-mb', '0.001']);
    try {
      assert.match(server.stderr, /larger than the viewer's limit of 1048 bytes \(--max-file-mb\)/);
      await withPage(server.url, async (page) => {
      await page.waitForFunction(() => /--max-file-mb/.test(document.getElementById('messages').textContent));
      });
    } finally {
      await stopViewer(server);
    }
  });

  test('a port in use: a clear message and status 1', async () => {
    const first = await startViewer([wlf]);
    try {
      const port = new URL(first.url).port;
      const r = nfp(['view', wlf, '--port', port], 20000);
      assert.equal(r.status, 1, r.output);
      assert.match(r.output, new RegExp(`cannot listen on 127\\.0\\.0\\.1:${port}: the port is in use`));
    } finally {
      await stopViewer(first);
    }
  });
});
