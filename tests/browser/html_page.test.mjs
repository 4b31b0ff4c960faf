// The page `rrtrace html` writes, tested in a real headless browser (Debian's Chromium, driven
// by playwright-core): loaded from a file URL with no network, scrubbed to two iterations, its
// drawn tree checked against the events (the page's own counts and the canvas pixels), a node
// clicked and its panel checked. Expected values come from the recording's JSON Lines stream
// (`rrtrace convert --events`), not from the page.
//
//   cd tests/browser && npm ci && RRTRACE=../../target/release/rrtrace node --test
//
// Environment: RRTRACE (the binary), CHROMIUM (default /usr/bin/chromium), RECORDINGS (a
// space-separated list; default: three golden recordings), SCREENSHOT (write a screenshot of
// the first page there).

import { test } from "node:test";
import assert from "node:assert/strict";
import { execFileSync } from "node:child_process";
import { mkdtempSync, readFileSync, statSync, writeFileSync } from "node:fs";
import { tmpdir } from "node:os";
import { join, resolve, basename } from "node:path";
import { pathToFileURL } from "node:url";
import { chromium } from "playwright-core";

const root = resolve(import.meta.dirname, "../..");
const rrtrace = resolve(process.env.RRTRACE || join(root, "target/release/rrtrace"));
const recordings = (process.env.RECORDINGS ||
  "recordings/tutorial.mcap recordings/tutorial_rrt_star.mcap recordings/tutorial_rrt_connect.mcap")
  .split(/\s+/).filter(Boolean).map(p => resolve(root, p));
const work = mkdtempSync(join(tmpdir(), "rrtrace-html-"));

/// The tree as the events say it stands at iteration k.
function expected(events, k) {
  const parent = [], cost = [], tree = [], rejections = [];
  let rejected = 0, cells = 0;
  for (const e of events) {
    if (e.iteration > k) break;
    if (e.kind === "cell_expanded") cells++;
    if (e.kind === "node_added") { parent[e.node] = e.parent; cost[e.node] = e.cost; tree[e.node] = e.tree || 0; rejections[e.node] = 0; }
    else if (e.kind === "rewired") { parent[e.node] = e.new_parent; cost[e.node] = e.new_cost; }
    else if (e.kind === "costs_propagated") e.nodes.forEach((n, i) => { cost[n] = e.costs[i]; });
    else if (e.kind === "edge_rejected") { rejected++; rejections[e.from]++; }
  }
  const children = parent.map(() => 0);
  parent.forEach(p => { if (p !== null && p !== undefined) children[p]++; });
  return { nodes: parent.length, rejected, cells, parent, cost, tree, children, rejections };
}

/// Why the page's event `got` is not the recorded `want` (null: it is): `_xy` aside, the same
/// fields, integers equal and other numbers within 2^-20 of the value (or of 1).
function differs(got, want, path = "") {
  if (typeof want === "number" && typeof got === "number") {
    if (Number.isInteger(want) && Number.isInteger(got) && Math.abs(want) > 1) return got === want ? null : `${path}: ${got} for ${want}`;
    return Math.abs(got - want) <= Math.max(1, Math.abs(want)) / 1048576 ? null : `${path}: ${got} for ${want}`;
  }
  if (Array.isArray(want)) {
    if (!Array.isArray(got) || got.length !== want.length) return `${path}: ${JSON.stringify(got)} for ${JSON.stringify(want)}`;
    for (let k = 0; k < want.length; k++) { const d = differs(got[k], want[k], `${path}[${k}]`); if (d) return d; }
    return null;
  }
  if (want !== null && typeof want === "object") {
    if (got === null || typeof got !== "object") return `${path}: ${JSON.stringify(got)} for an object`;
    const keys = o => Object.keys(o).filter(k => k !== "_xy").sort().join(",");
    if (keys(got) !== keys(want)) return `${path}: fields ${keys(got)}, recorded ${keys(want)}`;
    for (const k of Object.keys(want)) { const d = differs(got[k], want[k], `${path}.${k}`); if (d) return d; }
    return null;
  }
  return got === want ? null : `${path}: ${JSON.stringify(got)} for ${JSON.stringify(want)}`;
}

// Pixels of the trees' colours (#3d85e0, #e8891c) or, for grid A*, of expanded cells, counted
// on the page's canvas with the path and the iteration's highlights hidden (they cover edges).
const treePixels = page => page.evaluate(() => {
  const p = window.rrtracePage;
  p.setLayer("path", false); p.setLayer("current", false);
  const c = document.getElementById("canvas"), d = c.getContext("2d").getImageData(0, 0, c.width, c.height).data;
  let n = 0;
  const near = (i, r, g, b) => Math.abs(d[i] - r) < 12 && Math.abs(d[i + 1] - g) < 12 && Math.abs(d[i + 2] - b) < 12;
  for (let i = 0; i < d.length; i += 4) if (near(i, 61, 133, 224) || near(i, 232, 137, 28) || near(i, 207, 224, 251)) n++;
  p.setLayer("path", true); p.setLayer("current", true);
  return n;
});

const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
  args: ["--no-sandbox", "--disable-gpu"],
});

for (const [index, recording] of recordings.entries()) {
  test(`the page of ${basename(recording)}`, async () => {
    const name = basename(recording, ".mcap");
    const html = join(work, `${name}.html`), jsonl = join(work, `${name}.jsonl`);
    const wrote = execFileSync(rrtrace, ["html", recording, "--out", html]).toString();
    execFileSync(rrtrace, ["convert", recording, "--events", jsonl]);
    const events = readFileSync(jsonl, "utf8").split("\n").filter(Boolean).slice(1).map(l => JSON.parse(l));
    console.log(`${name}: ${wrote.trim()}; ${events.length} events`);
    const page = await browser.newPage({ viewport: { width: 1400, height: 1000 } });
    const problems = [], requests = [];
    page.on("pageerror", e => problems.push(String(e)));
    page.on("console", m => { if (m.type() === "error") problems.push(m.text()); });
    page.on("request", r => requests.push(r.url()));
    const url = pathToFileURL(html).href;
    await page.goto(url);
    await page.waitForFunction(() => window.rrtracePage && (window.rrtracePage.ready || window.rrtracePage.error), null, { timeout: 60000 });
    assert.equal(await page.evaluate(() => window.rrtracePage.error), null);
    // Self-contained: the page asked for nothing but itself.
    assert.deepEqual(requests, [url]);

    // Every event as the page holds it is the recording's: the same fields, integers equal,
    // other numbers to single precision (a point robot's distances and costs are derived, to
    // a millionth).
    for (let from = 0; from < events.length; from += 20000) {
      const got = await page.evaluate(([a, b]) => window.rrtracePage.eventsAt(a, b), [from, from + 20000]);
      got.forEach((g, k) => {
        const why = differs(g, events[from + k]);
        assert.equal(why, null, `event ${from + k}: ${why}\npage:     ${JSON.stringify(g)}\nrecorded: ${JSON.stringify(events[from + k])}`);
      });
    }

    const last = await page.evaluate(() => window.rrtracePage.last);
    assert.equal(last, Math.max(...events.map(e => e.iteration)));
    assert.equal(await page.evaluate(() => window.rrtracePage.events), events.length);
    const a = Math.max(1, Math.floor(last / 10)), b = last;
    const seen = {};
    for (const k of [a, b]) {
      // Scrub with the slider, as a user would.
      await page.locator("#scrub").fill(String(k));
      const state = await page.evaluate(() => ({ iteration: window.rrtracePage.iteration, drawn: { ...window.rrtracePage.drawn } }));
      const want = expected(events, k);
      assert.equal(state.iteration, k);
      assert.equal(state.drawn.nodes, want.nodes, `nodes drawn at iteration ${k}`);
      assert.equal(state.drawn.rejected, want.rejected, `rejected edges drawn at iteration ${k}`);
      assert.equal(state.drawn.cells, want.cells, `expanded cells drawn at iteration ${k}`);
      if (k === b) {
        // rrtrace replan: every cycle and collision drawn at the last iteration.
        assert.equal(state.drawn.replan, events.filter(e => e.kind === "replan_cycle").length, "replanning cycles drawn");
        assert.equal(state.drawn.collisions, events.filter(e => e.kind === "robot_collided").length, "collisions drawn");
        // A run whose check was not certified: every segment the certified re-check rejects.
        const colliding = events.filter(e => e.kind === "path_checked").reduce((n, e) => n + e.colliding.length, 0);
        assert.equal(state.drawn.pathCollisions, colliding, "colliding path segments drawn");
      }
      const title = await page.locator("#events-title").textContent();
      assert.equal(title, `Events of iteration ${k} (${events.filter(e => e.iteration === k).length})`);
      seen[k] = { pixels: await treePixels(page), shot: await page.locator("#canvas").screenshot(), want };
    }
    // The later tree (or the set of expanded cells) is bigger on the canvas, as the events say.
    assert.ok(seen[b].want.nodes + seen[b].want.cells > seen[a].want.nodes + seen[a].want.cells);
    assert.ok(seen[b].pixels > seen[a].pixels, `tree pixels ${seen[a].pixels} at ${a}, ${seen[b].pixels} at ${b}`);
    assert.notDeepEqual(seen[a].shot, seen[b].shot);
    const want = seen[b].want;
    if (want.nodes === 0) {
      console.log(`${name}: iteration ${a}: ${seen[a].want.cells} cells; iteration ${b}: ${want.cells} cells, ${seen[b].pixels} cell pixels`);
      assert.deepEqual(problems, []);
      await page.close();
      return;
    }

    // Click a node with the most rejections (then children; a roadmap has no children), drawn
    // apart from the rest.
    const candidates = want.parent.map((_, id) => id).filter(id => want.tree[id] === 0)
      .sort((x, y) => want.rejections[y] - want.rejections[x] || want.children[y] - want.children[x]);
    const where = await page.evaluate(ids => ids.map(id => window.rrtracePage.screenOf(id)), want.parent.map((_, id) => id));
    const isolated = id => where.every((p, j) => j === id || Math.hypot(p.x - where[id].x, p.y - where[id].y) > 4);
    const id = candidates.find(isolated);
    assert.notEqual(id, undefined, "no isolated node to click");
    await page.mouse.click(where[id].x, where[id].y);
    const panel = await page.locator("#node").textContent();
    const selected = await page.evaluate(() => window.rrtracePage.selected);
    assert.equal(selected.node, id, panel);
    assert.match(panel, new RegExp(`^node ${id}\\b`));
    assert.match(panel, new RegExp(`parent     ${want.parent[id] === null ? "none \\(root\\)" : want.parent[id]}\\n`));
    // The page holds costs to single precision (and derives a point robot's, to a millionth):
    // the panel's four decimals may round the other way.
    const shownCost = Number(panel.match(/\ncost +(\S+)\n/)[1]);
    assert.ok(Math.abs(shownCost - want.cost[id]) <= 1e-4 + Math.max(1, Math.abs(want.cost[id])) / 1048576,
      `cost ${shownCost} for ${want.cost[id]}`);
    assert.match(panel, new RegExp(`children   ${want.children[id]}\\b`));
    assert.match(panel, new RegExp(`rejections ${want.rejections[id]}\\n`));
    console.log(`${name}: iteration ${a}: ${seen[a].want.nodes} nodes, ${seen[a].pixels} tree pixels; ` +
      `iteration ${b}: ${want.nodes} nodes, ${seen[b].pixels} tree pixels; clicked node ${id} ` +
      `(${want.children[id]} children, ${want.rejections[id]} rejections)`);

    // Zoom: the wheel over the clicked node zooms about it (the node stays under the cursor,
    // its distance to its parent grows by the zoom), a drag pans, a double click shows all.
    const parentId = want.parent[id];
    const spread = async () => page.evaluate(([i, j]) => {
      const p = window.rrtracePage, a = p.screenOf(i), b = j === null ? null : p.screenOf(j);
      return { a, d: b ? Math.hypot(a.x - b.x, a.y - b.y) : null, view: p.view() };
    }, [id, parentId]);
    // Aim at the node where it is drawn now, not where it was clicked.
    const before = await spread();
    assert.equal(before.view.zoom, 1);
    // Mouse events carry whole pixels: aim at the pixel nearest the node, and expect the node to
    // move away from that pixel by the zoom (it stays under the cursor to within a pixel's zoom).
    const at = { x: Math.round(before.a.x), y: Math.round(before.a.y) };
    await page.mouse.move(at.x, at.y);
    await page.mouse.wheel(0, -500);
    await page.waitForFunction(() => window.rrtracePage.view().zoom > 1);
    const zoomed = await spread();
    const aimed = { x: at.x + (before.a.x - at.x) * zoomed.view.zoom, y: at.y + (before.a.y - at.y) * zoomed.view.zoom };
    assert.ok(Math.hypot(zoomed.a.x - aimed.x, zoomed.a.y - aimed.y) < 0.5,
      `the node stays under the cursor: ${JSON.stringify(before.a)} -> ${JSON.stringify(zoomed.a)}, cursor at ${JSON.stringify(at)}, ` +
      `zoom ${zoomed.view.zoom} (clicked at ${JSON.stringify(where[id])})`);
    if (before.d !== null && before.d > 0) {
      assert.ok(Math.abs(zoomed.d / before.d - zoomed.view.zoom) < 0.02 * zoomed.view.zoom, `spacing ${before.d} -> ${zoomed.d} at zoom ${zoomed.view.zoom}`);
    }
    await page.mouse.down(); await page.mouse.move(at.x + 40, at.y + 30, { steps: 4 }); await page.mouse.up();
    const panned = await spread();
    assert.ok(Math.abs(panned.a.x - zoomed.a.x - 40) < 0.5 && Math.abs(panned.a.y - zoomed.a.y - 30) < 0.5,
      `a drag pans the view: ${JSON.stringify(zoomed.a)} -> ${JSON.stringify(panned.a)}`);
    assert.equal((await page.evaluate(() => window.rrtracePage.selected)).node, id, "a drag is not a click");
    await page.mouse.dblclick(at.x, at.y);
    assert.equal((await spread()).view.zoom, 1, "a double click shows the whole map again");
    const boxed = await page.evaluate(() => window.rrtracePage.zoomTo(...window.rrtracePage.zoomProbe));
    assert.ok(boxed.zoom >= 1.9, `zoomTo shows a quarter of the map: ${JSON.stringify(boxed)}`);
    await page.evaluate(() => { const p = window.rrtracePage; p.zoomTo(...p.fullView); });

    // Replaying the whole run and drawing it, from iteration 0, five times.
    const [ms, drawMs] = await page.evaluate(() => {
      const p = window.rrtracePage, t = [], d = [];
      for (let r = 0; r < 5; r++) { p.setIteration(0); const t0 = performance.now(); p.setIteration(p.last); t.push(performance.now() - t0); d.push(p.frameMs); }
      return [t.sort((x, y) => x - y)[2], d.sort((x, y) => x - y)[2]];
    });
    console.log(`${name}: ${statSync(html).size} bytes; from iteration 0 to the last (replay of ${events.length} events, ` +
      `panels and draw): ${ms.toFixed(1)} ms, of which the draw ${drawMs.toFixed(1)} ms (medians of 5)`);
    if (index === 0 && process.env.SCREENSHOT) writeFileSync(process.env.SCREENSHOT, await page.screenshot());
    assert.deepEqual(problems, []);
    await page.close();
  });
}

test("close the browser", async () => { await browser.close(); });
