// Frames per second of nfp view in headless chromium, level by level, against
// `nfp render`'s own time for the same frames (its library render time, which
// it prints). Usage: node bench.mjs [FILE.wlf] [FRAMES]  (scripts/viewer_bench.sh);
// with NFP_BENCH_DOC=1 the table also replaces the block in docs/viewer.md.
import os from 'node:os';
import path from 'node:path';
import fs from 'node:fs';
import { spawnSync } from 'node:child_process';
import { fileURLToPath } from 'node:url';
import { launchBrowser, makeWlf, nfp, nfpBinary, openViewer, startViewer, stopViewer, tempDir, waitIdle } from './support.mjs';

const repo = path.join(path.dirname(fileURLToPath(import.meta.url)), '..', '..');
const dir = tempDir('bench');
const wlf = process.argv[2] ? path.resolve(process.argv[2]) : makeWlf(dir);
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

const lines = [];
const log = (line) => { console.log(line); lines.push(line); };
const server = await startViewer([wlf]);
const browser = await launchBrowser();
try {
  const { page, errors } = await openViewer(browser.context, server.url);
  await waitIdle(page);
  const maxLevel = await page.evaluate(() => window.nfpViewer.maxLevel);
  log(`nfp view benchmark: ${process.argv[2] ? path.relative(repo, wlf) : 'the browser tests\' 16^4 RGB field'}, ${frames} frames per level along an orbit, ${os.cpus().length} cores, load ${os.loadavg()[0].toFixed(2)}`);
  log('level  size     fps (page: 2 in flight)  fps (1 at a time)  frame ms  fetch ms  draw ms  server render ms  nfp render ms (same frames)');
  for (let level = 0; level <= maxLevel; ++level) {
    // One request at a time (its time split into fetch and draw), then as the
    // page asks while the camera moves: the next request out before the frame in hand is drawn.
    const result = await page.evaluate(([l, n]) => window.nfpViewer.benchmark(l, n, 0.02, 0), [level, frames]);
    const ahead = await page.evaluate(([l, n]) => window.nfpViewer.benchmark(l, n, 0.02, 1), [level, frames]);
    const fps = (r) => (1000 * r.length / r.reduce((a, x) => a + x.totalMs, 0)).toFixed(1);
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
    const m = (key, width) => median(result.map((r) => r[key])).toFixed(1).padStart(width);
    log(`${String(level).padEnd(6)} ${`${side}x${side}`.padEnd(8)} ${fps(ahead).padStart(23)}  ${fps(result).padStart(17)}  ` +
      `${m('totalMs', 8)}  ${m('fetchMs', 8)}  ${m('drawMs', 7)}  ${m('renderMs', 16)}  ${cli}`);
  }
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
