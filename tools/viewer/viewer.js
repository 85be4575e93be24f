// The diary viewer: the event log with its filters, the selected event's
// clip and details, the drive's map, timeline and speed, and the driving
// habits. Everything the diary holds is put into the page as text
// (textContent, attribute values, createElement): an event name a user
// taught is data, never markup, whatever characters it has.
"use strict";

const SVG_NS = "http://www.w3.org/2000/svg";

// The recogniser's own event types; a taught type gets a colour from its name.
const TYPE_COLOURS = {
  "overtake": "#1f77b4",
  "overtaken": "#17becf",
  "sudden-stop-pedestrian": "#d62728",
  "sudden-stop-vehicle": "#ff7f0e",
  "sudden-acceleration": "#9467bd",
  "long-stopping": "#6c757d",
};

const state = {
  drives: new Map(),     // id -> drive
  events: [],            // the filtered log
  selectedKey: null,     // "drive:id"
  selected: null,        // the selected event's details
  driveId: null,         // the drive the map, timeline and speed show
  trajectory: null,      // that drive's trajectory columns
  clipOffset: 0,         // s into the clip where the selected event starts
  loadSeq: 0,            // the latest log request; older answers are dropped
};

const $ = (id) => document.getElementById(id);

function typeColour(type) {
  if (TYPE_COLOURS[type]) return TYPE_COLOURS[type];
  let h = 0;
  for (const ch of type) h = (h * 31 + ch.codePointAt(0)) % 360;
  return `hsl(${h}, 55%, 45%)`;
}

function keyOf(e) { return `${e.drive}:${e.id}`; }

function el(tag, props = {}, ...children) {
  const node = document.createElement(tag);
  for (const [k, v] of Object.entries(props)) {
    if (k === "text") node.textContent = v;
    else if (k === "class") node.className = v;
    else node.setAttribute(k, v);
  }
  for (const c of children) node.append(c);
  return node;
}

function svg(tag, attrs = {}, text) {
  const node = document.createElementNS(SVG_NS, tag);
  for (const [k, v] of Object.entries(attrs)) node.setAttribute(k, String(v));
  if (text !== undefined) node.textContent = text;
  return node;
}

async function getJson(path) {
  const r = await fetch(path, { headers: { Accept: "application/json" } });
  const body = await r.json().catch(() => ({}));
  if (!r.ok) throw new Error(body.error || `${path}: HTTP ${r.status}`);
  return body;
}

function setStatus(text) { $("status").textContent = text || ""; }

// --- formatting -------------------------------------------------------------

const clockFormat = new Intl.DateTimeFormat(undefined, { hour: "2-digit", minute: "2-digit", second: "2-digit", hour12: false });
const dateFormat = new Intl.DateTimeFormat(undefined, { year: "numeric", month: "short", day: "numeric", hour: "2-digit", minute: "2-digit", hour12: false });

function clock(iso) { return iso ? clockFormat.format(new Date(iso)) : null; }

function driveClock(s) {
  if (s === null || s === undefined || !isFinite(s)) return "?";
  const total = Math.max(0, s);
  const m = Math.floor(total / 60), sec = total - m * 60;
  return `${m}:${sec.toFixed(1).padStart(4, "0")}`;
}

function timeSpan(e) {
  const a = clock(e.wall_start), b = clock(e.wall_end);
  if (a) return b ? `${a}–${b}` : a;
  return `${driveClock(e.start)}–${driveClock(e.end)} (drive time)`;
}

function duration(s) {
  const t = Math.round(s || 0);
  const h = Math.floor(t / 3600), m = Math.floor(t / 60) % 60, sec = t % 60;
  return h > 0 ? `${h} h ${String(m).padStart(2, "0")} min` : `${m} min ${String(sec).padStart(2, "0")} s`;
}

function place(x, z) {
  const far = Math.max(Math.abs(x), Math.abs(z)) >= 1000;
  return far ? `(${(x / 1000).toFixed(2)}, ${(z / 1000).toFixed(2)}) km` : `(${x.toFixed(1)}, ${z.toFixed(1)}) m`;
}

const kmh = (ms) => `${(ms * 3.6).toFixed(0)} km/h`;
const hasCause = (e) => e.cause && e.cause !== "none";

// --- the event log ----------------------------------------------------------

function filterQuery() {
  const q = new URLSearchParams();
  const text = $("f-text").value.trim();
  if (text) q.set("q", text);
  if ($("f-type").value) q.set("type", $("f-type").value);
  if ($("f-drive").value) q.set("drive", $("f-drive").value);
  // datetime-local is local time; the API takes Unix seconds.
  for (const [field, name] of [["f-from", "from"], ["f-to", "to"]]) {
    const v = $(field).value;
    if (v) q.set(name, String(new Date(v).getTime() / 1000));
  }
  if ($("f-speed").value !== "") q.set("min_speed", $("f-speed").value);
  return q;
}

async function loadEvents() {
  const seq = ++state.loadSeq;
  let events;
  try {
    events = await getJson(`/api/events?${filterQuery()}`);
  } catch (err) {
    setStatus(err.message);
    return;
  }
  if (seq !== state.loadSeq) return;  // a newer filter is on its way
  setStatus("");
  state.events = events;
  renderLog();
  // The map follows the drive filter, else stays on its drive while that
  // still has events in the log, else moves to the first one listed.
  const wanted = $("f-drive").value ? Number($("f-drive").value) : null;
  let drive = wanted ?? state.driveId;
  if (drive === null || (!wanted && !events.some((e) => e.drive === drive) && events.length)) drive = events.length ? events[0].drive : firstDriveId();
  if (drive !== null) await showDrive(drive);
  else renderDriveViews();
}

function firstDriveId() {
  const first = state.drives.keys().next();
  return first.done ? null : first.value;
}

function eventCard(e) {
  const button = el("button", { type: "button", class: "event-card", "data-key": keyOf(e) });
  button.style.setProperty("--type-colour", typeColour(e.type));
  const title = el("div", { class: "title" }, el("span", { class: "type", text: e.type }), el("span", { class: "id", text: `#${e.id}` }));
  button.append(title);
  const line = (label, value) => el("div", { class: "line" }, el("b", { text: `${label}: ` }), value);
  button.append(line("Time", timeSpan(e)));
  button.append(line("Location", place(e.start_x, e.start_z)));
  button.append(line("Avg. speed", kmh(e.mean_speed)));
  if (hasCause(e)) button.append(line("Cause", e.cause));
  if (e.stop_distance > 0) button.append(line("Stop distance", `${e.stop_distance.toFixed(1)} m`));
  if (e.clips.some((c) => c.url)) button.append(el("div", { class: "clip-flag", text: "▶ clip" }));
  if (state.drives.size > 1) button.append(el("div", { class: "line muted", text: `drive ${e.drive}` }));
  button.addEventListener("click", () => selectEvent(keyOf(e)));
  return button;
}

function renderLog() {
  const list = $("event-log");
  list.replaceChildren(...state.events.map((e) => el("li", {}, eventCard(e))));
  const n = state.events.length;
  $("log-count").textContent = n === 0 ? "No events match." : `${n} event${n === 1 ? "" : "s"}`;
  markSelection();
}

function markSelection() {
  for (const node of document.querySelectorAll("[data-key]")) {
    const on = node.getAttribute("data-key") === state.selectedKey;
    node.classList.toggle("selected", on);
    if (node.classList.contains("event-card")) node.setAttribute("aria-pressed", on ? "true" : "false");
  }
  // The selected marker drawn last, so that no other covers it.
  const marker = document.querySelector(`#map .marker.selected`);
  if (marker) marker.parentNode.append(marker);
}

// --- one event ----------------------------------------------------------------

async function selectEvent(key) {
  state.selectedKey = key;
  markSelection();
  const [drive, id] = key.split(":");
  let e;
  try {
    e = await getJson(`/api/drives/${encodeURIComponent(drive)}/events/${encodeURIComponent(id)}`);
  } catch (err) {
    setStatus(err.message);
    return;
  }
  if (state.selectedKey !== key) return;
  state.selected = e;
  if (state.driveId !== e.drive) await showDrive(e.drive);
  else renderDriveViews();
  renderDetails(e);
  playClip(e);
  const card = document.querySelector(`.event-card[data-key="${CSS.escape(key)}"]`);
  if (card) card.scrollIntoView({ block: "nearest" });
}

function renderDetails(e) {
  $("details-empty").hidden = true;
  const title = $("details-type");
  title.textContent = e.type;
  title.style.color = typeColour(e.type);
  const rows = [
    ["Time", timeSpan(e)],
    ["Drive", `${e.drive}, ${driveClock(e.start)}–${driveClock(e.end)}`],
    ["Location", `${place(e.start_x, e.start_z)} → ${place(e.end_x, e.end_z)}`],
    ["Avg. speed", kmh(e.mean_speed)],
    ["Distance", `${e.distance.toFixed(1)} m`],
    ["Cause", hasCause(e) ? e.cause : "none (the car alone)"],
  ];
  if (e.stop_distance > 0) rows.push(["Stop distance", `${e.stop_distance.toFixed(1)} m`]);
  if (e.peak_deceleration > 0) rows.push(["Peak deceleration", `${e.peak_deceleration.toFixed(1)} m/s²`]);
  rows.push(["Confidence", `${(e.confidence * 100).toFixed(0)} %${e.complete ? "" : " (still growing)"}`]);
  if (e.tracks.length) rows.push(["Actors", e.tracks.map((t) => `#${t.id} ${t.class}${t.vehicle_type && t.vehicle_type !== "none" ? ` (${t.vehicle_type})` : ""}`).join(", ")]);
  else if (e.actors.length) rows.push(["Actors", e.actors.map((a) => `#${a}`).join(", ")]);
  rows.push(["Clip", e.clips.length ? e.clips.map((c) => c.path).join(", ") : "none"]);
  $("details").replaceChildren(...rows.flatMap(([k, v]) => [el("dt", { text: k }), el("dd", { text: v })]));
}

function playClip(e) {
  const video = $("clip");
  const note = $("video-note");
  const clip = e.clips.find((c) => c.url);
  if (!clip) {
    video.pause();
    video.removeAttribute("src");
    video.load();
    note.textContent = e.clips.length ? "This event's clip is outside the served clip folder." : "This event has no clip.";
    return;
  }
  // Where the event starts in the clip: both are stream times of the drive.
  const offset = e.stream_start !== null && clip.stream_start !== null ? Math.max(0, e.stream_start - clip.stream_start) : 0;
  state.clipOffset = offset;
  note.textContent = `${clip.path}: the event starts ${offset.toFixed(1)} s in.`;
  const start = () => {
    video.currentTime = offset;
    video.play().catch((err) => { note.textContent = `Cannot play ${clip.path}: ${err.message}`; });
  };
  if (video.getAttribute("src") === clip.url && video.readyState >= 1) {
    start();
  } else {
    video.addEventListener("loadedmetadata", start, { once: true });
    video.setAttribute("src", clip.url);
    video.load();
  }
}

// Drive time shown by the video, for the playheads.
function videoDriveTime() {
  const e = state.selected;
  const video = $("clip");
  if (!e || !video.getAttribute("src") || e.start === null) return null;
  return e.start + (video.currentTime - state.clipOffset);
}

// --- the drive: map, timeline, speed ------------------------------------------

async function showDrive(id) {
  if (state.driveId !== id || !state.trajectory) {
    try {
      const [trajectory, drive] = await Promise.all([getJson(`/api/drives/${id}/trajectory`), getJson(`/api/drives/${id}`)]);
      state.trajectory = trajectory;
      state.driveId = id;
      renderSummary(drive);
    } catch (err) {
      setStatus(err.message);
      return;
    }
  }
  renderDriveViews();
}

function driveEvents() {
  const shown = state.events.filter((e) => e.drive === state.driveId);
  // The selected event stays on the map even when a filter hides it.
  if (state.selected && state.selected.drive === state.driveId && !shown.some((e) => keyOf(e) === state.selectedKey)) shown.push(state.selected);
  return shown;
}

function renderDriveViews() {
  const d = state.drives.get(state.driveId);
  $("map-drive").textContent = d ? `drive ${d.id}${d.wall_start ? `, ${dateFormat.format(new Date(d.wall_start))}` : ""}` : "";
  renderMap();
  renderTimeline();
  renderSpeed();
  markSelection();
  updatePlayheads();
}

function niceStep(span, target) {
  const raw = span / target;
  const p = Math.pow(10, Math.floor(Math.log10(raw)));
  for (const m of [1, 2, 5, 10]) if (m * p >= raw) return m * p;
  return 10 * p;
}

function activate(node, action) {
  node.addEventListener("click", action);
  node.addEventListener("keydown", (ev) => { if (ev.key === "Enter" || ev.key === " ") { ev.preventDefault(); action(); } });
}

// Map projection of the drive frame: x right, z forward = up on the page.
let project = null;

function renderMap() {
  const map = $("map");
  map.replaceChildren();
  const t = state.trajectory;
  const W = 640, H = 420, pad = 34;
  const events = driveEvents();
  const xs = t ? [...t.x] : [], zs = t ? [...t.z] : [];
  for (const e of events) { xs.push(e.start_x, e.end_x); zs.push(e.start_z, e.end_z); }
  if (!xs.length) {
    map.append(svg("text", { x: W / 2, y: H / 2, "text-anchor": "middle", class: "axis-label" }, "No trajectory for this drive."));
    project = null;
    return;
  }
  let [x0, x1, z0, z1] = [Math.min(...xs), Math.max(...xs), Math.min(...zs), Math.max(...zs)];
  const span = Math.max(x1 - x0, z1 - z0, 20);
  const scale = Math.min((W - 2 * pad) / Math.max(x1 - x0, span * 0.2), (H - 2 * pad) / Math.max(z1 - z0, span * 0.2));
  const cx = (x0 + x1) / 2, cz = (z0 + z1) / 2;
  project = (x, z) => [W / 2 + (x - cx) * scale, H / 2 - (z - cz) * scale];

  // A metric grid and a scale bar, so that distances read off the map.
  const step = niceStep(Math.max(W, H) / scale, 8);
  const grid = svg("g", { class: "grid" });
  const [wx0, wx1] = [cx - W / 2 / scale, cx + W / 2 / scale];
  const [wz0, wz1] = [cz - H / 2 / scale, cz + H / 2 / scale];
  for (let x = Math.ceil(wx0 / step) * step; x <= wx1; x += step) { const [px] = project(x, 0); grid.append(svg("line", { x1: px, y1: 0, x2: px, y2: H })); }
  for (let z = Math.ceil(wz0 / step) * step; z <= wz1; z += step) { const [, py] = project(0, z); grid.append(svg("line", { x1: 0, y1: py, x2: W, y2: py })); }
  map.append(grid);
  const bar = step * scale;
  map.append(svg("line", { class: "scale", x1: 12, y1: H - 14, x2: 12 + bar, y2: H - 14 }));
  map.append(svg("text", { class: "axis-label", x: 12, y: H - 20 }, `${step >= 1000 ? `${step / 1000} km` : `${step} m`}`));

  if (t && t.x.length) {
    const points = t.x.map((x, i) => project(x, t.z[i]).map((v) => v.toFixed(1)).join(",")).join(" ");
    map.append(svg("polyline", { class: "trajectory", points }));
    // The selected event's stretch of road.
    const sel = state.selected && state.selected.drive === state.driveId ? state.selected : null;
    if (sel && sel.start !== null) {
      const idx = t.t.map((tt, i) => [tt, i]).filter(([tt]) => tt >= sel.start && tt <= (sel.end ?? sel.start)).map(([, i]) => i);
      if (idx.length > 1) map.append(svg("polyline", { class: "trajectory-selected", points: idx.map((i) => project(t.x[i], t.z[i]).join(",")).join(" ") }));
      for (const track of sel.tracks || []) {
        if (track.x.length < 2) continue;
        const colour = track.class === "pedestrian" ? "#d62728" : track.class === "cyclist" ? "#2ca02c" : "#ff7f0e";
        const line = svg("polyline", { class: "actor", stroke: colour, points: track.x.map((x, i) => project(x, track.z[i]).join(",")).join(" ") });
        line.append(svg("title", {}, `track #${track.id} (${track.class})`));
        map.append(line);
      }
    }
    const [sx, sy] = project(t.x[0], t.z[0]);
    map.append(svg("circle", { class: "start", cx: sx, cy: sy, r: 6 }));
    map.append(svg("text", { class: "axis-label", x: sx + 9, y: sy + 4 }, "start"));
    const last = t.x.length - 1;
    const [ex, ey] = project(t.x[last], t.z[last]);
    map.append(svg("rect", { class: "end", x: ex - 5, y: ey - 5, width: 10, height: 10 }));
  }

  // Events that start at one place (a stop, then the pull-away) are fanned
  // out around it with a leader line, so that each can be clicked.
  const placed = [];
  for (const e of events) {
    const [tx, ty] = project(e.start_x, e.start_z);
    const crowd = placed.filter(([qx, qy]) => Math.hypot(qx - tx, qy - ty) < 14).length;
    placed.push([tx, ty]);
    let [px, py] = [tx, ty];
    if (crowd > 0) {
      const angle = -Math.PI / 2 + (crowd - 1) * 2.4;
      px += 20 * Math.cos(angle);
      py += 20 * Math.sin(angle);
      map.append(svg("line", { class: "leader", x1: tx, y1: ty, x2: px, y2: py }));
    }
    const key = keyOf(e);
    const g = svg("g", { class: "marker", "data-key": key, tabindex: 0, role: "button", transform: `translate(${px.toFixed(1)},${py.toFixed(1)})` });
    g.setAttribute("aria-label", `${e.type} at ${timeSpan(e)}`);
    g.append(svg("title", {}, `${e.type} #${e.id}, ${timeSpan(e)}`));
    if (key === state.selectedKey) g.append(svg("circle", { class: "halo", r: 15 }));
    g.append(svg("circle", { r: key === state.selectedKey ? 9 : 7, fill: typeColour(e.type) }));
    activate(g, () => selectEvent(key));
    map.append(g);
  }
  map.append(svg("circle", { id: "map-car", class: "car", r: 6, cx: -100, cy: -100 }));
}

function driveSpan() {
  const d = state.drives.get(state.driveId);
  const t = state.trajectory;
  const last = t && t.t.length ? t.t[t.t.length - 1] : 0;
  return Math.max(d ? d.duration : 0, last, ...driveEvents().map((e) => e.end ?? 0), 1);
}

function timeAxis(node, x, width, y, span) {
  node.append(svg("line", { class: "axis", x1: x, y1: y, x2: x + width, y2: y }));
  const step = niceStep(span, 10);
  for (let s = 0; s <= span + 1e-9; s += step) {
    const px = x + (s / span) * width;
    node.append(svg("line", { class: "axis", x1: px, y1: y, x2: px, y2: y + 4 }));
    node.append(svg("text", { x: px, y: y + 15, "text-anchor": "middle" }, driveClock(s).replace(/\.\d$/, "")));
  }
}

// Intervals where the car stood, from the trajectory's speed.
function stoppedIntervals() {
  const t = state.trajectory;
  const out = [];
  if (!t) return out;
  let from = null;
  for (let i = 0; i < t.t.length; i++) {
    const still = t.speed[i] < 0.5;
    if (still && from === null) from = t.t[i];
    if (!still && from !== null) { out.push([from, t.t[i]]); from = null; }
  }
  if (from !== null) out.push([from, t.t[t.t.length - 1]]);
  return out;
}

const PLOT_LEFT = 150, PLOT_WIDTH = 830;

function renderTimeline() {
  const node = $("timeline");
  node.replaceChildren();
  const events = driveEvents();
  const types = [...new Set(events.map((e) => e.type))].sort();
  const lane = 20, top = 6;
  const height = top + Math.max(types.length, 1) * lane + 26;
  node.setAttribute("viewBox", `0 0 1000 ${height}`);
  const span = driveSpan();
  const xOf = (s) => PLOT_LEFT + (s / span) * PLOT_WIDTH;
  for (const [a, b] of stoppedIntervals()) node.append(svg("rect", { class: "stopped", x: xOf(a), y: top, width: Math.max(1, xOf(b) - xOf(a)), height: Math.max(types.length, 1) * lane }));
  types.forEach((type, i) => {
    const y = top + i * lane;
    node.append(svg("rect", { class: "lane", x: PLOT_LEFT, y: y + 2, width: PLOT_WIDTH, height: lane - 4, opacity: 0.5 }));
    const label = svg("text", { x: PLOT_LEFT - 8, y: y + lane / 2 + 4, "text-anchor": "end" }, type.length > 24 ? `${type.slice(0, 23)}…` : type);
    label.append(svg("title", {}, type));
    node.append(label);
  });
  if (!types.length) node.append(svg("text", { x: PLOT_LEFT, y: top + 14 }, "No events in this drive's log."));
  for (const e of events) {
    if (e.start === null) continue;
    const key = keyOf(e);
    const y = top + types.indexOf(e.type) * lane + 3;
    const x = xOf(e.start);
    const bar = svg("rect", { class: "bar", "data-key": key, x, y, width: Math.max(4, xOf(e.end ?? e.start) - x), height: lane - 6, rx: 3, fill: typeColour(e.type), tabindex: 0, role: "button" });
    bar.append(svg("title", {}, `${e.type} #${e.id}, ${timeSpan(e)}`));
    activate(bar, () => selectEvent(key));
    node.append(bar);
  }
  timeAxis(node, PLOT_LEFT, PLOT_WIDTH, top + Math.max(types.length, 1) * lane + 2, span);
  node.append(svg("line", { id: "timeline-playhead", class: "playhead", x1: -10, x2: -10, y1: top, y2: top + Math.max(types.length, 1) * lane }));
}

function renderSpeed() {
  const node = $("speed");
  node.replaceChildren();
  const t = state.trajectory;
  const top = 8, height = 140;
  const span = driveSpan();
  const xOf = (s) => PLOT_LEFT + (s / span) * PLOT_WIDTH;
  const maxKmh = Math.max(10, ...(t ? t.speed.map((v) => v * 3.6) : [0]));
  const yStep = niceStep(maxKmh, 4);
  const yMax = Math.ceil(maxKmh / yStep) * yStep;
  const yOf = (v) => top + height - (v / yMax) * height;
  for (const [a, b] of stoppedIntervals()) node.append(svg("rect", { class: "stopped", x: xOf(a), y: top, width: Math.max(1, xOf(b) - xOf(a)), height }));
  for (const e of driveEvents()) {
    if (e.start === null) continue;
    const band = svg("rect", { class: "band", "data-key": keyOf(e), x: xOf(e.start), y: top, width: Math.max(2, xOf(e.end ?? e.start) - xOf(e.start)), height, fill: typeColour(e.type) });
    band.append(svg("title", {}, `${e.type} #${e.id}`));
    node.append(band);
  }
  for (let v = 0; v <= yMax + 1e-9; v += yStep) {
    node.append(svg("line", { class: "axis", x1: PLOT_LEFT - 4, y1: yOf(v), x2: PLOT_LEFT, y2: yOf(v) }));
    node.append(svg("text", { x: PLOT_LEFT - 8, y: yOf(v) + 4, "text-anchor": "end" }, `${v}`));
  }
  node.append(svg("text", { x: PLOT_LEFT - 40, y: top + height / 2, "text-anchor": "middle", transform: `rotate(-90 ${PLOT_LEFT - 40} ${top + height / 2})` }, "km/h"));
  node.append(svg("line", { class: "axis", x1: PLOT_LEFT, y1: top, x2: PLOT_LEFT, y2: top + height }));
  if (t && t.t.length > 1) {
    node.append(svg("polyline", { class: "line", points: t.t.map((s, i) => `${xOf(s).toFixed(1)},${yOf(t.speed[i] * 3.6).toFixed(1)}`).join(" ") }));
  }
  timeAxis(node, PLOT_LEFT, PLOT_WIDTH, top + height, span);
  node.append(svg("line", { id: "speed-playhead", class: "playhead", x1: -10, x2: -10, y1: top, y2: top + height }));
}

function updatePlayheads() {
  const s = videoDriveTime();
  const span = driveSpan();
  const x = s === null || !state.selected || state.selected.drive !== state.driveId ? -10 : PLOT_LEFT + (s / span) * PLOT_WIDTH;
  for (const id of ["timeline-playhead", "speed-playhead"]) {
    const line = $(id);
    if (line) { line.setAttribute("x1", x); line.setAttribute("x2", x); }
  }
  const car = $("map-car");
  const t = state.trajectory;
  if (!car || !project || !t || !t.t.length || x < 0) { if (car) car.setAttribute("cx", -100); return; }
  // The car's place at that time, between the two samples around it.
  let i = 0;
  while (i + 1 < t.t.length && t.t[i + 1] < s) i++;
  const j = Math.min(i + 1, t.t.length - 1);
  const u = t.t[j] > t.t[i] ? Math.min(1, Math.max(0, (s - t.t[i]) / (t.t[j] - t.t[i]))) : 0;
  const [px, py] = project(t.x[i] + (t.x[j] - t.x[i]) * u, t.z[i] + (t.z[j] - t.z[i]) * u);
  car.setAttribute("cx", px);
  car.setAttribute("cy", py);
}

// --- driving habits -------------------------------------------------------------

function summaryBlock(title, s) {
  const block = el("div", { class: "summary" }, el("h3", { class: "muted", text: title }));
  const figure = (value, label) => el("div", { class: "figure" }, el("div", { class: "value", text: value }), el("div", { class: "label", text: label }));
  block.append(el("div", { class: "figures" },
    figure(`${(s.distance / 1000).toFixed(2)} km`, "distance"),
    figure(duration(s.duration), "time"),
    figure(duration(s.driving), "driving"),
    figure(duration(s.stopped), "stopped"),
    figure(s.per_hour.toFixed(1), "events per hour"),
    figure(s.per_100km.toFixed(1), "events per 100 km")));
  const counts = el("ul", { class: "counts" });
  const most = Math.max(1, ...Object.values(s.by_type));
  for (const [type, n] of Object.entries(s.by_type)) {
    const bar = el("span", { class: "bar" });
    bar.style.setProperty("--type-colour", typeColour(type));
    bar.style.width = `${(100 * n) / most}%`;
    const name = el("span", { class: "name", text: type, title: type });
    counts.append(el("li", {}, name, el("span", {}, bar), el("span", { class: "n", text: String(n) })));
  }
  if (!s.events) counts.append(el("li", { class: "muted", text: "no events" }));
  block.append(counts);
  return block;
}

function renderSummary(drive) {
  $("summary-drive").replaceChildren(summaryBlock(`Drive ${drive.id}: ${drive.summary.events} events`, drive.summary));
}

// --- start ------------------------------------------------------------------------

let debounce = null;
function filtersChanged() {
  clearTimeout(debounce);
  debounce = setTimeout(loadEvents, 150);
}

async function start() {
  let drives, summary;
  try {
    [drives, summary] = await Promise.all([getJson("/api/drives"), getJson("/api/summary")]);
  } catch (err) {
    setStatus(`Cannot read the diary: ${err.message}`);
    return;
  }
  for (const d of drives) state.drives.set(d.id, d);
  $("diary-name").textContent = `${drives.length} drive${drives.length === 1 ? "" : "s"}, ${summary.events} events, ${(summary.distance / 1000).toFixed(1)} km`;
  for (const type of Object.keys(summary.by_type)) $("f-type").append(el("option", { value: type, text: type }));
  for (const d of drives) {
    const when = d.wall_start ? dateFormat.format(new Date(d.wall_start)) : "unknown time";
    $("f-drive").append(el("option", { value: String(d.id), text: `${d.id}: ${when}` }));
  }
  if (drives.length > 1) $("summary-all").replaceChildren(summaryBlock(`All ${drives.length} drives`, summary));
  const form = $("filters");
  form.addEventListener("input", filtersChanged);
  form.addEventListener("change", filtersChanged);
  form.addEventListener("submit", (ev) => ev.preventDefault());
  form.addEventListener("reset", () => setTimeout(loadEvents, 0));
  $("clip").addEventListener("timeupdate", updatePlayheads);
  $("clip").addEventListener("seeked", updatePlayheads);
  await loadEvents();
  document.body.dataset.ready = "true";
}

document.addEventListener("DOMContentLoaded", start);
