// rrtrace's recording page: replays the recording's events up to the chosen iteration and draws
// the result on a canvas. Written by `rrtrace html`; no libraries, nothing fetched. Every text
// from the recording is set with textContent (the recording is untrusted input).
"use strict";

const COLORS = {
  obstacle: "#5a6170", goal: "rgba(245,160,90,0.45)", start: "#1fa344", tree: "#3d85e0",
  goalTree: "#e8891c", rejected: "rgba(220,40,40,0.35)", sample: "#e0b000", path: "#1ec34a",
  shortcut: "#18b8d0", pathCollides: "#bf00d9", current: "#8e3bd6", selected: "#d6249f", motionOk: "rgba(90,100,120,0.25)",
  motionBad: "rgba(220,40,40,0.6)", roadmap: "rgba(61,133,224,0.55)", cell: "rgba(120,170,240,0.35)",
  ellipse: "rgba(142,59,214,0.8)", pruned: "rgba(150,150,150,0.5)", current_bg: "rgba(142,59,214,0.15)",
  samplerReject: "rgba(115,115,128,0.8)", timed: "#bf1abf", moving: "140,89,38", robot: "#0d73d9",
  collision: "#f20d1a",
};

const LAYERS = [
  ["world", "obstacles", true], ["tree", "tree", true], ["rejected", "rejected edges", true],
  ["samples", "samples", false], ["motions", "motion checks", false], ["path", "path", true],
  ["current", "this iteration", true],
];

function $(id) { return document.getElementById(id); }

async function inflate(base64) {
  const raw = atob(base64.trim());
  const bytes = new Uint8Array(raw.length);
  for (let i = 0; i < raw.length; i++) bytes[i] = raw.charCodeAt(i);
  const stream = new Blob([bytes]).stream().pipeThrough(new DecompressionStream("gzip"));
  return await new Response(stream).text();
}

function xyOf(e, field) {
  // Robots whose states are not [x, y] carry their workspace points in `_xy`.
  if (e._xy !== undefined) return e._xy;
  return e[field];
}

function finitePoint(p) {
  return Array.isArray(p) && p.length >= 2 && Number.isFinite(p[0]) && Number.isFinite(p[1]);
}

class Model {
  constructor(events) {
    this.events = events;
    let nodes = 0;
    for (const e of events) if (e.kind === "node_added") nodes++;
    this.capacity = nodes;
    this.x = new Float64Array(nodes); this.y = new Float64Array(nodes);
    this.parent = new Int32Array(nodes); this.tree = new Uint8Array(nodes);
    this.cost = new Float64Array(nodes); this.addedAt = new Float64Array(nodes);
    this.pruned = new Uint8Array(nodes);
    this.last = 0;
    for (const e of events) if (Number.isFinite(e.iteration)) this.last = Math.max(this.last, e.iteration);
    // First event index of each iteration (events are in non-decreasing iteration order).
    this.iterations = events.map(e => e.iteration);
    this.reset();
  }
  reset() {
    this.pos = 0; this.iteration = -1; this.n = 0;
    this.parent.fill(-1); this.pruned.fill(0);
    this.rejected = []; this.samples = []; this.motions = []; this.roadmap = []; this.cells = [];
    this.path = []; this.shortcut = []; this.queryPaths = []; this.ellipse = null; this.best = null;
    this.start = null; this.goal = null; this.outcome = null;
    this.samplerRejects = []; this.lazyRemoved = []; this.timed = [];
    this.replan = []; this.collisions = []; this.replanEnd = null; this.pathChecks = []; this.queryByIndex = new Map();
  }
  apply(e) {
    switch (e.kind) {
      case "run_started": {
        const p = e._xy; if (p) { this.start = p[0]; this.goal = p[1]; } else { this.start = e.start; this.goal = e.goal; }
        break;
      }
      case "node_added": {
        const id = e.node;
        if (id !== this.n || id >= this.capacity) break; // the reader checked this; be safe anyway
        const p = xyOf(e, "state");
        this.x[id] = finitePoint(p) ? p[0] : NaN; this.y[id] = finitePoint(p) ? p[1] : NaN;
        this.parent[id] = e.parent === null || e.parent === undefined ? -1 : e.parent;
        this.tree[id] = e.tree || 0; this.cost[id] = e.cost; this.addedAt[id] = e.iteration;
        this.n++;
        break;
      }
      case "edge_rejected": this.rejected.push([e.from, xyOf(e, "to"), e.obstacle, e.iteration, e.tree || 0]); break;
      case "sample": this.samples.push([xyOf(e, "state"), e.goal_biased]); break;
      case "motion_checked": {
        const p = e._xy || [e.from, e.to];
        this.motions.push([p[0], p[1], e.valid]);
        break;
      }
      case "rewired":
        if (e.node < this.n) { this.parent[e.node] = e.new_parent; this.cost[e.node] = e.new_cost; }
        break;
      case "costs_propagated":
        for (let k = 0; k < e.nodes.length; k++) if (e.nodes[k] < this.n) this.cost[e.nodes[k]] = e.costs[k];
        break;
      case "nodes_pruned": for (const id of e.nodes) if (id < this.n) this.pruned[id] = 1; break;
      case "roadmap_edge": this.roadmap.push([e.a, e.b]); break;
      case "cell_expanded": this.cells.push(e.at); break;
      case "grid_built": this.cellSize = e.resolution; break;
      case "ellipse_changed": this.ellipse = e; break;
      case "best_cost": this.best = e.cost; break;
      case "goal_reached": this.best = this.best === null ? e.cost : this.best; break;
      case "query_result":
        if (e.found) { this.queryPaths.push(xyOf(e, "path")); this.queryByIndex.set(e.query, xyOf(e, "path") || []); }
        break;
      case "finished": this.path = xyOf(e, "path") || []; this.outcome = e.outcome; break;
      case "shortcut_finished": this.shortcut = xyOf(e, "path") || []; break;
      case "sampler_tries":
        for (const p of e.rejected || []) if (finitePoint(p) && p.length === 2) this.samplerRejects.push(p);
        break;
      case "lazy_edge": if (e.status === "removed") this.lazyRemoved.push([e.from, e.to]); break;
      case "timed_trajectory": this.timed = (e.positions || []).filter(finitePoint); break;
      case "replan_cycle": this.replan.push(e); break;
      case "robot_collided": if (finitePoint(e.robot)) this.collisions.push([e.robot, e.baseline]); break;
      case "replan_finished": this.replanEnd = e; break;
      case "path_checked": this.pathChecks.push(e); break;
    }
  }
  // Replays to iteration k: forward from where it stands, or from the start to go back.
  seek(k) {
    if (k < this.iteration) this.reset();
    while (this.pos < this.events.length && this.iterations[this.pos] <= k) this.apply(this.events[this.pos++]);
    this.iteration = k;
  }
  // Index range of iteration k's events.
  range(k) {
    let lo = 0, hi = this.iterations.length;
    while (lo < hi) { const m = (lo + hi) >> 1; if (this.iterations[m] < k) lo = m + 1; else hi = m; }
    let end = lo;
    while (end < this.iterations.length && this.iterations[end] === k) end++;
    return [lo, end];
  }
}

function rrtraceMain() {
  const page = window.rrtracePage = { ready: false, error: null };
  let meta;
  try {
    meta = JSON.parse($("rrtrace-meta").textContent);
  } catch (err) {
    $("error").textContent = "cannot read the page's data: " + err; page.error = String(err); return;
  }
  const h = meta.header, world = meta.world;
  document.title = `${h.planner} on ${h.map_name} · rrtrace`;
  $("title").textContent = `${h.planner} on ${h.map_name} (${h.space}), ${h.rng} seed ${h.seed}`;
  inflate($("rrtrace-events").textContent).then(text => {
    const events = [];
    for (const line of text.split("\n")) if (line) events.push(JSON.parse(line));
    start(page, meta, new Model(events));
  }).catch(err => { $("error").textContent = "cannot read the events: " + err; page.error = String(err); });
}

function start(page, meta, model) {
  const h = meta.header, world = meta.world;
  const canvas = $("canvas"), ctx = canvas.getContext("2d");
  const layers = {};
  for (const [key, label, on] of LAYERS) {
    const l = document.createElement("label");
    const box = document.createElement("input");
    box.type = "checkbox"; box.checked = on; box.id = "layer-" + key;
    box.addEventListener("change", () => { layers[key] = box.checked; draw(); });
    layers[key] = on;
    l.appendChild(box); l.appendChild(document.createTextNode(" " + label));
    $("layers").appendChild(l);
  }
  const scrub = $("scrub"), iterBox = $("iter");
  scrub.max = String(model.last); iterBox.max = String(model.last);
  let selected = -1, playing = false;

  // World to canvas: fit the bounds, y up, square units.
  const [lo, hi] = world.bounds;
  const margin = 12;
  let scale = 1, size = [800, 800];
  function layout() {
    // The largest square-unit view of the bounds that fits the stage's width and 80% of the
    // window's height.
    const availW = Math.max(320, Math.floor($("stage").clientWidth) - 2 || 800);
    const availH = Math.max(240, Math.round(window.innerHeight * 0.8));
    const fit = Math.min((availW - 2 * margin) / (hi[0] - lo[0]), (availH - 2 * margin) / (hi[1] - lo[1]));
    const cssWidth = Math.round((hi[0] - lo[0]) * fit + 2 * margin) || availW;
    const cssHeight = Math.round((hi[1] - lo[1]) * fit + 2 * margin) || availH;
    const dpr = window.devicePixelRatio || 1;
    canvas.width = Math.round(cssWidth * dpr); canvas.height = Math.round(cssHeight * dpr);
    canvas.style.width = cssWidth + "px"; canvas.style.height = cssHeight + "px";
    size = [cssWidth, cssHeight];
    fitted = Math.min((cssWidth - 2 * margin) / (hi[0] - lo[0]), (cssHeight - 2 * margin) / (hi[1] - lo[1]));
    scale = fitted * zoom;
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
  }
  // The view: `zoom` times the fitted scale, `pan` the world offset of the view's lower-left
  // corner from the bounds'. The mouse wheel zooms about the cursor, a drag pans, a double
  // click shows the whole map again.
  let zoom = 1, pan = [0, 0], fitted = 1;
  const sx = x => margin + (x - lo[0] - pan[0]) * scale;
  const sy = y => size[1] - margin - (y - lo[1] - pan[1]) * scale;
  const worldAt = (px, py) => [lo[0] + pan[0] + (px - margin) / scale, lo[1] + pan[1] + (size[1] - margin - py) / scale];
  function zoomAbout(px, py, factor) {
    const w = worldAt(px, py);
    zoom = Math.min(1e4, Math.max(1, zoom * factor));
    scale = fitted * zoom;
    pan = [w[0] - lo[0] - (px - margin) / scale, w[1] - lo[1] - (size[1] - margin - py) / scale];
    if (zoom === 1) pan = [0, 0];
  }
  function zoomTo(x0, y0, x1, y1) {
    zoom = Math.min(1e4, Math.max(1, Math.min((hi[0] - lo[0]) / (x1 - x0), (hi[1] - lo[1]) / (y1 - y0))));
    scale = fitted * zoom;
    pan = [x0 - lo[0], y0 - lo[1]];
  }

  function polyline(points, closed) {
    let first = true;
    for (const p of points) {
      if (!finitePoint(p)) continue;
      if (first) { ctx.moveTo(sx(p[0]), sy(p[1])); first = false; } else ctx.lineTo(sx(p[0]), sy(p[1]));
    }
    if (closed && !first) ctx.closePath();
  }

  function drawWorld() {
    ctx.fillStyle = "#fff"; ctx.fillRect(0, 0, size[0], size[1]);
    ctx.strokeStyle = "#999"; ctx.lineWidth = 1;
    ctx.strokeRect(sx(lo[0]), sy(hi[1]), (hi[0] - lo[0]) * scale, (hi[1] - lo[1]) * scale);
    if (!layers.world) return;
    ctx.fillStyle = COLORS.obstacle; ctx.strokeStyle = COLORS.obstacle;
    for (const o of world.obstacles) {
      ctx.beginPath();
      if (o.shape === "circle") { ctx.arc(sx(o.center[0]), sy(o.center[1]), o.radius * scale, 0, 2 * Math.PI); ctx.fill(); }
      else if (o.shape === "rect") { ctx.fillRect(sx(o.min[0]), sy(o.max[1]), (o.max[0] - o.min[0]) * scale, (o.max[1] - o.min[1]) * scale); }
      else if (o.shape === "polygon") { polyline(o.points, true); ctx.fill(); }
      else if (o.shape === "segment") { ctx.lineWidth = 3; polyline([o.a, o.b], false); ctx.stroke(); ctx.lineWidth = 1; }
    }
  }

  // What the last draw put on the canvas (for tests and the status line).
  const drawn = { nodes: 0, edges: 0, rejected: 0, samples: 0, motions: 0, cells: 0, path: 0, replan: 0, collisions: 0, pathCollisions: 0 };

  function draw() {
    const t0 = performance.now();
    drawWorld();
    const m = model;
    const startXY = m.start || world.start, goalXY = m.goal || world.goal;
    // Goal region.
    if (finitePoint(goalXY)) {
      ctx.fillStyle = COLORS.goal; ctx.beginPath();
      ctx.arc(sx(goalXY[0]), sy(goalXY[1]), Math.max(3, world.goal_tolerance * scale), 0, 2 * Math.PI); ctx.fill();
    }
    for (const [outline, color] of [[world.start_outline, COLORS.start], [world.goal_outline, COLORS.goalTree]]) {
      if (outline.length) { ctx.strokeStyle = color; ctx.lineWidth = 1.5; ctx.beginPath(); polyline(outline, world.outline_closed); ctx.stroke(); }
    }
    for (const k in drawn) drawn[k] = 0;
    if (layers.world && m.cells.length && m.cellSize) {
      ctx.fillStyle = COLORS.cell; const c = m.cellSize * scale;
      for (const p of m.cells) if (finitePoint(p)) { ctx.fillRect(sx(p[0]) - c / 2, sy(p[1]) - c / 2, c, c); drawn.cells++; }
    }
    if (layers.motions) {
      for (const [ok, color] of [[true, COLORS.motionOk], [false, COLORS.motionBad]]) {
        ctx.strokeStyle = color; ctx.lineWidth = 1; ctx.beginPath();
        for (const [a, b, valid] of m.motions) if (valid === ok && finitePoint(a) && finitePoint(b)) {
          ctx.moveTo(sx(a[0]), sy(a[1])); ctx.lineTo(sx(b[0]), sy(b[1])); drawn.motions++;
        }
        ctx.stroke();
      }
    }
    if (layers.rejected) {
      ctx.strokeStyle = COLORS.rejected; ctx.lineWidth = 1; ctx.beginPath();
      for (const [from, to] of m.rejected) {
        if (from >= m.n || !finitePoint(to) || !Number.isFinite(m.x[from])) continue;
        ctx.moveTo(sx(m.x[from]), sy(m.y[from])); ctx.lineTo(sx(to[0]), sy(to[1])); drawn.rejected++;
      }
      ctx.stroke();
    }
    if (layers.rejected && m.lazyRemoved.length) {
      // Lazy planners' edges found in collision when checked late.
      ctx.strokeStyle = COLORS.motionBad; ctx.lineWidth = 1.5; ctx.setLineDash([4, 3]); ctx.beginPath();
      for (const [a, b] of m.lazyRemoved) if (a < m.n && b < m.n) { ctx.moveTo(sx(m.x[a]), sy(m.y[a])); ctx.lineTo(sx(m.x[b]), sy(m.y[b])); }
      ctx.stroke(); ctx.setLineDash([]);
    }
    if (layers.samples && m.samplerRejects.length) {
      ctx.fillStyle = COLORS.samplerReject;
      for (const p of m.samplerRejects) ctx.fillRect(sx(p[0]) - 1, sy(p[1]) - 1, 2, 2);
    }
    if (layers.samples) {
      ctx.fillStyle = COLORS.sample;
      for (const [p] of m.samples) if (finitePoint(p)) { ctx.fillRect(sx(p[0]) - 1.5, sy(p[1]) - 1.5, 3, 3); drawn.samples++; }
    }
    if (layers.tree) {
      if (m.roadmap.length) {
        ctx.strokeStyle = COLORS.roadmap; ctx.lineWidth = 1; ctx.beginPath();
        for (const [a, b] of m.roadmap) if (a < m.n && b < m.n) {
          ctx.moveTo(sx(m.x[a]), sy(m.y[a])); ctx.lineTo(sx(m.x[b]), sy(m.y[b])); drawn.edges++;
        }
        ctx.stroke();
      }
      for (const tree of [0, 1]) {
        ctx.strokeStyle = tree ? COLORS.goalTree : COLORS.tree; ctx.lineWidth = 1.2; ctx.beginPath();
        for (let i = 0; i < m.n; i++) {
          const p = m.parent[i];
          if (m.tree[i] !== tree || p < 0 || m.pruned[i] || !Number.isFinite(m.x[i])) continue;
          ctx.moveTo(sx(m.x[p]), sy(m.y[p])); ctx.lineTo(sx(m.x[i]), sy(m.y[i])); drawn.edges++;
        }
        ctx.stroke();
      }
      // Nodes as small squares, one fill per colour (a style change per node costs more than
      // the drawing).
      const dot = m.n > 20000 ? 1 : 2;
      for (const [group, color] of [[0, COLORS.tree], [1, COLORS.goalTree], [2, COLORS.pruned]]) {
        ctx.fillStyle = color; ctx.beginPath();
        for (let i = 0; i < m.n; i++) {
          if ((m.pruned[i] ? 2 : m.tree[i]) !== group || !Number.isFinite(m.x[i])) continue;
          ctx.rect(sx(m.x[i]) - dot / 2, sy(m.y[i]) - dot / 2, dot, dot);
          drawn.nodes++;
        }
        ctx.fill();
      }
    }
    if (m.ellipse && layers.path) {
      const e = m.ellipse; ctx.strokeStyle = COLORS.ellipse; ctx.lineWidth = 1.2; ctx.beginPath();
      ctx.ellipse(sx(e.centre[0]), sy(e.centre[1]), e.axes[0] * scale, e.axes[1] * scale, -e.angle, 0, 2 * Math.PI);
      ctx.stroke();
    }
    if (layers.path) {
      for (const qp of m.queryPaths) { ctx.strokeStyle = COLORS.path; ctx.lineWidth = 2.5; ctx.beginPath(); polyline(qp, false); ctx.stroke(); }
      if (m.path.length >= 2) { ctx.strokeStyle = COLORS.path; ctx.lineWidth = 3.5; ctx.beginPath(); polyline(m.path, false); ctx.stroke(); drawn.path = m.path.length; }
      if (m.shortcut.length >= 2) { ctx.strokeStyle = COLORS.shortcut; ctx.lineWidth = 2.5; ctx.beginPath(); polyline(m.shortcut, false); ctx.stroke(); }
      if (m.timed.length >= 2) { ctx.strokeStyle = COLORS.timed; ctx.lineWidth = 1.8; ctx.beginPath(); polyline(m.timed, false); ctx.stroke(); }
      if (m.replan.length) drawReplanning(m);
      // Segments the certified re-check rejects (a run whose own check was not certified).
      drawn.pathCollisions = 0;
      for (const c of m.pathChecks) {
        const path = c.path === "shortcut" ? m.shortcut : c.path === "query" ? (m.queryByIndex.get(c.query) || []) : m.path;
        for (const s of c.colliding || []) {
          const a = path[s.segment], b = path[s.segment + 1];
          if (!finitePoint(a) || !finitePoint(b)) continue;
          ctx.strokeStyle = COLORS.pathCollides; ctx.lineWidth = 4; ctx.beginPath(); polyline([a, b], false); ctx.stroke();
          if (finitePoint(s.contact)) ring(s.contact, 7, COLORS.pathCollides, 2.5);
          drawn.pathCollisions++;
        }
      }
    }
    if (finitePoint(startXY)) { ctx.fillStyle = COLORS.start; ctx.beginPath(); ctx.arc(sx(startXY[0]), sy(startXY[1]), 6, 0, 2 * Math.PI); ctx.fill(); }
    if (layers.current) drawCurrent();
    if (selected >= 0 && selected < m.n) drawSelected(selected);
    page.frameMs = performance.now() - t0;
    $("status").textContent = `${m.n} nodes · ${drawn.rejected} rejected` + (m.best !== null ? ` · best ${m.best.toFixed(3)}` : "") +
      (m.iteration >= m.last && m.outcome ? ` · ${m.outcome}` : "") + ` · drawn in ${page.frameMs.toFixed(1)} ms`;
  }

  // rrtrace replan: the moving obstacles where each cycle saw them (faint: earlier), the
  // robot's way through the cycles, the stale checks' contacts and the collisions (rings: the
  // robot that never replans).
  function drawReplanning(m) {
    const n = m.replan.length, every = Math.max(1, Math.ceil(n / 48));
    ctx.lineWidth = 1.2;
    m.replan.forEach((c, k) => {
      if (k % every !== 0 && k + 1 !== n) return;
      ctx.strokeStyle = `rgba(${COLORS.moving},${(0.12 + 0.75 * (k + 1) / n).toFixed(3)})`;
      for (const pose of c.obstacles || []) {
        const o = world.obstacles[pose.obstacle], d = pose.offset;
        if (!o || !finitePoint(d)) continue;
        const t = p => [p[0] + d[0], p[1] + d[1]];
        ctx.beginPath();
        if (o.shape === "circle") ctx.arc(sx(o.center[0] + d[0]), sy(o.center[1] + d[1]), o.radius * scale, 0, 2 * Math.PI);
        else if (o.shape === "rect") ctx.rect(sx(o.min[0] + d[0]), sy(o.max[1] + d[1]), (o.max[0] - o.min[0]) * scale, (o.max[1] - o.min[1]) * scale);
        else if (o.shape === "polygon") polyline(o.points.map(t), true);
        else if (o.shape === "segment") polyline([t(o.a), t(o.b)], false);
        ctx.stroke();
      }
    });
    const way = m.replan.map(c => c.robot).filter(finitePoint);
    const last = m.replan[n - 1];
    if (m.replanEnd && m.replanEnd.reached && last.path && last.path.length) way.push(last.path[last.path.length - 1]);
    ctx.strokeStyle = COLORS.robot; ctx.lineWidth = 2.6; ctx.beginPath(); polyline(way, false); ctx.stroke();
    for (const c of m.replan) if (finitePoint(c.contact)) ring(c.contact, 3, COLORS.motionBad, 1.2);
    for (const [p, baseline] of m.collisions) {
      if (baseline) ring(p, 7, COLORS.collision, 2);
      else { ctx.fillStyle = COLORS.collision; ctx.beginPath(); ctx.arc(sx(p[0]), sy(p[1]), 5, 0, 2 * Math.PI); ctx.fill(); }
      drawn.collisions++;
    }
    drawn.replan = n;
  }

  function ring(p, r, color, width) {
    if (!finitePoint(p)) return;
    ctx.strokeStyle = color; ctx.lineWidth = width; ctx.beginPath(); ctx.arc(sx(p[0]), sy(p[1]), r, 0, 2 * Math.PI); ctx.stroke();
  }

  // The iteration's own steps: sample, nearest, steer, new node, rejection, rewires.
  function drawCurrent() {
    const m = model, [a, b] = m.range(m.iteration);
    for (let k = a; k < b; k++) {
      const e = m.events[k];
      if (e.kind === "sample") ring(xyOf(e, "state"), 4, COLORS.sample, 2);
      else if (e.kind === "nearest" && e.node < m.n) ring([m.x[e.node], m.y[e.node]], 6, COLORS.current, 1.5);
      else if (e.kind === "steer") ring(xyOf(e, "state"), 3, COLORS.current, 2);
      else if (e.kind === "node_added" && e.node < m.n) { ctx.fillStyle = COLORS.current; ctx.fillRect(sx(m.x[e.node]) - 3, sy(m.y[e.node]) - 3, 6, 6); }
      else if (e.kind === "edge_rejected" && e.from < m.n) {
        const to = xyOf(e, "to"); if (!finitePoint(to)) continue;
        ctx.strokeStyle = "#e01010"; ctx.lineWidth = 2.5; ctx.beginPath();
        ctx.moveTo(sx(m.x[e.from]), sy(m.y[e.from])); ctx.lineTo(sx(to[0]), sy(to[1])); ctx.stroke();
      } else if (e.kind === "rewired" && e.node < m.n) ring([m.x[e.node], m.y[e.node]], 5, "#e01010", 1.5);
    }
  }

  function drawSelected(id) {
    const m = model;
    ctx.strokeStyle = COLORS.selected; ctx.lineWidth = 2.5; ctx.beginPath();
    let at = id, guard = 0;
    ctx.moveTo(sx(m.x[at]), sy(m.y[at]));
    while (m.parent[at] >= 0 && guard++ < m.n) { at = m.parent[at]; ctx.lineTo(sx(m.x[at]), sy(m.y[at])); }
    ctx.stroke();
    ring([m.x[id], m.y[id]], 7, COLORS.selected, 2.5);
  }

  function fmt(x) { return Number.isFinite(x) ? (Math.round(x * 1e4) / 1e4).toString() : String(x); }

  // The node panel: what the recording says of node `id` at the current iteration.
  function describe(id) {
    const m = model;
    if (id < 0 || id >= m.n) return null;
    const children = [];
    for (let i = 0; i < m.n; i++) if (m.parent[i] === id) children.push(i);
    const rejections = m.rejected.filter(r => r[0] === id);
    let added = null, rewires = 0;
    for (let k = 0; k < m.pos; k++) {
      const e = m.events[k];
      if (e.kind === "node_added" && e.node === id) added = e;
      else if (e.kind === "rewired" && (e.node === id || e.new_parent === id)) rewires++;
    }
    return {
      node: id, tree: m.tree[id], state: added ? added.state : null, added_at: m.addedAt[id],
      parent: m.parent[id] >= 0 ? m.parent[id] : null, cost: m.cost[id], children,
      rejections: rejections.map(r => ({ iteration: r[3], to: r[1], obstacle: r[2] })), rewires,
      pruned: !!m.pruned[id],
    };
  }

  function showNode() {
    const d = describe(selected);
    page.selected = d;
    if (!d) { $("node").textContent = "No node selected."; return; }
    const lines = [
      `node ${d.node}` + (d.tree ? " (goal tree)" : "") + (d.pruned ? " (pruned)" : ""),
      `state      [${(d.state || []).map(fmt).join(", ")}]`,
      `added at   iteration ${d.added_at}`,
      `parent     ${d.parent === null ? "none (root)" : d.parent}`,
      `cost       ${fmt(d.cost)}`,
      `children   ${d.children.length}` + (d.children.length ? `: ${d.children.slice(0, 40).join(", ")}${d.children.length > 40 ? ", …" : ""}` : ""),
      `rejections ${d.rejections.length}`,
    ];
    for (const r of d.rejections.slice(0, 30)) {
      lines.push(`  it ${r.iteration} → [${(r.to || []).map(fmt).join(", ")}]` + (r.obstacle === null || r.obstacle === undefined ? "" : ` obstacle ${r.obstacle}`));
    }
    if (d.rejections.length > 30) lines.push(`  … ${d.rejections.length - 30} more`);
    lines.push(`rewires    ${d.rewires} (as the node or the new parent)`);
    $("node").textContent = lines.join("\n");
  }

  function showEvents() {
    const m = model, [a, b] = m.range(m.iteration);
    $("events-title").textContent = `Events of iteration ${m.iteration} (${b - a})`;
    const lines = [];
    for (let k = a; k < Math.min(b, a + 300); k++) {
      const { _xy, ...e } = m.events[k];
      lines.push(JSON.stringify(e));
    }
    if (b - a > 300) lines.push(`… ${b - a - 300} more`);
    $("events").textContent = lines.join("\n");
  }

  function setIteration(k) {
    k = Math.max(0, Math.min(model.last, Math.floor(Number(k) || 0)));
    model.seek(k);
    scrub.value = String(k); iterBox.value = String(k);
    page.iteration = k;
    draw(); showEvents(); showNode();
  }

  function nodeAt(clientX, clientY) {
    const r = canvas.getBoundingClientRect();
    const px = clientX - r.left, py = clientY - r.top;
    let best = -1, bestD = 10 * 10;
    for (let i = 0; i < model.n; i++) {
      const dx = sx(model.x[i]) - px, dy = sy(model.y[i]) - py, d = dx * dx + dy * dy;
      if (d < bestD) { bestD = d; best = i; }
    }
    return best;
  }

  let dragFrom = null, dragged = false;
  canvas.addEventListener("click", ev => {
    if (dragged) { dragged = false; return; }
    selected = nodeAt(ev.clientX, ev.clientY); draw(); showNode();
  });
  canvas.addEventListener("wheel", ev => {
    ev.preventDefault();
    const r = canvas.getBoundingClientRect();
    zoomAbout(ev.clientX - r.left, ev.clientY - r.top, Math.exp(-ev.deltaY / 500));
    draw();
  }, { passive: false });
  canvas.addEventListener("mousedown", ev => { dragFrom = [ev.clientX, ev.clientY]; dragged = false; });
  window.addEventListener("mousemove", ev => {
    if (!dragFrom || zoom === 1) return;
    const d = [ev.clientX - dragFrom[0], ev.clientY - dragFrom[1]];
    if (Math.hypot(d[0], d[1]) < 3 && !dragged) return;
    dragged = true;
    pan = [pan[0] - d[0] / scale, pan[1] + d[1] / scale];
    dragFrom = [ev.clientX, ev.clientY];
    draw();
  });
  window.addEventListener("mouseup", () => { dragFrom = null; });
  canvas.addEventListener("dblclick", () => { zoom = 1; pan = [0, 0]; scale = fitted; draw(); });
  scrub.addEventListener("input", () => setIteration(scrub.value));
  iterBox.addEventListener("change", () => setIteration(iterBox.value));
  $("play").addEventListener("click", () => {
    playing = !playing; $("play").textContent = playing ? "Pause" : "Play";
    if (playing && model.iteration >= model.last) setIteration(0);
    if (playing) requestAnimationFrame(tick);
  });
  function tick() {
    if (!playing) return;
    const step = Number($("speed").value) || 1;
    setIteration(model.iteration + step);
    if (model.iteration >= model.last) { playing = false; $("play").textContent = "Play"; return; }
    requestAnimationFrame(tick);
  }
  window.addEventListener("resize", () => { layout(); draw(); });
  // The stage can change width without the window changing (a scrollbar, the side panel's
  // content): fit again, keeping the zoom and the world point at the view's corner.
  if (typeof ResizeObserver === "function") {
    let stageWidth = $("stage").clientWidth;
    new ResizeObserver(() => {
      const w = $("stage").clientWidth;
      if (w !== stageWidth) { stageWidth = w; layout(); draw(); }
    }).observe($("stage"));
  }

  const outcome = model.events.find(e => e.kind === "finished");
  // A solved run whose path the certified re-check rejects is `path_collides`, not solved.
  if (outcome && model.events.some(e => e.kind === "path_checked" && (e.colliding || []).length > 0)) {
    outcome.outcome = `path_collides (the planner reported ${outcome.outcome})`;
  }
  $("subtitle").textContent = `${meta.source} · map ${h.map_name} · ${model.events.length} events · ` +
    `${model.capacity} nodes · iterations 0–${model.last}` + (outcome ? ` · ${outcome.outcome}` : " · no finished event (run cut short)") +
    ` · rrtrace ${h.rrtrace_version}, format ${h.format_version}`;

  Object.assign(page, {
    last: model.last, events: model.events.length, drawn, setIteration,
    select(id) { selected = id; draw(); showNode(); return page.selected; },
    // The view: zoom to a rectangle of the world, and what is shown now.
    zoomTo(x0, y0, x1, y1) { zoomTo(x0, y0, x1, y1); draw(); return page.view(); },
    view() { return { zoom, lo: worldAt(margin, size[1] - margin), hi: worldAt(size[0] - margin, margin) }; },
    // The whole map, and its lower-left quarter (for trying zoomTo).
    fullView: [lo[0], lo[1], hi[0], hi[1]],
    zoomProbe: [lo[0], lo[1], (lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2],
    // Where node `id` is drawn, in the page's CSS pixels (for clicking it).
    screenOf(id) {
      const r = canvas.getBoundingClientRect();
      return id < model.n ? { x: r.left + sx(model.x[id]), y: r.top + sy(model.y[id]) } : null;
    },
    setLayer(key, on) { const box = $("layer-" + key); if (box) { box.checked = on; layers[key] = on; draw(); } },
  });
  layout();
  if (Array.isArray(meta.initial_view)) { const [a, b] = meta.initial_view; zoomTo(a[0], a[1], b[0], b[1]); }
  const initial = meta.initial_iteration;
  setIteration(Number.isFinite(initial) ? initial : model.last);
  page.ready = true;
}
