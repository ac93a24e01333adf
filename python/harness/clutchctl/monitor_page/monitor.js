// clutchctl monitor: the page (docs/MONITOR.md). Rows arrive over the websocket every 50 ms;
// they are kept for 60 s and drawn at most once per animation frame, decimated to about two
// points per pixel column (min and max of each bucket), so the 1 kHz streams cost the browser
// the screen's rate, not the bus's.
"use strict";
const KEEP_S = 60;
const state = {
  rows: [], valves: [], windowS: 10, paused: false, markers: [], dirty: true, faultNames: [],
  received: 0, lastSnapshot: null,
};
window.monitorState = state;  // for tests and the console

const $ = (id) => document.getElementById(id);
const width = () => Math.max(600, $("plots").clientWidth - 4);

function markerPlugin() {
  return { hooks: { draw: (u) => {
    const ctx = u.ctx;
    ctx.save();
    ctx.strokeStyle = "#e65100"; ctx.lineWidth = 1.5; ctx.setLineDash([4, 3]);
    for (const t of state.markers) {
      const x = u.valToPos(t, "x", true);
      if (x >= u.bbox.left && x <= u.bbox.left + u.bbox.width) {
        ctx.beginPath(); ctx.moveTo(x, u.bbox.top); ctx.lineTo(x, u.bbox.top + u.bbox.height); ctx.stroke();
      }
    }
    ctx.restore();
  } } };
}

function makePlot(el, title, series, height, extra) {
  const opts = Object.assign({
    title, width: width(), height, plugins: [markerPlugin()],
    scales: { x: { time: false } },
    series: [{ label: "t [s]" }].concat(series),
    axes: [{ label: "t [s]" }, { label: series[0].unit }],
    legend: { live: true },
  }, extra || {});
  return new uPlot(opts, [[]].concat(series.map(() => [])), el);
}

const plots = {
  x: makePlot($("plot-x"), "position and target", [
    { label: "x1 [mm]", unit: "mm", stroke: "#1565c0", width: 1.5 },
    { label: "target [mm]", unit: "mm", stroke: "#2e7d32", width: 1.5, dash: [6, 4] },
  ], 260),
  p: makePlot($("plot-p"), "pressure", [{ label: "p [bar]", unit: "bar", stroke: "#6a1b9a", width: 1.5 }], 180),
  v: makePlot($("plot-v"), "valve commands", [
    { label: "supply", unit: "open", stroke: "#c62828", fill: "rgba(198,40,40,0.35)", paths: uPlot.paths.stepped({ align: 1 }) },
    { label: "exhaust", unit: "open", stroke: "#00838f", fill: "rgba(0,131,143,0.35)", paths: uPlot.paths.stepped({ align: 1 }) },
  ], 140, { scales: { x: { time: false }, y: { range: [-1.2, 1.2] } } }),
};
window.monitorPlots = plots;

// Min/max decimation of columns (x ascending) to about `buckets` buckets.
function decimate(cols, buckets) {
  const n = cols[0].length;
  if (n <= 2 * buckets) return cols;
  const out = cols.map(() => []);
  const step = n / buckets;
  for (let b = 0; b < buckets; b++) {
    const i0 = Math.floor(b * step), i1 = Math.min(n, Math.floor((b + 1) * step));
    if (i1 <= i0) continue;
    let lo = i0, hi = i0;
    for (let i = i0; i < i1; i++) {
      if (cols[1][i] < cols[1][lo]) lo = i;
      if (cols[1][i] > cols[1][hi]) hi = i;
    }
    for (const i of lo <= hi ? [lo, hi] : [hi, lo]) for (let c = 0; c < cols.length; c++) out[c].push(cols[c][i]);
  }
  return out;
}

// Valve columns (t, supply 0/1, exhaust 0/-1) to about `buckets` buckets: a valve open anywhere
// in a bucket shows open there (a 1 ms pulse stays visible in a 60 s window).
function decimateValves(cols, buckets) {
  const n = cols[0].length;
  if (n <= 2 * buckets) return cols;
  const out = [[], [], []];
  const step = n / buckets;
  for (let b = 0; b < buckets; b++) {
    const i0 = Math.floor(b * step), i1 = Math.min(n, Math.floor((b + 1) * step));
    if (i1 <= i0) continue;
    let s = 0, e = 0;
    for (let i = i0; i < i1; i++) { s = Math.max(s, cols[1][i]); e = Math.min(e, cols[2][i]); }
    out[0].push(cols[0][i0]); out[1].push(s); out[2].push(e);
  }
  return out;
}

function windowed(rows, keys, tEnd) {
  const t0 = tEnd - state.windowS;
  let i = rows.length;
  while (i > 0 && rows[i - 1][0] >= t0) i--;
  const sel = rows.slice(i);
  return keys.map((k) => sel.map((r) => r[k]));
}

function draw() {
  requestAnimationFrame(draw);
  if (!state.dirty || state.paused) return;
  state.dirty = false;
  const tEnd = Math.max(state.rows.length ? state.rows[state.rows.length - 1][0] : 0,
                        state.valves.length ? state.valves[state.valves.length - 1][0] : 0);
  const buckets = Math.floor(width() / 2);
  const xr = decimate(windowed(state.rows, [0, 1, 2], tEnd), buckets);
  const pr = decimate(windowed(state.rows, [0, 3], tEnd), buckets);
  const vr = windowed(state.valves, [0, 1, 2], tEnd);
  vr[2] = vr[2].map((e) => -e);  // exhaust drawn downwards
  const range = { min: Math.max(0, tEnd - state.windowS), max: Math.max(state.windowS, tEnd) };
  for (const [u, d] of [[plots.x, xr], [plots.p, pr], [plots.v, decimateValves(vr, buckets)]]) {
    u.setData(d, false);
    u.setScale("x", range);
  }
}
requestAnimationFrame(draw);

function row(label, value) {
  return `<tr><td>${label}</td><td class="v">${value}</td></tr>`;
}
const fmt = (v, d) => (v === undefined || v === null || Number.isNaN(v)) ? "–" : Number(v).toFixed(d);

function showSnapshot(s) {
  state.lastSnapshot = s;
  $("source").textContent = s.source;
  const conn = $("conn");
  if (s.connected) { conn.textContent = s.ended ? "log ended" : "connected"; conn.className = "ok"; }
  else { conn.textContent = "disconnected" + (s.last_error ? ": " + s.last_error : ""); conn.className = "bad"; }
  const st = s.status || {};
  $("status").innerHTML = row("controller", st.controller ?? "–") + row("enabled", st.enabled ?? "–") +
    row("law", st.law ?? "–") + row("off reason", st.off_reason ?? "–") +
    row("timing limited", st.timing_limited ?? "–") + row("overruns", st.overruns ?? "–") +
    row("max lateness [µs]", fmt(st.max_lateness_us, 0));
  const recent = new Set(s.faults_recent), ever = new Set(s.faults_ever);
  $("faults").innerHTML = state.faultNames.map((n) =>
    `<span class="fault${recent.has(n) ? " active" : ever.has(n) ? " seen" : ""}" data-fault="${n}">${n}</span>`).join("");
  $("bus").innerHTML = row("frames/s", s.fps) + row(`bus load (${s.bitrate / 1000} kbit/s)`, fmt(100 * s.bus_load, 1) + " %") +
    row("frames", s.frames) + row("bad frames", `<span id="bad-total">${s.bad_total}</span>`) +
    row("other IDs", s.other) + row("error frames", s.error_frames) + row("disconnects", s.disconnects);
  let e2e = "";
  for (const [stream, d] of Object.entries(s.bad)) for (const [why, n] of Object.entries(d)) e2e += row(`${stream} ${why}`, n);
  for (const [stream, n] of Object.entries(s.counters_lost)) if (n) e2e += row(`${stream} frames lost`, n);
  const sup = s.supervisor || {};
  if (sup.sensor_ok !== undefined) {
    e2e += row("clutchd: sensor ok / errors", `${sup.sensor_ok} / ${sup.sensor_errors}`) +
           row("clutchd: reference ok / errors", `${sup.reference_ok} / ${sup.reference_errors}`) +
           row("clutchd: E2E state sensor / ref", `${sup.sensor_e2e_state} / ${sup.reference_e2e_state}`);
  }
  for (const [stream, n] of Object.entries(s.secoc)) e2e += row(`SecOC auth frames, ${stream}`, n);
  $("e2e").innerHTML = e2e || row("no bad frame", "");
  const ld = s.load || {};
  $("load").innerHTML = ld.Kl_N === undefined ? row("no LoadEstimate frame", "") :
    row("Kl [N]", fmt(ld.Kl_N, 0)) + row("Ml [N/m]", fmt(ld.Ml_N_per_m, 0)) + row("Ll [1/m]", fmt(ld.Ll_per_m, 0)) +
    row("Fc [N]", fmt(ld.Fc_N, 0)) + row("mode", ld.mode);
  const rec = $("record");
  if (s.recording) { rec.classList.add("on"); rec.textContent = "stop recording"; }
  if (s.log) {  // a recorded log: the slider scrubs it, the speed plays it faster or slower
    $("logctl").hidden = false;
    const scrub = $("scrub");
    scrub.max = s.log.duration;
    if (!state.scrubbing) scrub.value = s.log.position;
    $("logpos").textContent = `${s.log.position.toFixed(2)} / ${s.log.duration.toFixed(2)} s`;
    if (document.activeElement !== $("speed")) $("speed").value = String(s.log.speed);
  }
}

function trim(rows) {
  if (!rows.length) return;
  const t0 = rows[rows.length - 1][0] - KEEP_S;
  let i = 0;
  while (i < rows.length && rows[i][0] < t0) i++;
  if (i) rows.splice(0, i);
}

let ws = null;
function send(obj) { if (ws && ws.readyState === 1) ws.send(JSON.stringify(obj)); }

function connect() {
  ws = new WebSocket(`ws://${location.host}/ws`);
  ws.onmessage = (ev) => {
    const m = JSON.parse(ev.data);
    if (m.type === "hello") {
      state.faultNames = m.fault_names; state.rows = m.rows; state.valves = m.valves;
    } else if (m.type === "data") {
      for (const r of m.rows) state.rows.push(r);
      for (const v of m.valves) state.valves.push(v);
      trim(state.rows); trim(state.valves);
    } else if (m.type === "recording") {
      $("msg").textContent = "recording to " + m.path;
    } else if (m.type === "recorded") {
      $("msg").textContent = `recorded ${m.frames} frames to ${m.path}`;
      for (const b of ["record", "record-mf4"]) { $(b).classList.remove("on"); }
      $("record").textContent = "record BLF";
    } else if (m.type === "log") {
      $("msg").textContent = `log at ${m.position.toFixed(2)} s, ×${m.speed}`;
    } else if (m.type === "error") {
      $("msg").textContent = "error: " + m.error;
    }
    if (m.rows) state.received += m.rows.length;
    if (m.snapshot) showSnapshot(m.snapshot);
    state.dirty = true;
  };
  ws.onclose = () => {
    const c = $("conn"); c.textContent = "server gone: reconnecting…"; c.className = "bad";
    setTimeout(connect, 1000);
  };
}
connect();

$("window").onchange = (e) => { state.windowS = Number(e.target.value); state.dirty = true; };
$("pause").onclick = (e) => {
  state.paused = !state.paused; e.target.classList.toggle("on", state.paused);
  e.target.textContent = state.paused ? "resume" : "pause"; state.dirty = true;
};
$("marker").onclick = () => {
  const t = state.rows.length ? state.rows[state.rows.length - 1][0] : 0;
  state.markers.push(t); $("msg").textContent = `marker at ${t.toFixed(3)} s`; state.dirty = true;
};
for (const id of ["record", "record-mf4"]) {
  $(id).onclick = (e) => {
    if (state.lastSnapshot && state.lastSnapshot.recording) send({ cmd: "stop_record" });
    else send({ cmd: "record", format: e.target.dataset.format });
  };
}
$("scrub").oninput = () => { state.scrubbing = true; };
$("scrub").onchange = (e) => { state.scrubbing = false; send({ cmd: "seek", t: Number(e.target.value) }); };
$("speed").onchange = (e) => send({ cmd: "speed", x: Number(e.target.value) });
$("png").onclick = () => {
  const cs = [plots.x, plots.p, plots.v].map((u) => u.ctx.canvas);
  const out = document.createElement("canvas");
  out.width = Math.max(...cs.map((c) => c.width));
  out.height = cs.reduce((h, c) => h + c.height, 0);
  const ctx = out.getContext("2d");
  ctx.fillStyle = "#fff"; ctx.fillRect(0, 0, out.width, out.height);
  let y = 0;
  for (const c of cs) { ctx.drawImage(c, 0, y); y += c.height; }
  const a = document.createElement("a");
  a.href = out.toDataURL("image/png");
  a.download = `clutchctl-monitor-${new Date().toISOString().replace(/[:.]/g, "-")}.png`;
  a.click();
};
