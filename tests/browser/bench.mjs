// Frames per second of nfp view in headless chromium, level by level, with
// the page's two renderers along the same orbit in the same run (the server's
// frames over HTTP, and the WebAssembly worker's in the page), against
// `nfp render`'s own time for the same frames (its library render time, which
// it prints). Usage: node bench.mjs [FILE.wlf] [FRAMES]  (scripts/viewer_bench.sh);
// with NFP_BENCH_DOC=1 the table also replaces the block in docs/viewer.md.
import os from 'node:os';
import path from 'node:path';
import fs from 'node:fs';
import { spawnSync } from 'node:child_process';
import { createRequire } from 'node:module';
import { fileURLToPath } from 'node:url';
import { launchBrowser, makeDemoGridWlf, nfp, nfpBinary, openViewer, startViewer, stopViewer, tempDir, waitIdle } from './support.mjs';

const repo = path.join(path.dirname(fileURLToPath(import.meta.url)), '..', '..');
const dir = tempDir('bench');
const wlf = process.argv[2] ? path.resolve(process.argv[2]) : makeDemoGridWlf(dir);
const frames = Number(process.argv[3] || 30);
const median = (xs) => { const s = [...xs].sort((a, b) => a - b); return s[Math.floor(s.length / 2)]; };

// bench/render_bench beside the browser's numbers, same machine and load:
// render::RenderView walking the tree against reading its decode (the
// viewer's way), at the demo's grid, median of 5 repetitions.
function renderBench(log) {
  const binary = path.join(path.dirname(nfpBinary), '..', 'bench', 'render_bench');
  if (!fs.existsSync(binary)) { log(`(${binary} not built: no render_bench rows)`); return; }
  const r = spawnSync(binary, ['--benchmark_filter=/16/', '--benchmark_repetitions=5',
    '--benchmark_report_aggregates_only=true', '--benchmark_format=json'], { encoding: 'utf8', maxBuffer: 1 << 24 });
  if (r.status !== 0) throw new Error(`render_bench failed: ${r.stderr}`);
  const ms = {}, cpu = {};
  for (const b of JSON.parse(r.stdout).benchmarks) {
    if (b.aggregate_name !== 'median') continue;
    const factor = { ns: 1e-6, us: 1e-3, ms: 1, s: 1e3 }[b.time_unit];
    const name = b.run_name.replace('/real_time', '');
    ms[name] = (b.real_time * factor).toFixed(1);
    cpu[name] = (b.cpu_time * factor).toFixed(1);
  }
  const row = (label, key) => `${label.padEnd(31)}  ${ms[key].padStart(8)}`;
  log('');
  log('render::RenderView, one 512x512 frame of the baffled lamp at 16x16x32x32 (bench/render_bench, median of 5, ms):');
  log('                                 1 thread (its CPU time)  2 threads');
  for (const [label, name] of [['walk the tree', 'BM_RenderTree'], ['decode per call (nfp render)', 'BM_RenderDecoded'],
    ['from a kept decode (nfp view)', 'BM_RenderPreDecoded']]) {
    log(`${row(label, `${name}/16/1`)} (${cpu[`${name}/16/1`].padStart(5)})  ${ms[`${name}/16/2`].padStart(9)}`);
  }
  log(`the decode alone (CompressedLightField::Decode, 1 thread): ${ms['BM_Decode/16/1']} ms`);
}

// The page's WebAssembly module run in node, one thread, on the cameras of
// the browser's full-level frames: CPU ms a frame (process.cpuUsage), which
// the machine's load does not inflate as it does wall time, beside
// render_bench's CPU column. Returns medians {cpuMs, wallMs} or null.
async function wasmCpu(serverUrl, argsList, dir = path.join(path.dirname(nfpBinary), '..', 'viewer', 'wasm')) {
  if (!fs.existsSync(path.join(dir, 'nfp_wasm.js'))) return null;
  const NfpWasm = createRequire(import.meta.url)(path.join(dir, 'nfp_wasm.js'));
  const m = await NfpWasm({ wasmBinary: fs.readFileSync(path.join(dir, 'nfp_wasm.wasm')) });
  const bytes = new Uint8Array(await (await fetch(`${serverUrl}api/wlf?file=0`)).arrayBuffer());
  const ptr = m._malloc(bytes.length);
  m.HEAPU8.set(bytes, ptr);
  const name = m._malloc(8);
  m.HEAPU8.set([119, 108, 102, 0], name);  // "wlf"
  if (m._nfp_wasm_add_file(ptr, bytes.length, name) !== 0) throw new Error(m.UTF8ToString(m._nfp_wasm_error()));
  const level = m._nfp_wasm_max_level();
  const cpu = [], wall = [], evalMs = [], codesMs = [], hashes = [];
  let warm = 3;  // the first frames also compile the module's optimised tier: not timed
  for (const args of [...argsList.slice(0, warm), ...argsList]) {
    const a = args.split(' ');
    const v = (flag) => a[a.indexOf(flag) + 1].split(',').map(Number);
    const [w, h] = a[a.indexOf('--size') + 1].split('x').map(Number);
    const c0 = process.cpuUsage(), t0 = performance.now();
    if (m._nfp_wasm_render(level, ...v('--from'), ...v('--at'), ...v('--up'), Number(a[a.indexOf('--fov-deg') + 1]), w, h, 0, 1) !== 0) {  // sRGB codes at exposure 1, as a browser frame
      throw new Error(m.UTF8ToString(m._nfp_wasm_error()));
    }
    const c = process.cpuUsage(c0);
    if (warm > 0) { --warm; continue; }
    wall.push(performance.now() - t0);
    cpu.push((c.user + c.system) / 1000);
    // (A module from before these timings has none: NaN.)
    evalMs.push(m._nfp_wasm_result_eval_ms ? m._nfp_wasm_result_eval_ms() : NaN);
    codesMs.push(m._nfp_wasm_result_codes_ms ? m._nfp_wasm_result_codes_ms() : NaN);
    // FNV-1a of every code: two builds' frames compared byte for byte.
    const codes = m.HEAPU8.subarray(m._nfp_wasm_result_bytes(), m._nfp_wasm_result_bytes() + m._nfp_wasm_result_size());
    let hash = 0x811c9dc5;
    for (const b of codes) hash = Math.imul(hash ^ b, 0x01000193) >>> 0;
    hashes.push(hash);
  }
  return { cpuMs: median(cpu), wallMs: median(wall), evalMs: median(evalMs), codesMs: median(codesMs),
           frames: argsList.length, hashes };
}

// NFP_BENCH_SIMD=1: the module built again with WebAssembly SIMD
// (-msimd128, LLVM's auto-vectorisation; build/viewer/wasm_simd), for
// wasmCpu on the same cameras. Returns its folder, or null if it failed.
function buildSimdModule(log) {
  const dir = path.join(path.dirname(nfpBinary), '..', 'viewer', 'wasm_simd');
  const env = { ...process.env, NODE_PATH: '/usr/share/nodejs' };
  const steps = [['emcmake', ['cmake', '-S', path.join(repo, 'viewer', 'wasm'), '-B', dir, '-G', 'Ninja', '-DCMAKE_BUILD_TYPE=Release',
                              '-DCMAKE_CXX_FLAGS=-msimd128', '-DCMAKE_EXE_LINKER_FLAGS=-msimd128']],
                 ['cmake', ['--build', dir]]];
  for (const [cmd, args] of steps) {
    const r = spawnSync(cmd, args, { env, encoding: 'utf8', maxBuffer: 1 << 24 });
    if (r.status !== 0) { log(`(the SIMD module did not build: ${r.stderr || r.error})`); return null; }
  }
  return dir;
}

// What `nfp view --html` writes for this file, the page report.html embeds
// (in an iframe's srcdoc: & < > " escaped): its bytes, and what they are.
function standaloneSizes(log) {
  const out = path.join(dir, 'standalone.html');
  const r = nfp(['view', wlf, '--html', out]);
  if (r.status !== 0) { log(`standalone page: not written (${r.output.trim()})`); return; }
  const page = fs.readFileSync(out, 'utf8');
  const data = JSON.parse(page.match(/<script id="nfp-embedded" type="application\/json">([^]*?)<\/script>/)[1].replace(/<\\\//g, '</'));
  const escaped = page.replace(/[&<>"]/g, (c) => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;' })[c]);
  const files = data.wlf.reduce((a, b) => a + b.length, 0);
  log(`standalone page (nfp view --html, what report.html embeds): ${page.length} bytes: the module in base64 ${data.module.length}, ` +
      `the file's uncompressed sections in base64 ${files}, the worker's scripts ${data.worker.length}, the page, styles and viewer.js ` +
      `${page.length - data.module.length - files - data.worker.length}; in report.html's srcdoc (escaped) ${escaped.length} bytes`);
}

const lines = [];
const log = (line) => { console.log(line); lines.push(line); };
const server = await startViewer([wlf]);
const browser = await launchBrowser();
try {
  const { page, errors } = await openViewer(browser.context, server.url);
  await waitIdle(page);
  const maxLevel = await page.evaluate(() => window.nfpViewer.maxLevel);
  // The worker has the files once the page's renderer says so (a build without emscripten has none).
  const wasm = await page.evaluate(() => fetch('/api/files').then((r) => r.json()).then((j) => j.wasm));
  if (wasm) await page.waitForFunction(() => window.nfpViewer.renderer === 'wasm', null, { timeout: 60000 });
  const loadAvg = () => os.loadavg().map((x) => x.toFixed(2)).join(' ');
  log(`nfp view benchmark: ${process.argv[2] ? path.relative(repo, wlf) : 'the browser tests\' analytic field at the demo\'s grid (16x16x32x32, one channel)'}, ${frames} frames per level along an orbit, ${os.cpus().length} cores, load (1, 5, 15 min) ${loadAvg()}`);
  if (wasm) {
    const w = await page.evaluate(async () => ({ bytes: window.nfpViewer.wasmBytes, ms: window.nfpViewer.wasmLoadMs,
      workers: window.nfpViewer.workers.length, module: (await (await fetch('/nfp_wasm.wasm')).arrayBuffer()).byteLength }));
    log(`in-page renderer: ${w.workers} workers, module ${w.module} bytes; /api/wlf sends ${w.bytes} bytes (the .wlf on disk: ` +
        `${fs.statSync(wlf).size}); parse, levels and decodes in a worker ${w.ms.toFixed(1)} ms`);
  } else {
    log('in-page renderer: not in this build (no emscripten): server rows only');
  }
  log('fps: frames per second with the next frame asked for before the one in hand is drawn (as the page does), and one at a time;');
  log('frame (on screen to on screen), fetch (last frame on screen to these codes in hand; the next request goes out as a frame');
  log('arrives, before it is drawn), draw (codes to canvas on the page\'s thread), render (the renderer\'s own time):');
  log('medians of the one-at-a-time run, ms');
  log('                 ------------------- server (HTTP) -------------------   --------------- in the page (WebAssembly) ---------------');
  log('level  size       fps  fps 1 at a time  frame  fetch  draw  render       fps  fps 1 at a time  frame  fetch  draw  render   nfp render ms (same frames)');
  const fps = (r) => (1000 * r.length / r.reduce((a, x) => a + x.totalMs, 0)).toFixed(1);
  const m = (r, key, width) => median(r.map((x) => x[key])).toFixed(1).padStart(width);
  const columns = (one, ahead) => `${fps(ahead).padStart(8)}  ${fps(one).padStart(15)}  ${m(one, 'totalMs', 5)}  ${m(one, 'fetchMs', 5)}  ${m(one, 'drawMs', 4)}  ${m(one, 'renderMs', 6)}`;
  let fullArgs = [], wasmFull = null;
  for (let level = 0; level <= maxLevel; ++level) {
    // One request at a time (its time split into fetch and draw), then as the
    // page asks while the camera moves: the next request out before the frame in hand is drawn.
    const run = (renderer, ahead) =>
      page.evaluate(([l, n, a, r]) => window.nfpViewer.benchmark(l, n, 0.02, a, r), [level, frames, ahead, renderer]);
    const result = await run('server', 0);
    const ahead = await run('server', 1);
    const wasmOne = wasm ? await run('wasm', 0) : null;
    const wasmCols = wasm ? columns(wasmOne, await run('wasm', 1)) : ''.padStart(53);
    if (level === maxLevel) wasmFull = wasmOne;
    let cli = '';
    if (level === maxLevel) {
      // nfp render renders the full tree only: the same cameras, one process each.
      const times = [];
      for (const r of result.slice(0, Math.min(10, result.length))) {
        const out = nfp(['render', wlf, '-o', path.join(dir, 'b.png'), ...r.args.split(' ')]);
        const m = out.output.match(/; ([\d.]+) s \(/);
        if (out.status !== 0 || !m) throw new Error(out.output);
        times.push(1000 * Number(m[1]));
      }
      cli = `${median(times).toFixed(1).padStart(13)} (${times.length})`;
    }
    const side = result[0].side;
    log(`${String(level).padEnd(6)} ${`${side}x${side}`.padEnd(8)} ${columns(result, ahead)}    ${wasmCols}   ${cli}`);
    if (level === maxLevel) fullArgs = result.map((r) => r.args);
  }
  log(`load (1, 5, 15 min) after the runs: ${loadAvg()}`);
  if (wasmFull && wasmFull[0].split) {
    const md = (f) => median(wasmFull.map(f)).toFixed(1);
    log(`where a full-level frame's time goes in the page (WebAssembly, one at a time, medians, ms): in the worker ` +
        `${md((x) => x.workerMs)} (RenderView ${md((x) => x.split.evalMs)}, ` +
        `exposure, codes and RGBA ${md((x) => x.split.codesMs)}, copies out of the module ${md((x) => x.split.copyMs)}); ` +
        `the message to it ${md((x) => x.latency.toWorkerMs)} and back (the pixels transferred, not copied) ` +
        `${md((x) => x.latency.fromWorkerMs)}; putImageData ${md((x) => x.drawMs)}`);
  }
  // Scalar and SIMD modules in turn, 5 rounds, each round's median, then the
  // median of those: the load changes from second to second.
  const simdDir = wasm && process.env.NFP_BENCH_SIMD ? buildSimdModule(log) : null;
  const rounds = { scalar: [], simd: [] };
  for (let r = 0; wasm && r < 5; ++r) {
    rounds.scalar.push(await wasmCpu(server.url, fullArgs));
    if (simdDir) rounds.simd.push(await wasmCpu(server.url, fullArgs, simdDir));
  }
  const overRounds = (list) => list.length === 0 ? null : {
    ...list[0], cpuMs: median(list.map((x) => x.cpuMs)), wallMs: median(list.map((x) => x.wallMs)),
    evalMs: median(list.map((x) => x.evalMs)), codesMs: median(list.map((x) => x.codesMs)) };
  const cpu = overRounds(rounds.scalar), simd = overRounds(rounds.simd);
  if (cpu) {
    log('');
    log(`the WebAssembly module in node, 1 thread, the ${cpu.frames} full-level cameras above (RenderFrame and the sRGB codes), 5 rounds: ` +
        `${cpu.wallMs.toFixed(1)} ms a frame (its CPU time ${cpu.cpuMs.toFixed(1)} ms; RenderView ${cpu.evalMs.toFixed(1)} ms, ` +
        `exposure, codes and RGBA ${cpu.codesMs.toFixed(1)} ms, wall), median of the rounds' medians`);
    if (simd) {
      const same = simd.hashes.every((h, i) => h === cpu.hashes[i]);
      log(`the same built with WebAssembly SIMD (-msimd128): ${simd.wallMs.toFixed(1)} ms a frame (its CPU time ` +
          `${simd.cpuMs.toFixed(1)} ms, ${(simd.cpuMs / cpu.cpuMs).toFixed(2)}x the scalar module's), median of the rounds' medians; its codes ${same ? 'equal the scalar module\'s in every frame' : 'DIFFER from the scalar module\'s'}`);
    }
    // A frame's CPU time, here where the load does not inflate it, against the 33 ms a
    // 30 fps frame may take: what two idle cores would allow (one frame a core, two in flight).
    log(`on two idle cores, at this CPU time a frame and two frames in flight (one a worker), at most ` +
        `${(2 * 1000 / cpu.cpuMs).toFixed(0)} frames a second by the render alone (computed, not measured)`);
  }
  standaloneSizes(log);
  if (errors.length) log(`console errors: ${errors.join('; ')}`);
  renderBench(log);
  if (process.env.NFP_BENCH_DOC) {
    const doc = path.join(repo, 'docs', 'viewer.md');
    const text = fs.readFileSync(doc, 'utf8');
    const begin = '<!-- BEGIN BENCH (scripts/viewer_bench.sh) -->\n', end = '<!-- END BENCH -->';
    const a = text.indexOf(begin), b = text.indexOf(end);
    if (a < 0 || b < a) throw new Error(`${doc}: no BENCH block`);
    const cmd = `scripts/viewer_bench.sh ${process.argv[2] ? path.relative(repo, wlf) : ''} ${process.argv[3] || ''}`.replace(/ +/g, ' ').trim();
    fs.writeFileSync(`${doc}.tmp`, `${text.slice(0, a + begin.length)}\`\`\`\n$ ${cmd}\n${lines.join('\n')}\n\`\`\`\n${text.slice(b)}`);
    fs.renameSync(`${doc}.tmp`, doc);
  }
  await page.close();
} finally {
  await browser.close();
  await stopViewer(server);
  fs.rmSync(dir, { recursive: true, force: true });
}
