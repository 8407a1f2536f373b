import { launchBrowser, makeWlf, openViewer, startViewer, stopViewer, tempDir, waitIdle } from './support.mjs';
const dir = tempDir('speed');
const wlf = process.argv[2] || makeWlf(dir);
const server = await startViewer([wlf]);
const browser = await launchBrowser();
const { page } = await openViewer(browser.context, server.url);
await waitIdle(page);
await page.waitForFunction(() => window.nfpViewer.renderer === 'wasm', null, { timeout: 60000 });
const max = await page.evaluate(() => window.nfpViewer.maxLevel);
const med = (xs) => { const s = [...xs].sort((a, b) => a - b); return s[Math.floor(s.length / 2)]; };
for (let k = 0; k < 2; ++k) {
  const r = await page.evaluate(([l]) => window.nfpViewer.benchmark(l, 20, 0.02, 0, 'wasm'), [max]);
  console.log('wasm render ms median', med(r.map((x) => x.renderMs)).toFixed(1), 'frame', med(r.map((x) => x.totalMs)).toFixed(1));
}
await browser.close(); await stopViewer(server);
