// How long Chromium takes to show a page `rrtrace html` wrote: from navigation to the page's
// first full draw (`rrtracePage.ready`), with the page's own figures. Not a test; the numbers
// behind docs/reference.md's "Reading a million-node recording".
//
//   cd tests/browser && npm ci && node load_time.mjs PAGE.html [RUNS]

import { chromium } from "playwright-core";
import { resolve } from "node:path";
import { pathToFileURL } from "node:url";

const [page_path, runs = "3"] = process.argv.slice(2);
if (!page_path) { console.error("usage: node load_time.mjs PAGE.html [RUNS]"); process.exit(2); }
const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
  args: ["--no-sandbox", "--disable-gpu"],
});
const times = [];
for (let r = 0; r < Number(runs); r++) {
  const page = await browser.newPage({ viewport: { width: 1400, height: 1000 } });
  const problems = [];
  page.on("pageerror", e => problems.push(String(e)));
  const t0 = Date.now();
  await page.goto(pathToFileURL(resolve(page_path)).href, { timeout: 120000 });
  await page.waitForFunction(() => window.rrtracePage && (window.rrtracePage.ready || window.rrtracePage.error), null, { timeout: 120000, polling: 20 });
  const readySeen = (Date.now() - t0) / 1000;
  const painted = await page.evaluate(() => new Promise(r => requestAnimationFrame(() => requestAnimationFrame(() => r(performance.now())))));
  const shown = (Date.now() - t0) / 1000;
  const info = await page.evaluate(painted => {
    const p = window.rrtracePage;
    if (p.error) return { error: p.error };
    const nav = performance.getEntriesByType("navigation")[0];
    p.loading.file_read = nav.responseEnd - nav.startTime;
    p.loading.html_parsed = nav.domInteractive - nav.responseEnd;
    p.loading.time_origin = performance.timeOrigin;
    p.loading.painted = painted;
    return { error: null, loading: p.loading, events: p.events, nodes: p.drawn.nodes, edges: p.drawn.edges, frameMs: p.frameMs,
      heapMB: performance.memory ? performance.memory.usedJSHeapSize / 1e6 : null };
  }, painted);
  console.log(`ready seen by the driver after ${readySeen.toFixed(2)} s`);
  if (info.error || problems.length) { console.error(info.error, problems); process.exit(1); }
  times.push(shown);
  if (info.loading) info.loading.time_origin -= t0;
  console.log(`run ${r + 1}: shown in ${shown.toFixed(2)} s (${info.events} events, ${info.nodes} nodes and ${info.edges} edges drawn, ` +
    `a full draw ${info.frameMs.toFixed(0)} ms, JS heap ${info.heapMB === null ? "?" : info.heapMB.toFixed(0)} MB); ` +
    `in the page (ms): ${Object.entries(info.loading || {}).map(([k, v]) => `${k} ${v.toFixed(0)}`).join(", ")}`);
  await page.close();
}
times.sort((a, b) => a - b);
console.log(`median ${times[Math.floor(times.length / 2)].toFixed(2)} s over ${times.length} runs`);
await browser.close();
