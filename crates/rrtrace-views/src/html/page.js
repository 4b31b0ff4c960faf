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
  const text = base64.trim();
  let bytes;
  if (typeof Uint8Array.fromBase64 === "function") bytes = Uint8Array.fromBase64(text);
  else {
    const raw = atob(text);
    bytes = new Uint8Array(raw.length);
    for (let i = 0; i < raw.length; i++) bytes[i] = raw.charCodeAt(i);
  }
  // Read chunk by chunk and joined here: Chromium 156's `Response.arrayBuffer()` of a 40 MB
  // inflated stream was seen to come back short and zeroed.
  const reader = new Blob([bytes]).stream().pipeThrough(new DecompressionStream("gzip")).getReader();
  const chunks = [];
  let total = 0;
  for (;;) {
    const { done, value } = await reader.read();
    if (done) break;
    chunks.push(value); total += value.length;
  }
  const out = new Uint8Array(total);
  let at = 0;
  for (const c of chunks) { out.set(c, at); at += c.length; }
  return out;
}

function xyOf(e, field) {
  // Robots whose states are not [x, y] carry their workspace points in `_xy`.
  if (e._xy !== undefined) return e._xy;
  return e[field];
}

function finitePoint(p) {
  return Array.isArray(p) && p.length >= 2 && Number.isFinite(p[0]) && Number.isFinite(p[1]);
}

// The packed event stream (crates/rrtrace-views/src/html/columns.rs): blocks of a kind byte
// and an iteration step per event, LEB128 integers, f32 floats in four byte planes and JSON
// lines. Five kinds are packed; the rest (and any packed kind with an odd state) are lines.
const JSON_LINE = 0x80, FIRST = 1, SECOND = 2, THIRD = 4, FOURTH = 8, DERIVED = 16, TREE_SHIFT = 5;

// The LEB128 integers in bytes[from, to), as numbers (exact below 2^53).
function varints(bytes, from, to) {
  let n = 0;
  for (let k = from; k < to; k++) if (bytes[k] < 0x80) n++;
  const out = new Float64Array(n);
  let v = 0, scale = 1, j = 0;
  for (let k = from; k < to; k++) {
    const x = bytes[k];
    if (x < 0x80) { out[j++] = v + x * scale; v = 0; scale = 1; } else { v += (x & 0x7f) * scale; scale *= 128; }
  }
  if (scale !== 1) throw new Error("page events: an integer cut short");
  return out;
}

class Events {
  constructor(bytes, columns) {
    if (!columns || columns.format !== "rrtrace-page-columns-1") throw new Error("an event stream this page cannot read");
    const names = columns.kinds, dim = columns.dim, projected = !!columns.projected;
    this.names = names; this.dim = dim; this.projected = projected; this.shift = projected ? dim : 0;
    const K = this.K = {};
    for (const k of ["sample", "nearest", "steer", "node_added", "edge_rejected"]) K[k] = names.indexOf(k);
    const view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
    // First pass: the blocks, and how many events of each kind there are.
    const blocks = [], perKind = new Float64Array(256);
    let total = 0, floats = 0;
    for (let at = 0; at < bytes.length;) {
      if (at + 20 > bytes.length) throw new Error(`page events cut short at byte ${at}`);
      const w = k => view.getUint32(at + 4 * k, true);
      const b = { n: w(0), steps: w(1), ints: w(2), floats: w(3), lines: w(4), kinds: at + 20 };
      b.stepsAt = b.kinds + b.n; b.intsAt = b.stepsAt + b.steps; b.floatsAt = b.intsAt + b.ints;
      b.linesAt = b.floatsAt + 4 * b.floats; b.end = b.linesAt + b.lines;
      if (b.end > bytes.length) throw new Error(`page events: a block at byte ${at} runs past the end`);
      for (let k = b.kinds; k < b.stepsAt; k++) perKind[bytes[k]]++;
      total += b.n; floats += b.floats; blocks.push(b); at = b.end;
    }
    const count = k => perKind[K[k]] || 0;
    this.n = total;
    this.kind = new Uint8Array(total); this.iter = new Float64Array(total); this.slot = new Uint32Array(total);
    const F = this.F = new Float32Array(floats), F8 = new Uint8Array(F.buffer);
    const c = this.cols = {
      sample: { state: new Int32Array(count("sample")), flags: new Uint16Array(count("sample")) },
      nearest: { node: new Uint32Array(count("nearest")), flags: new Uint16Array(count("nearest")), distance: new Float64Array(count("nearest")) },
      steer: { from: new Uint32Array(count("steer")), state: new Int32Array(count("steer")), flags: new Uint16Array(count("steer")) },
      node_added: { node: new Uint32Array(count("node_added")), parent: new Uint32Array(count("node_added")),
        state: new Int32Array(count("node_added")), cost: new Float64Array(count("node_added")), flags: new Uint16Array(count("node_added")) },
      edge_rejected: { from: new Uint32Array(count("edge_rejected")), obstacle: new Uint32Array(count("edge_rejected")),
        to: new Int32Array(count("edge_rejected")), contact: new Int32Array(count("edge_rejected")), flags: new Uint16Array(count("edge_rejected")) },
    };
    this.nodeEvents = count("node_added") + (perKind[K.node_added | JSON_LINE] || 0);
    this.cold = []; this.coldAt = [];
    const used = { sample: 0, nearest: 0, steer: 0, node_added: 0, edge_rejected: 0 };
    // What an event may refer to instead of repeating it (as the writer's `Context`).
    let iteration = 0, sampleAt = -1, nearest = -1, steerFrom = -1, steerAt = -1, nextNode = 0;
    // A point robot's distances and costs are derived from the points the page holds.
    const derive = dim === 2 && !projected;
    const dx = new Float64Array(derive ? count("node_added") : 0), dy = new Float64Array(dx.length), dcost = new Float64Array(dx.length);
    let derivedNodes = 0;
    const decoder = new TextDecoder();
    const kindOf = this.kind, iterOf = this.iter, slotOf = this.slot;
    const KS = K.sample, KN = K.nearest, KT = K.steer, KA = K.node_added, KR = K.edge_rejected;
    const stateLen = dim + (projected ? 2 : 0);
    const fail = what => { throw new Error("page events: " + what); };
    let i = 0, fbase = 0;
    for (const b of blocks) {
      // The block's floats: byte plane p of float k is at floatsAt + p * floats + k.
      for (let p = 0; p < 4; p++) {
        const from = b.floatsAt + p * b.floats;
        for (let k = 0, o = 4 * fbase + p; k < b.floats; k++, o += 4) F8[o] = bytes[from + k];
      }
      // Its iteration steps and integers, read in one pass each (no closures in the loop
      // below: V8 keeps variables a closure shares in a slower place).
      const steps = varints(bytes, b.stepsAt, b.intsAt), I = varints(bytes, b.intsAt, b.floatsAt);
      if (steps.length !== b.n) fail("iteration steps that do not match the events");
      let ip = 0, fo = fbase, ln = b.linesAt;
      const fend = fbase + b.floats, ni = I.length;
      for (let e = 0; e < b.n; e++, i++) {
        const kb = bytes[b.kinds + e], s = steps[e];
        iteration = s % 2 === 0 ? iteration + s / 2 : iteration - (s + 1) / 2;
        kindOf[i] = kb; iterOf[i] = iteration;
        if (kb & JSON_LINE) {
          let end = ln;
          while (end < b.end && bytes[end] !== 10) end++;
          const obj = JSON.parse(decoder.decode(bytes.subarray(ln, end)));
          ln = end + 1;
          slotOf[i] = this.cold.length; this.cold.push(obj); this.coldAt.push(i);
          continue;
        }
        // Every packed event starts with an integer (its flags, or a nearest node's id); the
        // integer reads are checked after the event, the float reads at the block's end.
        if (ip >= ni) fail("integers cut short");
        if (kb === KS) {
          const j = slotOf[i] = used.sample++;
          c.sample.flags[j] = I[ip++]; c.sample.state[j] = sampleAt = fo; fo += stateLen;
        } else if (kb === KN) {
          const j = slotOf[i] = used.nearest++;
          const node = c.nearest.node[j] = nearest = I[ip++], flags = c.nearest.flags[j] = I[ip++];
          if (flags & DERIVED) {
            if (!derive || sampleAt < 0 || !(node < derivedNodes)) fail("a distance it cannot derive");
            const u = F[sampleAt] - dx[node], v = F[sampleAt + 1] - dy[node];
            c.nearest.distance[j] = Math.sqrt(u * u + v * v);
          } else c.nearest.distance[j] = F[fo++];
        } else if (kb === KT) {
          const j = slotOf[i] = used.steer++;
          const flags = c.steer.flags[j] = I[ip++];
          if (!(flags & SECOND)) steerFrom = I[ip++];
          else if (nearest < 0) fail("a steer from no nearest node");
          else steerFrom = nearest;
          c.steer.from[j] = steerFrom;
          if (flags & THIRD) { if (sampleAt < 0) fail("a steer to no sample"); steerAt = sampleAt; }
          else { steerAt = fo; fo += stateLen; }
          c.steer.state[j] = steerAt;
        } else if (kb === KA) {
          const j = slotOf[i] = used.node_added++, a = c.node_added;
          const flags = a.flags[j] = I[ip++];
          const node = flags & THIRD ? nextNode : I[ip++];
          a.node[j] = node;
          let parent = -1;
          if (flags & FIRST) {
            if (flags & SECOND) { if (steerFrom < 0) fail("a parent from no steer"); parent = steerFrom; }
            else parent = I[ip++];
            a.parent[j] = parent;
          }
          let at;
          if (flags & FOURTH) { if (steerAt < 0) fail("a node at no steer"); at = steerAt; }
          else { at = fo; fo += stateLen; }
          a.state[j] = at;
          let cost;
          if (flags & DERIVED) {
            if (!derive || parent < 0 || !(parent < derivedNodes)) fail("a cost it cannot derive");
            const u = F[at] - dx[parent], v = F[at + 1] - dy[parent];
            cost = dcost[parent] + Math.sqrt(u * u + v * v);
          } else cost = F[fo++];
          a.cost[j] = cost;
          if (derive && node === derivedNodes && derivedNodes < dx.length) {
            dx[node] = F[at]; dy[node] = F[at + 1]; dcost[node] = cost; derivedNodes++;
          }
          nextNode = node + 1;
        } else if (kb === KR) {
          const j = slotOf[i] = used.edge_rejected++, r = c.edge_rejected;
          const flags = r.flags[j] = I[ip++];
          if (flags & FIRST) { if (steerFrom < 0) fail("a rejection from no steer"); r.from[j] = steerFrom; }
          else r.from[j] = I[ip++];
          if (flags & THIRD) r.obstacle[j] = I[ip++];
          if (flags & SECOND) { if (steerAt < 0) fail("a rejection at no steer"); r.to[j] = steerAt; }
          else { r.to[j] = fo; fo += stateLen; }
          if (flags & FOURTH) { r.contact[j] = fo; fo += 2; } else r.contact[j] = -1;
        } else fail(`a packed event of kind ${kb}`);
        if (ip > ni) fail("integers cut short");
      }
      if (ip !== ni || fo !== fend) fail(fo > fend ? "floats cut short" : "a block longer than its events");
      fbase = fend;
    }
  }
  name(i) { return this.names[this.kind[i] & ~JSON_LINE] || "unknown"; }
  // The event's JSON object for a JSON line, or null for a packed event.
  coldEvent(i) { return this.kind[i] & JSON_LINE ? this.cold[this.slot[i]] : null; }
  // Offset in F of a packed event's workspace point (its state's, or for a rejection its
  // `to`'s), or -1.
  pointAt(i) {
    const kb = this.kind[i], j = this.slot[i], K = this.K, c = this.cols;
    let at = -1;
    if (kb === K.sample) at = c.sample.state[j];
    else if (kb === K.steer) at = c.steer.state[j];
    else if (kb === K.node_added) at = c.node_added.state[j];
    else if (kb === K.edge_rejected) at = c.edge_rejected.to[j];
    return at < 0 ? -1 : at + this.shift;
  }
  // The event's workspace point as [x, y] (packed or not), or null.
  point(i) {
    const e = this.coldEvent(i);
    if (e) {
      const field = e.kind === "edge_rejected" ? "to" : "state";
      const p = xyOf(e, field);
      return finitePoint(p) ? p : null;
    }
    const at = this.pointAt(i);
    return at < 0 ? null : [this.F[at], this.F[at + 1]];
  }
  // The event as the recording's JSON (with `_xy` where the robot's states are not points);
  // packed numbers are single precision.
  object(i) {
    const cold = this.coldEvent(i);
    if (cold) return cold;
    const kb = this.kind[i], j = this.slot[i], K = this.K, c = this.cols, F = this.F;
    const vec = at => Array.from(F.subarray(at, at + this.dim));
    const e = { kind: this.name(i), iteration: this.iter[i] };
    let at = -1, flags = 0;
    if (kb === K.sample) {
      flags = c.sample.flags[j]; at = c.sample.state[j];
      Object.assign(e, { state: vec(at), goal_biased: !!(flags & FIRST) });
    } else if (kb === K.nearest) {
      flags = c.nearest.flags[j];
      Object.assign(e, { node: c.nearest.node[j], distance: c.nearest.distance[j] });
    } else if (kb === K.steer) {
      flags = c.steer.flags[j]; at = c.steer.state[j];
      Object.assign(e, { from: c.steer.from[j], state: vec(at), truncated: !!(flags & FIRST) });
    } else if (kb === K.node_added) {
      const a = c.node_added; flags = a.flags[j]; at = a.state[j];
      Object.assign(e, { node: a.node[j], parent: flags & FIRST ? a.parent[j] : null, state: vec(at), cost: a.cost[j] });
    } else if (kb === K.edge_rejected) {
      const r = c.edge_rejected; flags = r.flags[j]; at = r.to[j];
      const k = r.contact[j];
      Object.assign(e, { from: r.from[j], to: vec(at), obstacle: flags & THIRD ? r.obstacle[j] : null, contact: k < 0 ? null : [F[k], F[k + 1]] });
    }
    if (flags >> TREE_SHIFT) e.tree = flags >> TREE_SHIFT;
    if (this.projected && at >= 0) e._xy = [F[at + this.dim], F[at + this.dim + 1]];
    return e;
  }
}

class Model {
  constructor(events) {
    this.events = events;
    const nodes = events.nodeEvents;
    this.capacity = nodes;
    this.x = new Float64Array(nodes); this.y = new Float64Array(nodes);
    this.parent = new Int32Array(nodes); this.tree = new Uint8Array(nodes);
    this.cost = new Float64Array(nodes); this.addedAt = new Float64Array(nodes);
    this.pruned = new Uint8Array(nodes); this.nodeEvent = new Int32Array(nodes);
    this.last = 0;
    for (let i = 0; i < events.n; i++) if (events.iter[i] > this.last) this.last = events.iter[i];
    // Events are in non-decreasing iteration order.
    this.iterations = events.iter;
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
  // Adds node `id` at (x, y) from event i.
  addNode(i, id, x, y, parent, tree, cost) {
    if (id !== this.n || id >= this.capacity) return; // the reader checked this; be safe anyway
    const ok = Number.isFinite(x) && Number.isFinite(y);
    this.x[id] = ok ? x : NaN; this.y[id] = ok ? y : NaN;
    this.parent[id] = parent; this.tree[id] = tree; this.cost[id] = cost;
    this.addedAt[id] = this.events.iter[i]; this.nodeEvent[id] = i;
    this.n++;
  }
  // Applies event i: packed kinds from their columns, the rest from their JSON.
  apply(i) {
    const ev = this.events, kb = ev.kind[i], K = ev.K;
    if (kb & JSON_LINE) { this.applyObject(i, ev.cold[ev.slot[i]]); return; }
    if (kb === K.node_added) {
      const a = ev.cols.node_added, j = ev.slot[i], flags = a.flags[j], at = a.state[j] + ev.shift;
      this.addNode(i, a.node[j], ev.F[at], ev.F[at + 1], flags & FIRST ? a.parent[j] : -1, flags >> TREE_SHIFT, a.cost[j]);
    } else if (kb === K.edge_rejected) this.rejected.push(i);
    else if (kb === K.sample) this.samples.push(i);
  }
  applyObject(i, e) {
    switch (e.kind) {
      case "run_started": {
        const p = e._xy; if (p) { this.start = p[0]; this.goal = p[1]; } else { this.start = e.start; this.goal = e.goal; }
        break;
      }
      case "node_added": {
        const p = xyOf(e, "state"), ok = finitePoint(p);
        this.addNode(i, e.node, ok ? p[0] : NaN, ok ? p[1] : NaN, e.parent === null || e.parent === undefined ? -1 : e.parent, e.tree || 0, e.cost);
        break;
      }
      case "edge_rejected": this.rejected.push(i); break;
      case "sample": this.samples.push(i); break;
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
  // A rejection's node (event i).
  rejectedFrom(i) {
    const ev = this.events, e = ev.coldEvent(i);
    return e ? e.from : ev.cols.edge_rejected.from[ev.slot[i]];
  }
  // Replays to iteration k: forward from where it stands, or from the start to go back.
  seek(k) {
    if (k < this.iteration) this.reset();
    const n = this.events.n;
    while (this.pos < n && this.iterations[this.pos] <= k) this.apply(this.pos++);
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
  // How long each step of opening the page took, in ms (the status line shows the total).
  const t0 = performance.now(), loading = page.loading = {};
  inflate($("rrtrace-events").textContent).then(bytes => {
    const t1 = performance.now();
    const events = new Events(bytes, meta.columns);
    const t2 = performance.now();
    const model = new Model(events);
    Object.assign(loading, { inflate: t1 - t0, decode: t2 - t1, model: performance.now() - t2 });
    start(page, meta, model);
    Object.assign(loading, { first_view: performance.now() - t0 - loading.inflate - loading.decode - loading.model,
      total: performance.now() - t0, script_started: t0, since_navigation: performance.now() });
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
      const ev = m.events, F = ev.F;
      for (const i of m.rejected) {
        const from = m.rejectedFrom(i);
        if (!(from < m.n) || !Number.isFinite(m.x[from])) continue;
        let tx, ty;
        const at = ev.pointAt(i);
        if (at >= 0) { tx = F[at]; ty = F[at + 1]; } else { const to = ev.point(i); if (!to) continue; [tx, ty] = to; }
        if (!Number.isFinite(tx) || !Number.isFinite(ty)) continue;
        ctx.moveTo(sx(m.x[from]), sy(m.y[from])); ctx.lineTo(sx(tx), sy(ty)); drawn.rejected++;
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
      for (const i of m.samples) {
        const p = m.events.point(i);
        if (finitePoint(p)) { ctx.fillRect(sx(p[0]) - 1.5, sy(p[1]) - 1.5, 3, 3); drawn.samples++; }
      }
    }
    if (layers.tree) {
      if (m.roadmap.length) {
        ctx.strokeStyle = COLORS.roadmap; ctx.lineWidth = 1; ctx.beginPath();
        for (const [a, b] of m.roadmap) if (a < m.n && b < m.n) {
          ctx.moveTo(sx(m.x[a]), sy(m.y[a])); ctx.lineTo(sx(m.x[b]), sy(m.y[b])); drawn.edges++;
        }
        ctx.stroke();
      }
      // Stroked and filled in batches: Chromium rasterises one path of a million segments
      // far more slowly than a few hundred paths of a few thousand. What lies outside the
      // view is left out (and still counted as drawn: it is in the picture, off the canvas).
      const BATCH = 1024, [vw, vh] = size;
      const off = (ax, ay, bx, by) => (ax < 0 && bx < 0) || (ax > vw && bx > vw) || (ay < 0 && by < 0) || (ay > vh && by > vh);
      for (const tree of [0, 1]) {
        ctx.strokeStyle = tree ? COLORS.goalTree : COLORS.tree; ctx.lineWidth = 1.2; ctx.beginPath();
        let batch = 0;
        for (let i = 0; i < m.n; i++) {
          const p = m.parent[i];
          if (m.tree[i] !== tree || p < 0 || m.pruned[i] || !Number.isFinite(m.x[i])) continue;
          drawn.edges++;
          const ax = sx(m.x[p]), ay = sy(m.y[p]), bx = sx(m.x[i]), by = sy(m.y[i]);
          if (off(ax, ay, bx, by)) continue;
          ctx.moveTo(ax, ay); ctx.lineTo(bx, by);
          if (++batch === BATCH) { ctx.stroke(); ctx.beginPath(); batch = 0; }
        }
        ctx.stroke();
      }
      // Nodes as small squares, one fill per colour (a style change per node costs more than
      // the drawing).
      const dot = m.n > 20000 ? 1 : 2;
      for (const [group, color] of [[0, COLORS.tree], [1, COLORS.goalTree], [2, COLORS.pruned]]) {
        ctx.fillStyle = color; ctx.beginPath();
        let batch = 0;
        for (let i = 0; i < m.n; i++) {
          if ((m.pruned[i] ? 2 : m.tree[i]) !== group || !Number.isFinite(m.x[i])) continue;
          drawn.nodes++;
          const x = sx(m.x[i]), y = sy(m.y[i]);
          if (x < -dot || y < -dot || x > vw + dot || y > vh + dot) continue;
          ctx.rect(x - dot / 2, y - dot / 2, dot, dot);
          if (++batch === BATCH) { ctx.fill(); ctx.beginPath(); batch = 0; }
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
      (m.iteration >= m.last && m.outcome ? ` · ${m.outcomeShown || m.outcome}` : "") + ` · drawn in ${page.frameMs.toFixed(1)} ms`;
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
      const e = m.events.object(k);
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
    const ev = m.events;
    const rejections = m.rejected.filter(i => m.rejectedFrom(i) === id).map(i => {
      const e = ev.object(i);
      return { iteration: e.iteration, to: ev.point(i), obstacle: e.obstacle };
    });
    const added = ev.object(m.nodeEvent[id]);
    let rewires = 0;
    for (let k = 0; k < ev.coldAt.length && ev.coldAt[k] < m.pos; k++) {
      const e = ev.cold[k];
      if (e.kind === "rewired" && (e.node === id || e.new_parent === id)) rewires++;
    }
    return {
      node: id, tree: m.tree[id], state: added ? added.state : null, added_at: m.addedAt[id],
      parent: m.parent[id] >= 0 ? m.parent[id] : null, cost: m.cost[id], children,
      rejections, rewires,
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
      const { _xy, ...e } = m.events.object(k);
      // Packed numbers are single precision: show the seven digits they hold.
      const packed = !m.events.coldEvent(k);
      lines.push(JSON.stringify(e, (key, v) => packed && typeof v === "number" && !Number.isInteger(v) ? Number(v.toPrecision(7)) : v));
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

  const finished = model.events.cold.find(e => e.kind === "finished");
  // A solved run whose path the certified re-check rejects is `path_collides`, not solved (the
  // event itself still says what the planner reported).
  let outcome = finished ? finished.outcome : null;
  if (finished && model.events.cold.some(e => e.kind === "path_checked" && (e.colliding || []).length > 0)) {
    outcome = `path_collides (the planner reported ${finished.outcome})`;
  }
  model.outcomeShown = outcome;
  $("subtitle").textContent = `${meta.source} · map ${h.map_name} · ${model.events.n} events · ` +
    `${model.capacity} nodes · iterations 0–${model.last}` + (outcome ? ` · ${outcome}` : " · no finished event (run cut short)") +
    ` · rrtrace ${h.rrtrace_version}, format ${h.format_version}`;

  Object.assign(page, {
    last: model.last, events: model.events.n, drawn, setIteration,
    // Events `from` to `to` as the page holds them (the recording's JSON, packed numbers to
    // single precision), for comparing with the recording.
    eventsAt(from, to) { const out = []; for (let i = from; i < Math.min(to, model.events.n); i++) out.push(model.events.object(i)); return out; },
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
