// Opens fresh .rrd recordings in Rerun's own web viewer (`rerun --serve-web`, the viewer the
// rerun-sdk wheel ships) in Debian's headless Chromium, drawing WebGL without a GPU through
// SwiftShader, and checks that each screenshot holds the tree's colour: pixels, not file size
// (the viewer's welcome screen is as large as a drawn recording).
//
// Usage (from .ci/run):
//   RERUN=venv/bin/rerun RRDS="a.rrd b.rrd" SHOTS=dir node rerun_viewer.mjs
// Environment: RERUN (the rerun binary), RRDS (recordings), SHOTS (where screenshots go),
// CHROMIUM (default /usr/bin/chromium). Exit 0 when every recording shows its tree.

import { chromium } from "playwright-core";
import { spawn } from "node:child_process";
import { basename, join } from "node:path";
import { writeFileSync } from "node:fs";

const rerun = process.env.RERUN || "rerun";
const rrds = (process.env.RRDS || "").split(/\s+/).filter(Boolean);
const shots = process.env.SHOTS || ".";
// palette::TREE is [64, 140, 242] (the .rrd draws the tree in it): a pixel is the tree's when
// its blue is at least 60 above its red, 30 above its green, and at least 150.
const TREE = [60, 30, 150];

// The World view (left of the plots, under the tab bar, above the timeline, in a 1280 x 800
// window with rrtrace's default blueprint) holds no such pixel until the tree is drawn: the
// welcome screen and a viewer still loading give 0; the smallest tree here (the car's, thin
// trajectories) gives about 100.
const MIN_PIXELS = 60;

const sleep = ms => new Promise(r => setTimeout(r, ms));

/// Pixels of `png` of the tree's blue (`rgb`: the margins below) inside `box` ([x0, y0, x1, y1]: the
/// viewer's central view, between its side panels and above its timeline), counted in a 2D
/// canvas of `page`.
async function countColour(page, png, rgb, box) {
  return page.evaluate(async ([b64, rgb, box]) => {
    const img = new Image();
    img.src = "data:image/png;base64," + b64;
    await img.decode();
    const c = document.createElement("canvas");
    c.width = img.width; c.height = img.height;
    const ctx = c.getContext("2d");
    ctx.drawImage(img, 0, 0);
    const d = ctx.getImageData(0, 0, c.width, c.height).data;
    let n = 0;
    for (let y = box[1]; y < Math.min(box[3], c.height); y++) {
      for (let x = box[0]; x < Math.min(box[2], c.width); x++) {
        const i = 4 * (y * c.width + x);
        // The tree's blue, or its thin lines' blend with the white ground: blue well above red
        // and green, as the tree colour is (the viewer's own UI blues sit outside the box).
        if (d[i + 2] - d[i] >= rgb[0] && d[i + 2] - d[i + 1] >= rgb[1] && d[i + 2] >= rgb[2]) n++;
      }
    }
    return n;
  }, [png.toString("base64"), rgb, box]);
}

const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
  args: ["--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--ignore-gpu-blocklist"],
});
let failed = 0;
for (const [k, rrd] of rrds.entries()) {
  const web = 19870 + 2 * k, grpc = web + 1;
  // In a process group of its own: PyPI's `rerun` is a wrapper that starts the viewer as its
  // child, and killing the wrapper alone would leave the server running.
  const server = spawn(rerun, ["--serve-web", "--web-viewer-port", String(web), "--port", String(grpc), rrd], {
    stdio: ["ignore", "ignore", "pipe"],
    detached: true,
  });
  let log = "";
  server.stderr.on("data", d => { log += d; });
  try {
    // The server is up once it says where the viewer is.
    for (let t = 0; t < 100 && !log.includes("Hosting a web-viewer"); t++) await sleep(200);
    const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
    const url = `http://127.0.0.1:${web}/?url=${encodeURIComponent(`rerun+http://127.0.0.1:${grpc}/proxy`)}`;
    await page.goto(url);
    // The viewer loads its wasm, connects and draws: poll the screenshot for the tree's colour.
    let shot = null, tree = 0;
    for (let t = 0; t < 45 && tree < MIN_PIXELS; t++) {
      await sleep(2000);
      shot = await page.screenshot();
      tree = await countColour(page, shot, TREE, [210, 50, 700, 590]);
    }
    const name = basename(rrd, ".rrd");
    writeFileSync(join(shots, `${name}.png`), shot);
    const ok = tree >= MIN_PIXELS;
    console.log(`${ok ? "ok" : "FAILED"} ${name}: ${tree} pixels of the tree's colour in Rerun's web viewer (${join(shots, name + ".png")})`);
    if (!ok) failed++;
    await page.close();
  } finally {
    try {
      process.kill(-server.pid, "SIGKILL");
    } catch {
      server.kill("SIGKILL");
    }
  }
}
await browser.close();
if (rrds.length === 0) { console.log("no recordings given (RRDS)"); failed++; }
process.exit(failed ? 1 : 0);
