// biasedmin serve: the page. Plain JavaScript, no build step, no network but this page's own server.
"use strict";
(() => {
const VIRIDIS_HEX = "44015446075a470d6047136548186a481d6f482374482878472d7b46327e453781443b844240864045883e49893d4e8a3a538b38588c365c8d34608d32648e31688e2f6c8e2d708e2c738e2a778e297b8e277f8e26828e24868e238a8d218e8d20928c1f968b1f9a8a1f9e891fa18721a58523a98326ad812ab07f2fb47c35b7793bbb7542be714ac16d52c5695ac86465cb5e6ece5877d15381d34d8bd64695d840a0da39aadc32b5de2bc0df25cae11fd5e21adfe318eae51af4e61efde725";
const LUT = [];
for (let i = 0; i < VIRIDIS_HEX.length; i += 6) {
  LUT.push([0, 2, 4].map((k) => parseInt(VIRIDIS_HEX.substr(i + k, 2), 16)));
}
const OBSTACLE = [45, 45, 45], UNREACHED = [230, 230, 230], CUTOFF = [227, 119, 194], FREE = [255, 255, 255];
const COVERED = [120, 200, 255];
const rgba = (c) => (255 << 24) | (c[2] << 16) | (c[1] << 8) | c[0];   // little-endian ImageData pixel
const LUT32 = Uint32Array.from(LUT, rgba);
const P_OBST = rgba(OBSTACLE), P_UNREACHED = rgba(UNREACHED), P_CUT = rgba(CUTOFF), P_FREE = rgba(FREE);
const P_COVERED = rgba(COVERED);
const $ = (id) => document.getElementById(id);
const token = document.body.dataset.token;
const canvas = $("map-canvas"), ctx = canvas.getContext("2d");
const img = document.createElement("canvas"), ictx = img.getContext("2d");

const S = {
  rows: 0, cols: 0, free: null, name: "", unit: "cells",
  field: null, fieldMax: 0,        // last solve
  wave: null, waveMax: 0, showing: "map",  // last frame of the dynamics; which layer is shown
  start: null, goals: [], path: null, ties: null, result: null,
  cover: null, coverStep: 0, mode: "start", frames: 0, lastFrame: 0, drawQueued: false,
  pending: [],                      // cells being painted (wall / erase), not yet sent
};

// ------------------------------------------------------------------ WebSocket
const ws = new WebSocket(`${location.protocol === "https:" ? "wss" : "ws"}://${location.host}/ws?token=${token}`);
ws.binaryType = "arraybuffer";
const send = (msg) => { if (ws.readyState === 1) ws.send(JSON.stringify(msg)); };
ws.onopen = () => send({ op: "hello" });
ws.onclose = () => showError("the connection to the server closed; reload the page");
ws.onmessage = (ev) => {
  if (typeof ev.data === "string") onText(JSON.parse(ev.data));
  else onBinary(ev.data);
};

function unpack(buf) {
  const n = new DataView(buf).getUint32(0, true);
  const head = JSON.parse(new TextDecoder().decode(new Uint8Array(buf, 4, n)));
  let off = 4 + n;
  const arrays = head.parts.map((p) => {
    const T = p.dtype === "float32" ? Float32Array : Uint8Array;
    const a = new T(buf, off, p.size);
    off += Math.ceil((p.size * T.BYTES_PER_ELEMENT) / 4) * 4;
    return a;
  });
  return [head, arrays];
}

function onBinary(buf) {
  const [h, [a]] = unpack(buf);
  if (h.type === "map") {
    Object.assign(S, { rows: h.rows, cols: h.cols, free: new Uint8Array(a), name: h.name, unit: h.unit,
      field: null, wave: null, showing: "map", start: h.start, goals: h.goals || [], path: null, ties: null,
      cover: null, frames: 0 });
    canvas.dataset.rows = h.rows; canvas.dataset.cols = h.cols;
    $("map-name").textContent = `${h.name}: ${h.rows} x ${h.cols} cells, ${h.connectivity}-connected`;
    $("frames").textContent = "0"; $("sim-time").textContent = "0";
    S.result = null; $("result").textContent = ""; $("summary").textContent = ""; $("metrics").innerHTML = "";
    img.width = h.cols; img.height = h.rows;
    layout(); paint();
  } else if (h.type === "field") {
    S.field = new Float32Array(a); S.fieldMax = h.max; S.showing = "field"; paint();
  } else if (h.type === "frame") {
    S.wave = a; S.showing = "wave"; S.frames += 1; S.lastFrame = h.n;
    let m = 0;
    for (let i = 0; i < a.length; i++) { const v = a[i]; if (v !== Infinity && v === v && v > m) m = v; }
    S.waveMax = m;
    $("frames").textContent = String(S.frames);
    $("sim-time").textContent = String(Number(h.time.toPrecision(6)));
    if (!S.drawQueued) {
      S.drawQueued = true;
      requestAnimationFrame(() => { S.drawQueued = false; paint(); send({ op: "ack", n: S.lastFrame }); });
    }
  }
}

function onText(m) {
  if (m.type === "error") { showError(m.message); return; }
  if (m.type === "points") { S.start = m.start; S.goals = m.goals; draw(); return; }
  if (m.type === "edit") {
    const v = m.action === "unblock" ? 1 : 0;
    for (const [r, c] of m.cells) S.free[r * S.cols + c] = v;
    paint(); return;
  }
  if (m.type === "status") { if (m.reset) { S.wave = null; S.frames = 0; S.showing = S.field ? "field" : "map";
    $("frames").textContent = "0"; $("sim-time").textContent = "0"; paint(); } return; }
  if (m.type === "result") onResult(m.result);
}

function onResult(r) {
  clearError();
  S.result = r;
  const shown = { ...r };
  $("result").textContent = JSON.stringify(shown);
  $("metrics").innerHTML = "";
  if (r.kind === "solve") {
    S.path = r.path; S.ties = r.ties || null; S.cover = null;
    $("summary").textContent = r.length === null ? r.note
      : `length ${Number(r.length.toPrecision(6))} ${r.length_unit} (${r.path.length} cells, server ${r.server_ms} ms)`;
  } else if (r.kind === "cover") {
    S.cover = r.path; S.coverStep = 0; S.path = null; S.ties = null;
    const m = r.metrics;
    $("summary").textContent = `coverage ${(100 * m.coverage_ratio).toFixed(1)} %`;
    const rows = [["coverage", `${(100 * m.coverage_ratio).toFixed(2)} %`], ["moves", m.moves],
      ["overlap", `${(100 * m.overlap).toFixed(2)} %`], ["turns", m.turns],
      ["est. time", `${m.time_s.toFixed(1)} s`], ["length", `${m.length_m.toFixed(1)} ${S.unit === "m" ? "m" : "cells"}`],
      ["compute", `${r.server_ms.toFixed(0)} ms`]];
    for (const [k, v] of rows) { const tr = $("metrics").insertRow(); tr.insertCell().textContent = k; tr.insertCell().textContent = v; }
    drive();
  }
  paint();
}

function showError(msg) { const e = $("error"); e.textContent = msg; e.hidden = false; }
function clearError() { const e = $("error"); e.textContent = ""; e.hidden = true; }

// ------------------------------------------------------------------ drawing
function layout() {
  const box = $("box").getBoundingClientRect();
  if (!S.rows) return;
  const scale = Math.max(0.05, Math.min(box.width / S.cols, box.height / S.rows));
  const w = Math.floor(S.cols * scale), h = Math.floor(S.rows * scale), dpr = window.devicePixelRatio || 1;
  canvas.style.width = `${w}px`; canvas.style.height = `${h}px`;
  canvas.width = Math.round(w * dpr); canvas.height = Math.round(h * dpr);
}
window.addEventListener("resize", () => { layout(); draw(); });

function paint() {  // the map layer (cells) into the off-screen image, then draw(); one pass, no allocation
  if (!S.rows) return;
  const n = S.rows * S.cols;
  if (!S.image || S.image.width !== S.cols || S.image.height !== S.rows) {
    S.image = ictx.createImageData(S.cols, S.rows);
    S.pix = new Uint32Array(S.image.data.buffer);
  }
  const px = S.pix, free = S.free;
  const layer = S.showing === "wave" ? S.wave : S.showing === "field" ? S.field : null;
  const vmax = S.showing === "wave" ? S.waveMax : S.fieldMax, top = LUT32.length - 1;
  const k = vmax > 0 ? top / vmax : 0;
  if (!layer) for (let i = 0; i < n; i++) px[i] = free[i] ? P_FREE : P_OBST;
  else for (let i = 0; i < n; i++) {
    const v = layer[i];
    px[i] = !free[i] ? P_OBST : v !== v ? P_CUT : v === Infinity ? P_UNREACHED : LUT32[Math.min(top, Math.round(v * k))];
  }
  if (S.cover) for (let j = 0; j < Math.min(S.coverStep, S.cover.length); j++) {
    const [r, c] = S.cover[j];
    px[r * S.cols + c] = P_COVERED;
  }
  for (const [r, c, v] of S.pending) px[r * S.cols + c] = v ? 0xffc8c8c8 : 0xff5a5a5a;
  ictx.putImageData(S.image, 0, 0);
  colourbar(layer ? vmax : null);
  draw();
}

function draw() {
  if (!S.rows) return;
  const W = canvas.width, H = canvas.height, sx = W / S.cols, sy = H / S.rows;
  ctx.imageSmoothingEnabled = false;
  ctx.clearRect(0, 0, W, H);
  ctx.drawImage(img, 0, 0, W, H);
  const line = (g, path, colourStyle, width) => {
    if (!path || path.length < 1) return;
    g.strokeStyle = colourStyle; g.lineWidth = width; g.lineJoin = "round"; g.beginPath();
    path.forEach(([r, c], k) => { const x = (c + 0.5) * sx, y = (r + 0.5) * sy; k ? g.lineTo(x, y) : g.moveTo(x, y); });
    g.stroke();
  };
  const lw = Math.max(1.5, Math.min(sx, sy) * 0.45);
  // the paths change only with a result: drawn once into their own layer, not at every frame of the wave
  const key = [W, H, S.path, S.ties].map((v) => (typeof v === "object" ? v && v.length : v)).join();
  if (!S.overlay || S.overlayKey !== key || S.overlayPath !== S.path) {
    S.overlay = S.overlay || document.createElement("canvas");
    S.overlay.width = W; S.overlay.height = H;
    const g = S.overlay.getContext("2d");
    g.clearRect(0, 0, W, H);
    if (S.ties) for (const p of S.ties) line(g, p, "rgba(255,140,0,0.8)", lw);
    line(g, S.path, "#e8112d", lw);
    S.overlayKey = key; S.overlayPath = S.path;
  }
  ctx.drawImage(S.overlay, 0, 0);
  if (S.cover) line(ctx, S.cover.slice(0, S.coverStep + 1), "rgba(0,60,160,0.7)", Math.max(1, lw * 0.6));
  const dot = (cell, fill) => {
    if (!cell) return;
    const rad = Math.max(4, Math.min(sx, sy) * 1.2);
    ctx.fillStyle = fill; ctx.strokeStyle = "#fff"; ctx.lineWidth = 2; ctx.beginPath();
    ctx.arc((cell[1] + 0.5) * sx, (cell[0] + 0.5) * sy, rad, 0, 2 * Math.PI); ctx.fill(); ctx.stroke();
  };
  for (const g of S.goals) dot(g, "#d62728");
  dot(S.cover ? S.cover[Math.min(S.coverStep, S.cover.length - 1)] : S.start, "#2ca02c");
}

function colourbar(vmax) {
  const cb = $("colorbar"), c = cb.getContext("2d");
  for (let y = 0; y < cb.height; y++) {
    const col = LUT[Math.round((1 - y / (cb.height - 1)) * (LUT.length - 1))];
    c.fillStyle = `rgb(${col[0]},${col[1]},${col[2]})`; c.fillRect(0, y, cb.width, 1);
  }
  $("cb-max").textContent = vmax === null ? "" : `${Number(vmax.toPrecision(4))} ${S.unit}`;
  $("cb-min").textContent = vmax === null ? "" : "0";
}

function drive() {  // the robot follows the coverage path: the whole run in about 4 s
  const per = Math.max(1, Math.ceil(S.cover.length / 240));
  const tick = () => {
    if (!S.cover || S.coverStep >= S.cover.length - 1) return;
    S.coverStep = Math.min(S.cover.length - 1, S.coverStep + per);
    paint(); requestAnimationFrame(tick);
  };
  requestAnimationFrame(tick);
}

// ------------------------------------------------------------------ input
function cellAt(ev) {
  const r = canvas.getBoundingClientRect();
  const row = Math.floor(((ev.clientY - r.top) / r.height) * S.rows), col = Math.floor(((ev.clientX - r.left) / r.width) * S.cols);
  return row >= 0 && row < S.rows && col >= 0 && col < S.cols ? [row, col] : null;
}
function brushCells(cell) {
  const b = Math.max(1, Math.min(25, parseInt($("brush").value, 10) || 1)), out = [], h = Math.floor((b - 1) / 2);
  for (let dr = -h; dr < b - h; dr++) for (let dc = -h; dc < b - h; dc++) {
    const r = cell[0] + dr, c = cell[1] + dc;
    if (r >= 0 && r < S.rows && c >= 0 && c < S.cols) out.push([r, c]);
  }
  return out;
}
let painting = false;
canvas.addEventListener("mousedown", (ev) => {
  const cell = cellAt(ev); if (!cell) return;
  clearError();
  if (S.mode === "start") { send({ op: "start", cell }); return; }
  if (S.mode === "goal") { send({ op: "goal", cell }); return; }
  painting = true; S.pending = []; addPaint(cell);
});
canvas.addEventListener("mousemove", (ev) => {
  const cell = cellAt(ev);
  if (cell) {
    const i = cell[0] * S.cols + cell[1], layer = S.showing === "wave" ? S.wave : S.showing === "field" ? S.field : null;
    let d = !S.free[i] ? "wall" : layer ? layer[i] : "-";
    if (typeof d === "number") d = d !== d ? "cut off" : d === Infinity ? "not reached" : `${Number(d.toPrecision(6))} ${S.unit}`;
    $("hover").textContent = `row ${cell[0]}, col ${cell[1]}, distance ${d}`;
  }
  if (painting && cell) addPaint(cell);
});
function addPaint(cell) {
  const v = S.mode === "erase" ? 1 : 0;
  for (const [r, c] of brushCells(cell)) S.pending.push([r, c, v]);
  paint();
}
window.addEventListener("mouseup", () => {
  if (!painting) return;
  painting = false;
  const cells = S.pending.map(([r, c]) => [r, c]);
  S.pending = [];
  if (cells.length) send({ op: "edit", action: S.mode === "erase" ? "unblock" : "block", cells });
});
canvas.addEventListener("mouseleave", () => { $("hover").textContent = ""; });

for (const b of document.querySelectorAll("button.mode")) {
  b.addEventListener("click", () => {
    S.mode = b.dataset.mode;
    for (const o of document.querySelectorAll("button.mode")) o.classList.toggle("active", o === b);
  });
}
$("map-select").addEventListener("change", (ev) => {
  clearError();
  const size = parseInt($("maze-size").value, 10);
  send({ op: "load", name: ev.target.value, size: ev.target.value === "maze" && size ? size : null });
});
$("blank").addEventListener("click", () => {
  clearError();
  send({ op: "blank", rows: parseInt($("blank-rows").value, 10), cols: parseInt($("blank-cols").value, 10) });
});
$("upload").addEventListener("change", async (ev) => {
  clearError();
  const files = [], limit = Number(document.body.dataset.uploadLimit);
  let total = 0;
  for (const f of ev.target.files) total += f.size;
  if (total > limit) {  // the server's check and message, before sending megabytes for nothing
    showError(`MapFormatError: upload too large: ${(total / 2 ** 20).toFixed(1)} MiB; the limit is ${(limit / 2 ** 20).toFixed(0)} MiB`);
    ev.target.value = "";
    return;
  }
  for (const f of ev.target.files) {
    const bytes = new Uint8Array(await f.arrayBuffer());
    let bin = "";
    for (let i = 0; i < bytes.length; i += 0x8000) bin += String.fromCharCode.apply(null, bytes.subarray(i, i + 0x8000));
    files.push({ name: f.name, data: btoa(bin) });
  }
  send({ op: "upload", files });
  ev.target.value = "";
});
$("solve").addEventListener("click", () => { clearError(); send({ op: "solve", all_paths: $("ties").checked }); });
function simParams() {
  const p = { mode: $("sim-mode").value, eps: parseFloat($("eps").value), loss: parseFloat($("loss").value) || 0,
    delay: parseInt($("delay").value, 10) || 0 };
  const sp = parseFloat($("speed").value);
  if (sp > 0) p.speed = sp;
  return p;
}
$("play").addEventListener("click", () => { clearError(); send({ op: "play", ...simParams() }); });
$("pause").addEventListener("click", () => send({ op: "pause" }));
$("step").addEventListener("click", () => { clearError(); send({ op: "step", ...simParams() }); });
$("reset").addEventListener("click", () => send({ op: "reset" }));
for (const id of ["sim-mode", "eps", "loss", "delay"]) $(id).addEventListener("change", () => send({ op: "reset" }));
$("cover").addEventListener("click", () => { clearError(); $("summary").textContent = "planning the coverage ..."; send({ op: "cover" }); });

// ------------------------------------------------------------------ downloads
function save(blob, name) {
  const a = document.createElement("a");
  a.href = URL.createObjectURL(blob); a.download = name; a.click();
  setTimeout(() => URL.revokeObjectURL(a.href), 1000);
}
$("download-png").addEventListener("click", () => canvas.toBlob((b) => save(b, `${S.name || "map"}.png`)));
$("download-json").addEventListener("click", () => {
  const layer = S.showing === "wave" ? S.wave : S.field;
  const field = layer ? Array.from(layer, (v) => (Number.isFinite(v) ? v : null)) : null;
  const out = { map: S.name, rows: S.rows, cols: S.cols, unit: S.unit, start: S.start, goals: S.goals,
    result: S.result, field, field_note: "row-major, rows x cols; null: wall, not reached or cut off" };
  save(new Blob([JSON.stringify(out)], { type: "application/json" }), `${S.name || "map"}.json`);
});
$("download-map").addEventListener("click", () => {  // binary PGM: 254 free, 0 wall (the CLI reads it back)
  const head = new TextEncoder().encode(`P5\n${S.cols} ${S.rows}\n255\n`), body = new Uint8Array(S.rows * S.cols);
  for (let i = 0; i < body.length; i++) body[i] = S.free[i] ? 254 : 0;
  save(new Blob([head, body], { type: "image/x-portable-graymap" }), "map.pgm");
});
})();
