// The diary viewer as a driver's review app: the review list (newest first,
// by day and drive, a picture from each clip), the player with the event's
// stretch on its scrubber and the review marks, what happened in words, the
// drive's timeline and speed (click to watch that moment), the map, and the
// habits by week and month. Everything the diary holds is put into the page
// as text (textContent, attribute values, createElement): an event name a
// user taught is data, never markup, whatever characters it has.
"use strict";

const SVG_NS = "http://www.w3.org/2000/svg";

// The recogniser's own event types, in words and colours; a taught name is
// the driver's own word and shows as it was given.
const TYPE_WORDS = {
  "overtake": "Overtook a vehicle",
  "overtaken": "Overtaken by a vehicle",
  "sudden-stop-pedestrian": "Sudden stop for a pedestrian",
  "sudden-stop-vehicle": "Sudden stop for a vehicle",
  "sudden-acceleration": "Sudden acceleration",
  "long-stopping": "Long stop",
  "cut-in": "A vehicle cut in",
  "tailgating": "Following too close",
  "near-collision": "Near collision",
};
const TYPE_COLOURS = {
  "overtake": "#1f77b4",
  "overtaken": "#17becf",
  "sudden-stop-pedestrian": "#d62728",
  "sudden-stop-vehicle": "#ff7f0e",
  "sudden-acceleration": "#9467bd",
  "long-stopping": "#6c757d",
  "cut-in": "#8c564b",
  "tailgating": "#e377c2",
  "near-collision": "#b3261e",
};
const HARD_BRAKES = new Set(["sudden-stop-pedestrian", "sudden-stop-vehicle", "near-collision"]);
const CAUSE_WORDS = { pedestrian: "a pedestrian", vehicle: "a vehicle", cyclist: "a cyclist" };
const MARK_WORDS = { "reviewed": "Reviewed", "false-alarm": "False alarm" };
// Rates are shown only with this much driving behind them.
const RATE_MIN_DRIVING_S = 30 * 60;
const RATE_MIN_DISTANCE_M = 20000;

const state = {
  drives: new Map(),     // id -> drive
  all: [],               // every event, for the habits
  events: [],            // the server-side filtered events
  shown: [],             // the review list, in its order
  selectedKey: null,     // "drive:id"
  selected: null,        // the selected event's details
  driveId: null,         // the drive the map, timeline and speed show
  trajectory: null,      // that drive's trajectory columns
  stretches: [],         // marked stretches of every drive
  clip: null,            // the playing clip: { url, path, offset, streamStart, streamEnd }
  loadSeq: 0,
  period: "week",
};

const $ = (id) => document.getElementById(id);

function typeColour(type) {
  if (TYPE_COLOURS[type]) return TYPE_COLOURS[type];
  let h = 0;
  for (const ch of type) h = (h * 31 + ch.codePointAt(0)) % 360;
  return `hsl(${h}, 55%, 45%)`;
}
const typeWords = (type) => TYPE_WORDS[type] || type;
const keyOf = (e) => `${e.drive}:${e.id}`;
// Each drive numbers its events from 1: the drive makes the name unique.
const eventName = (e) => `drive ${e.drive}, event ${e.id}`;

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

// The one write: the server takes it only with the viewer's own header,
// from this page's origin.
async function postMark(body) {
  const r = await fetch("/api/marks", {
    method: "POST",
    headers: { "Content-Type": "application/json", "X-PPD-Viewer": "mark", Accept: "application/json" },
    body: JSON.stringify(body),
  });
  const answer = await r.json().catch(() => ({}));
  if (!r.ok) throw new Error(answer.error || `marking: HTTP ${r.status}`);
  return answer;
}

function setStatus(text) { $("status").textContent = text || ""; }

// --- words for people -----------------------------------------------------------

// The browser's own time zone and language.
const clockFormat = new Intl.DateTimeFormat(undefined, { hour: "2-digit", minute: "2-digit", second: "2-digit", hour12: false });
const shortClock = new Intl.DateTimeFormat(undefined, { hour: "2-digit", minute: "2-digit", hour12: false });
const dayFormat = new Intl.DateTimeFormat(undefined, { weekday: "long", day: "numeric", month: "long", year: "numeric" });
const dateFormat = new Intl.DateTimeFormat(undefined, { weekday: "short", day: "numeric", month: "short", year: "numeric", hour: "2-digit", minute: "2-digit", hour12: false });
const monthFormat = new Intl.DateTimeFormat(undefined, { month: "long", year: "numeric" });
const shortDay = new Intl.DateTimeFormat(undefined, { day: "numeric", month: "short" });

function clock(iso) { return iso ? clockFormat.format(new Date(iso)) : null; }

function driveClock(s) {
  if (s === null || s === undefined || !isFinite(s)) return "?";
  const total = Math.max(0, s);
  const m = Math.floor(total / 60), sec = total - m * 60;
  return `${m}:${sec.toFixed(1).padStart(4, "0")}`;
}

function timeSpan(e) {
  const a = clock(e.wall_start), b = clock(e.wall_end);
  if (a) return b && b !== a ? `${a}–${b}` : a;
  return `${driveClock(e.start)}–${driveClock(e.end)} into the drive`;
}

function duration(s) {
  const t = Math.round(s || 0);
  const h = Math.floor(t / 3600), m = Math.floor(t / 60) % 60, sec = t % 60;
  if (h > 0) return `${h} h ${String(m).padStart(2, "0")} min`;
  return m > 0 ? `${m} min ${String(sec).padStart(2, "0")} s` : `${sec} s`;
}

function distance(m) {
  if (m === null || m === undefined || !isFinite(m)) return "?";
  return m >= 1000 ? `${(m / 1000).toFixed(1)} km` : `${Math.round(m / 10) * 10} m`;
}
const intoDrive = (e) => (e.into_drive === null || e.into_drive === undefined ? `${driveClock(e.start)} into the drive` : `${distance(e.into_drive)} into the drive`);
const kmh = (ms) => `${(ms * 3.6).toFixed(0)} km/h`;
const hasCause = (e) => e.cause && e.cause !== "none";
const dayOf = (e) => (e.wall_start ? dayFormat.format(new Date(e.wall_start)) : "Day unknown");

function driveLine(d) {
  if (!d) return "";
  const when = d.wall_start ? shortClock.format(new Date(d.wall_start)) : "time unknown";
  const who = [d.vehicle, d.driver].filter((v) => v).join(", ");
  return `Drive ${d.id}${who ? ` (${who})` : ""} · ${when} · ${distance(d.distance)} · ${duration(d.duration)}`;
}

// What a card shows, for the search: the search matches the page.
function shownText(e) {
  return [typeWords(e.type), e.type, timeSpan(e), dayOf(e), intoDrive(e), eventName(e), kmh(e.mean_speed),
    hasCause(e) ? `cause ${e.cause}` : "", e.mark ? MARK_WORDS[e.mark] : "not reviewed",
    e.clips.some((c) => c.url) ? "" : "no clip", driveLine(state.drives.get(e.drive))].join(" \n ").toLowerCase();
}

// --- the review list ----------------------------------------------------------

function filterQuery() {
  const q = new URLSearchParams();
  if ($("f-type").value) q.set("type", $("f-type").value);
  if ($("f-vehicle").value) q.set("vehicle", $("f-vehicle").value);
  if ($("f-drive").value) q.set("drive", $("f-drive").value);
  // datetime-local is local time; the API takes Unix seconds.
  for (const [field, name] of [["f-from", "from"], ["f-to", "to"]]) {
    const v = $(field).value;
    if (v) q.set(name, String(new Date(v).getTime() / 1000));
  }
  if ($("f-speed").value !== "") q.set("min_speed", $("f-speed").value);
  return q;
}

// Newest first: by wall clock, then by drive and drive time.
function newestFirst(a, b) {
  const ta = a.wall_start ? Date.parse(a.wall_start) : null, tb = b.wall_start ? Date.parse(b.wall_start) : null;
  if (ta !== null && tb !== null && ta !== tb) return tb - ta;
  if (a.drive !== b.drive) return b.drive - a.drive;
  return (b.start ?? 0) - (a.start ?? 0) || b.id - a.id;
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
  const wanted = $("f-drive").value ? Number($("f-drive").value) : null;
  let drive = wanted ?? state.driveId;
  if (drive === null || (!wanted && !state.shown.some((e) => e.drive === drive) && state.shown.length)) drive = state.shown.length ? state.shown[0].drive : firstDriveId();
  if (drive !== null) await showDrive(drive);
  else renderDriveViews();
}

function firstDriveId() {
  const ids = [...state.drives.keys()];
  return ids.length ? Math.max(...ids) : null;
}

function applyLocalFilters() {
  const terms = $("f-text").value.trim().toLowerCase().split(/\s+/).filter(Boolean);
  const show = $("f-show").value;
  state.shown = state.events.filter((e) => {
    if (show === "unreviewed" && e.mark) return false;
    if ((show === "reviewed" || show === "false-alarm") && e.mark !== show) return false;
    if (!terms.length) return true;
    const text = shownText(e);
    return terms.every((t) => text.includes(t));
  }).sort(newestFirst);
}

function cardLines(e) {
  const lines = [el("span", { class: "line", text: `${timeSpan(e)} · ${intoDrive(e)}` })];
  const bits = [kmh(e.mean_speed)];
  if (hasCause(e)) bits.push(`cause: ${CAUSE_WORDS[e.cause] || e.cause}`);
  if (e.stop_distance > 0) bits.push(`stopped in ${e.stop_distance.toFixed(1)} m`);
  lines.push(el("span", { class: "line", text: bits.join(" · ") }));
  const badges = el("span", { class: "line" });
  if (e.mark) badges.append(el("span", { class: `badge ${e.mark}`, text: MARK_WORDS[e.mark] }));
  if (!e.clips.some((c) => c.url)) badges.append(el("span", { class: "badge no-clip", text: "no clip" }));
  badges.append(el("span", { class: "muted", text: eventName(e) }));
  lines.push(badges);
  return lines;
}

function eventCard(e) {
  const button = el("button", { type: "button", class: "event-card", "data-key": keyOf(e), "data-type": e.type });
  if (e.mark) button.dataset.mark = e.mark;
  button.style.setProperty("--type-colour", typeColour(e.type));
  const clip = e.clips.find((c) => c.url);
  const thumb = el("canvas", { class: clip ? "thumb" : "thumb none", width: 96, height: 54, "aria-hidden": "true" });
  button.append(thumb);
  const text = el("span", { class: "card-text" }, el("span", { class: "type", text: typeWords(e.type) }), ...cardLines(e));
  button.append(text);
  button.addEventListener("click", () => selectEvent(keyOf(e), { reveal: true }));
  if (clip) thumbnails.want(thumb, clip.url, clipOffset(e, clip) + Math.min(1, Math.max(0, (e.end - e.start) / 2)));
  return button;
}

function renderLog() {
  applyLocalFilters();
  const list = $("event-log");
  const nodes = [];
  let day = null, drive = null, cards = null;
  for (const e of state.shown) {
    const d = dayOf(e);
    if (d !== day) {
      day = d;
      drive = null;
      nodes.push(el("h3", { class: "day", text: d }));
    }
    if (e.drive !== drive) {
      drive = e.drive;
      nodes.push(el("p", { class: "drive-head", text: driveLine(state.drives.get(e.drive)) || `Drive ${e.drive}` }));
      cards = el("ul", { class: "cards", "data-day": d, "data-drive": String(e.drive) });
      nodes.push(cards);
    }
    cards.append(el("li", {}, eventCard(e)));
  }
  thumbnails.reset();
  list.replaceChildren(...nodes);
  thumbnails.observe(list);
  updateCount();
  if (!state.shown.length) list.append(el("p", { class: "muted", text: "No events match. Clear the search or the filters to see them all." }));
  markSelection();
}

function updateCount() {
  const n = state.shown.length, all = state.events.length;
  const unreviewed = state.shown.filter((e) => !e.mark).length;
  $("log-count").textContent = n === 0 ? "· nothing matches" : `· ${n}${n < all ? ` of ${all}` : ""} event${n === 1 ? "" : "s"}, ${unreviewed} to review`;
}

function markSelection() {
  for (const node of document.querySelectorAll("[data-key]")) {
    const on = node.getAttribute("data-key") === state.selectedKey;
    node.classList.toggle("selected", on);
    if (node.classList.contains("event-card")) node.setAttribute("aria-pressed", on ? "true" : "false");
  }
  const marker = document.querySelector("#map .marker.selected");
  if (marker) marker.parentNode.append(marker);
}

// --- pictures from the clips ------------------------------------------------------

// One hidden video grabs the cards' pictures one at a time, as they scroll
// into view: a frame from the clip at the event, drawn into the card. No
// server work, no network beyond the clip itself.
const thumbnails = (() => {
  const queue = [];
  const wanted = new WeakMap();
  let busy = false, observer = null, grabber = null;
  function video() {
    if (!grabber) {
      grabber = document.createElement("video");
      grabber.muted = true;
      grabber.preload = "auto";
      grabber.playsInline = true;
    }
    return grabber;
  }
  function once(target, names, ms) {
    return new Promise((resolve) => {
      const done = (ev) => { clearTimeout(timer); for (const n of names) target.removeEventListener(n, done); resolve(ev ? ev.type : "timeout"); };
      const timer = setTimeout(() => done(null), ms);
      for (const n of names) target.addEventListener(n, done);
    });
  }
  async function pump() {
    if (busy) return;
    busy = true;
    while (queue.length) {
      const { canvas, url, at } = queue.shift();
      if (!canvas.isConnected) continue;
      const v = video();
      if (v.getAttribute("src") !== url) {
        v.setAttribute("src", url);
        if ((await once(v, ["loadeddata", "error"], 6000)) !== "loadeddata") { canvas.classList.add("none"); continue; }
      }
      v.currentTime = Math.min(at, Math.max(0, (v.duration || at) - 0.1));
      if ((await once(v, ["seeked", "error"], 6000)) !== "seeked") { canvas.classList.add("none"); continue; }
      try {
        canvas.getContext("2d").drawImage(v, 0, 0, canvas.width, canvas.height);
        canvas.dataset.picture = "true";
      } catch (_) {
        canvas.classList.add("none");
      }
    }
    busy = false;
    document.body.dataset.thumbnails = "done";
  }
  return {
    want(canvas, url, at) { wanted.set(canvas, { canvas, url, at }); },
    reset() { if (observer) observer.disconnect(); queue.length = 0; },
    observe(root) {
      document.body.dataset.thumbnails = "busy";
      observer = new IntersectionObserver((entries) => {
        for (const entry of entries) {
          if (!entry.isIntersecting) continue;
          observer.unobserve(entry.target);
          const job = wanted.get(entry.target);
          if (job) queue.push(job);
        }
        pump();
      }, { rootMargin: "200px" });
      let any = false;
      for (const c of root.querySelectorAll("canvas.thumb")) if (wanted.has(c)) { observer.observe(c); any = true; }
      if (!any) document.body.dataset.thumbnails = "done";
    },
  };
})();

// --- one event ----------------------------------------------------------------

function clipOffset(e, clip) {
  return e.stream_start !== null && clip.stream_start !== null ? Math.max(0, e.stream_start - clip.stream_start) : 0;
}

async function selectEvent(key, { reveal = false, seekTo = null } = {}) {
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
  renderPlayer(e);
  renderDetails(e);
  playClip(e, seekTo);
  const card = document.querySelector(`.event-card[data-key="${CSS.escape(key)}"]`);
  if (card) revealCard(card);
  // On a phone the player sits above the list: bring it to the screen.
  if (reveal) {
    const player = $("player");
    const box = player.getBoundingClientRect();
    if (box.top < 0 || box.bottom > window.innerHeight) player.scrollIntoView({ block: "start" });
  }
}

// The card in view: inside the list where the list scrolls by itself (a
// wide screen), else on the page below the player.
function revealCard(card) {
  const list = $("event-log");
  if (list.scrollHeight > list.clientHeight + 1) {
    const c = card.getBoundingClientRect(), l = list.getBoundingClientRect();
    const header = 32;  // the day's heading stays at the list's top
    if (c.top < l.top + header) list.scrollTop -= l.top + header - c.top;
    else if (c.bottom > l.bottom) list.scrollTop += c.bottom - l.bottom + 4;
  } else {
    card.scrollIntoView({ block: "nearest" });
  }
}

function renderPlayer(e) {
  const player = $("player");
  player.dataset.empty = "false";
  const title = $("player-title");
  title.textContent = typeWords(e.type);
  title.style.color = typeColour(e.type);
  $("player-when").textContent = `${e.wall_start ? dateFormat.format(new Date(e.wall_start)) : timeSpan(e)} · ${intoDrive(e)} · ${eventName(e)}`;
  player.style.setProperty("--type-colour", typeColour(e.type));
  $("scrub-event").style.setProperty("--type-colour", typeColour(e.type));
  renderMarkButtons(e.mark);
  const i = state.shown.findIndex((x) => keyOf(x) === keyOf(e));
  $("prev").disabled = i <= 0;
  $("next").disabled = i < 0 || i >= state.shown.length - 1;
}

function renderMarkButtons(mark) {
  $("mark-reviewed").setAttribute("aria-pressed", mark === "reviewed" ? "true" : "false");
  $("mark-false").setAttribute("aria-pressed", mark === "false-alarm" ? "true" : "false");
}

function renderDetails(e) {
  $("details-empty").hidden = true;
  const rows = [
    ["What", typeWords(e.type) + (TYPE_WORDS[e.type] ? "" : " (a name you taught)")],
    ["When", e.wall_start ? `${dayOf(e)}, ${timeSpan(e)}` : timeSpan(e)],
    ["Where", `${intoDrive(e)} (${driveClock(e.start)} of drive ${e.drive})`],
    ["Speed", `${kmh(e.mean_speed)} on average over ${e.distance.toFixed(0)} m`],
    ["Because of", hasCause(e) ? CAUSE_WORDS[e.cause] || e.cause : "nothing else: the car alone"],
  ];
  if (e.stop_distance > 0) rows.push(["Stopped in", `${e.stop_distance.toFixed(1)} m`]);
  if (e.peak_deceleration > 0) rows.push(["Hardest braking", `${e.peak_deceleration.toFixed(1)} m/s² (${(e.peak_deceleration / 9.81).toFixed(2)} g)`]);
  rows.push(["Sure", `${(e.confidence * 100).toFixed(0)} %${e.complete ? "" : " (still growing)"}`]);
  if (e.tracks.length) rows.push(["Others involved", e.tracks.map((t) => `${t.class}${t.vehicle_type && t.vehicle_type !== "none" ? ` (${t.vehicle_type})` : ""} #${t.id}`).join(", ")]);
  rows.push(["Your review", e.mark ? MARK_WORDS[e.mark] : "not reviewed yet"]);
  rows.push(["Clip", e.clips.length ? e.clips.map((c) => c.path).join(", ") : "none kept"]);
  $("details").replaceChildren(...rows.flatMap(([k, v]) => [el("dt", { text: k }), el("dd", { text: v })]));
}

function showClipMessage(text) {
  const m = $("clip-message");
  m.textContent = text || "";
  m.hidden = !text;
}

function playClip(e, seekTo) {
  const video = $("clip");
  const note = $("video-note");
  const download = $("download");
  const clip = e.clips.find((c) => c.url);
  showClipMessage("");
  if (!clip) {
    video.pause();
    video.removeAttribute("src");
    video.load();
    state.clip = null;
    download.hidden = true;
    const text = e.clips.length ? "This event's clip is outside the served clip folder, so it cannot be shown." : "No clip was kept for this event.";
    note.textContent = text;
    showClipMessage(text);
    updateScrubber();
    return;
  }
  const offset = clipOffset(e, clip);
  state.clip = { url: clip.url, path: clip.path, offset, streamStart: clip.stream_start, streamEnd: clip.stream_end, event: e };
  download.hidden = false;
  download.setAttribute("href", clip.url);
  download.setAttribute("download", clip.path.split("/").pop());
  note.textContent = `${clip.path}: the event starts ${offset.toFixed(1)} s in.`;
  const at = seekTo ?? offset;
  const start = () => {
    video.currentTime = at;
    video.play().catch((err) => { if (err.name !== "AbortError") note.textContent = `Press play to watch (${err.message})`; });
  };
  if (video.getAttribute("src") === clip.url && video.readyState >= 1) {
    start();
  } else {
    video.addEventListener("loadedmetadata", start, { once: true });
    video.setAttribute("src", clip.url);
    video.load();
  }
}

// Why a clip does not play, in words: missing, refused, or not a video.
async function clipFailed() {
  const c = state.clip;
  if (!c) return;
  let why = "the browser cannot play it (a format it does not know, or a damaged file)";
  try {
    const r = await fetch(c.url, { method: "HEAD" });
    if (r.status === 404) why = "the file is missing from the clip folder";
    else if (!r.ok) why = `the server refused it (HTTP ${r.status})`;
  } catch (_) {
    why = "the server cannot be reached";
  }
  if (state.clip !== c) return;
  showClipMessage(`The clip ${c.path} cannot be played: ${why}.`);
  $("video-note").textContent = `The clip cannot be played: ${why}.`;
}

// Drive time shown by the video.
function videoDriveTime() {
  const c = state.clip;
  if (!c || !state.selected || state.selected.start === null) return null;
  return state.selected.start + ($("clip").currentTime - c.offset);
}

function updateScrubber() {
  const video = $("clip");
  const c = state.clip;
  const span = video.duration && isFinite(video.duration) ? video.duration : c && c.streamEnd !== null && c.streamStart !== null ? c.streamEnd - c.streamStart : 0;
  const band = $("scrub-event"), head = $("scrub-head");
  if (!c || !(span > 0)) { band.style.width = "0"; head.style.left = "0"; return; }
  const e = c.event;
  const from = c.offset, to = c.offset + Math.max(0, (e.end ?? e.start) - e.start);
  band.style.left = `${(100 * Math.min(from, span)) / span}%`;
  band.style.width = `${Math.max(0.8, (100 * (Math.min(to, span) - Math.min(from, span))) / span)}%`;
  head.style.left = `${(100 * Math.min(video.currentTime, span)) / span}%`;
  $("scrubber").setAttribute("aria-valuenow", String(Math.round((100 * video.currentTime) / span)));
}

function scrubTo(ev) {
  const video = $("clip");
  if (!state.clip || !(video.duration > 0)) return;
  const box = $("scrubber").getBoundingClientRect();
  video.currentTime = Math.max(0, Math.min(1, (ev.clientX - box.left) / box.width)) * video.duration;
}

// Watch drive time `t` (s): in the playing clip if it holds it, else in the
// clip of an event that does, else say there is no video there.
function watchDriveTime(t) {
  const inClip = (e, clip) => {
    const shift = (e.stream_start ?? e.start) - e.start;  // stream time minus drive time
    const from = clip.stream_start - shift, to = clip.stream_end - shift;
    return clip.stream_start !== null && clip.stream_end !== null && t >= from && t <= to ? t + shift - clip.stream_start : null;
  };
  const c = state.clip;
  if (c && c.event.drive === state.driveId) {
    const at = inClip(c.event, { stream_start: c.streamStart, stream_end: c.streamEnd });
    if (at !== null) { $("clip").currentTime = at; $("clip").play().catch(() => {}); return; }
  }
  for (const e of driveEvents()) {
    for (const clip of e.clips) {
      if (!clip.url) continue;
      const at = inClip(e, clip);
      if (at !== null) { selectEvent(keyOf(e), { seekTo: at }); return; }
    }
  }
  setStatus(`No video at ${driveClock(t)} of this drive: clips are kept around events only.`);
  setTimeout(() => setStatus(""), 4000);
}

async function setMark(kind) {
  const e = state.selected;
  if (!e) return;
  const next = e.mark === kind ? null : kind;  // pressing it again takes it away
  try {
    await postMark({ drive: e.drive, event: e.id, mark: next });
  } catch (err) {
    setStatus(err.message);
    return;
  }
  e.mark = next;
  for (const list of [state.events, state.all]) for (const x of list) if (keyOf(x) === keyOf(e)) x.mark = next;
  renderMarkButtons(next);
  renderDetails(e);
  const card = document.querySelector(`.event-card[data-key="${CSS.escape(keyOf(e))}"]`);
  if (card) {
    if (next) card.dataset.mark = next; else delete card.dataset.mark;
    const text = card.querySelector(".card-text");
    text.replaceChildren(text.firstChild, ...cardLines(e));
  }
  renderTimeline();
  markSelection();
  updatePlayheads();
  renderHabits();
  updateCount();
  setStatus(next === "false-alarm" ? "Marked as a false alarm: ppd-diary teach --from-marks makes it a lesson for the recogniser." : "");
}

function step(by) {
  const i = state.shown.findIndex((x) => keyOf(x) === state.selectedKey);
  const j = i < 0 ? 0 : i + by;
  if (j >= 0 && j < state.shown.length) selectEvent(keyOf(state.shown[j]), { reveal: true });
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
  if (state.selected && state.selected.drive === state.driveId && !shown.some((e) => keyOf(e) === state.selectedKey)) shown.push(state.selected);
  return shown;
}

function renderDriveViews() {
  const d = state.drives.get(state.driveId);
  const title = d ? `${driveLine(d)}${d.wall_start ? `, ${dayFormat.format(new Date(d.wall_start))}` : ""}` : "";
  $("map-drive").textContent = d ? `drive ${d.id}` : "";
  $("drive-title").textContent = title;
  renderMap();
  renderTimeline();
  renderSpeed();
  renderStretches();
  markSelection();
  updatePlayheads();
}

function niceStep(span, target) {
  const raw = span / Math.max(1, target);
  const p = Math.pow(10, Math.floor(Math.log10(raw)));
  for (const m of [1, 2, 5, 10]) if (m * p >= raw) return m * p;
  return 10 * p;
}

function activate(node, action) {
  node.addEventListener("click", (ev) => { ev.stopPropagation(); action(); });
  node.addEventListener("keydown", (ev) => { if (ev.key === "Enter" || ev.key === " ") { ev.preventDefault(); action(); } });
}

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
    map.append(svg("text", { x: W / 2, y: H / 2, "text-anchor": "middle", class: "axis-label" }, "No path for this drive."));
    project = null;
    return;
  }
  const [x0, x1, z0, z1] = [Math.min(...xs), Math.max(...xs), Math.min(...zs), Math.max(...zs)];
  const span = Math.max(x1 - x0, z1 - z0, 20);
  const scale = Math.min((W - 2 * pad) / Math.max(x1 - x0, span * 0.2), (H - 2 * pad) / Math.max(z1 - z0, span * 0.2));
  const cx = (x0 + x1) / 2, cz = (z0 + z1) / 2;
  project = (x, z) => [W / 2 + (x - cx) * scale, H / 2 - (z - cz) * scale];

  const gridStep = niceStep(Math.max(W, H) / scale, 8);
  const grid = svg("g", { class: "grid" });
  const [wx0, wx1] = [cx - W / 2 / scale, cx + W / 2 / scale];
  const [wz0, wz1] = [cz - H / 2 / scale, cz + H / 2 / scale];
  for (let x = Math.ceil(wx0 / gridStep) * gridStep; x <= wx1; x += gridStep) { const [px] = project(x, 0); grid.append(svg("line", { x1: px, y1: 0, x2: px, y2: H })); }
  for (let z = Math.ceil(wz0 / gridStep) * gridStep; z <= wz1; z += gridStep) { const [, py] = project(0, z); grid.append(svg("line", { x1: 0, y1: py, x2: W, y2: py })); }
  map.append(grid);
  map.append(svg("line", { class: "scale", x1: 12, y1: H - 14, x2: 12 + gridStep * scale, y2: H - 14 }));
  map.append(svg("text", { class: "axis-label", x: 12, y: H - 20 }, gridStep >= 1000 ? `${gridStep / 1000} km` : `${gridStep} m`));

  if (t && t.x.length) {
    map.append(svg("polyline", { class: "trajectory", points: t.x.map((x, i) => project(x, t.z[i]).map((v) => v.toFixed(1)).join(",")).join(" ") }));
    const sel = state.selected && state.selected.drive === state.driveId ? state.selected : null;
    if (sel && sel.start !== null) {
      const idx = t.t.map((tt, i) => [tt, i]).filter(([tt]) => tt >= sel.start && tt <= (sel.end ?? sel.start)).map(([, i]) => i);
      if (idx.length > 1) map.append(svg("polyline", { class: "trajectory-selected", points: idx.map((i) => project(t.x[i], t.z[i]).join(",")).join(" ") }));
      for (const track of sel.tracks || []) {
        if (track.x.length < 2) continue;
        const colour = track.class === "pedestrian" ? "#d62728" : track.class === "cyclist" ? "#2ca02c" : "#ff7f0e";
        const line = svg("polyline", { class: "actor", stroke: colour, points: track.x.map((x, i) => project(x, track.z[i]).join(",")).join(" ") });
        line.append(svg("title", {}, `${track.class} #${track.id}`));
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
    g.setAttribute("aria-label", `${typeWords(e.type)}, ${timeSpan(e)}`);
    g.append(svg("title", {}, `${typeWords(e.type)}, ${timeSpan(e)}, ${intoDrive(e)}`));
    if (key === state.selectedKey) g.append(svg("circle", { class: "halo", r: 15 }));
    g.append(svg("circle", { r: key === state.selectedKey ? 9 : 7, fill: typeColour(e.type) }));
    activate(g, () => selectEvent(key, { reveal: true }));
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

// The plots are drawn in the pixels they are shown at, so that their text
// stays readable on a phone: a narrow plot puts its lane names above the lanes.
function plotFrame(node) {
  const width = Math.max(280, Math.round(node.getBoundingClientRect().width || 1000));
  const narrow = width < 600;
  return { width, narrow, left: narrow ? 40 : 170, right: width - 14 };
}

function timeAxis(node, frame, y, span) {
  const { left, right } = frame;
  node.append(svg("line", { class: "axis", x1: left, y1: y, x2: right, y2: y }));
  const stepS = niceStep(span, Math.max(3, Math.floor((right - left) / 70)));
  for (let s = 0; s <= span + 1e-9; s += stepS) {
    const px = left + (s / span) * (right - left);
    node.append(svg("line", { class: "axis", x1: px, y1: y, x2: px, y2: y + 4 }));
    node.append(svg("text", { x: px, y: y + 16, "text-anchor": "middle" }, driveClock(s).replace(/\.\d$/, "")));
  }
}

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

// Drive time under a pointer on a plot.
function plotTime(node, ev) {
  const f = node._frame;
  if (!f) return null;
  const box = node.getBoundingClientRect();
  const x = ((ev.clientX - box.left) / box.width) * f.width;
  if (x < f.left - 4 || x > f.right + 4) return null;
  return Math.max(0, Math.min(1, (x - f.left) / (f.right - f.left))) * driveSpan();
}

function renderTimeline() {
  const node = $("timeline");
  node.replaceChildren();
  const frame = plotFrame(node);
  node._frame = frame;
  const events = driveEvents();
  const stretches = state.stretches.filter((s) => s.drive === state.driveId);
  const types = [...new Set(events.map((e) => e.type))].sort((a, b) => typeWords(a).localeCompare(typeWords(b)));
  const lanes = types.length + (stretches.length ? 1 : 0);
  const lane = frame.narrow ? 32 : 22, top = 6;
  const height = top + Math.max(lanes, 1) * lane + 26;
  node.setAttribute("viewBox", `0 0 ${frame.width} ${height}`);
  node.setAttribute("height", height);
  const span = driveSpan();
  const { left, right } = frame;
  const xOf = (s) => left + (s / span) * (right - left);
  for (const [a, b] of stoppedIntervals()) node.append(svg("rect", { class: "stopped", x: xOf(a), y: top, width: Math.max(1, xOf(b) - xOf(a)), height: Math.max(lanes, 1) * lane }));
  // Where video was kept: those moments can be watched.
  for (const e of events) for (const c of e.clips) {
    if (!c.url || c.stream_start === null || c.stream_end === null) continue;
    const shift = (e.stream_start ?? e.start) - e.start;
    node.append(svg("rect", { class: "clip-span", x: xOf(c.stream_start - shift), y: top + Math.max(lanes, 1) * lane - 3, width: Math.max(2, xOf(c.stream_end - shift) - xOf(c.stream_start - shift)), height: 3 }));
  }
  const laneLabel = (y, text, full) => {
    const label = frame.narrow
      ? svg("text", { x: 4, y: y + 10, "font-size": 11 }, text.length > 48 ? `${text.slice(0, 47)}…` : text)
      : svg("text", { x: left - 8, y: y + lane / 2 + 4, "text-anchor": "end" }, text.length > 22 ? `${text.slice(0, 21)}…` : text);
    label.append(svg("title", {}, full));
    node.append(label);
  };
  const barY = (i) => top + i * lane + (frame.narrow ? 13 : 3);
  const barH = frame.narrow ? lane - 16 : lane - 6;
  types.forEach((type, i) => {
    const y = top + i * lane;
    node.append(svg("rect", { class: "lane", x: left, y: y + 2, width: right - left, height: lane - 4, opacity: 0.5 }));
    laneLabel(y, typeWords(type), type);
  });
  if (stretches.length) laneLabel(top + types.length * lane, "Marked by you", "stretches you marked as events");
  if (!lanes) node.append(svg("text", { x: left, y: top + 14 }, "No events in this drive's list."));
  for (const e of events) {
    if (e.start === null) continue;
    const key = keyOf(e);
    const x = xOf(e.start);
    const bar = svg("rect", { class: `bar${e.mark === "false-alarm" ? " false-alarm" : ""}`, "data-key": key, x, y: barY(types.indexOf(e.type)), width: Math.max(5, xOf(e.end ?? e.start) - x), height: barH, rx: 3, fill: typeColour(e.type), tabindex: 0, role: "button" });
    bar.append(svg("title", {}, `${typeWords(e.type)}, ${timeSpan(e)}, ${eventName(e)}${e.mark ? ` (${MARK_WORDS[e.mark]})` : ""}`));
    activate(bar, () => selectEvent(key, { reveal: true }));
    node.append(bar);
  }
  for (const s of stretches) {
    const x = xOf(s.start);
    const r = svg("rect", { class: "stretch-bar", x, y: barY(types.length), width: Math.max(5, xOf(s.end) - x), height: barH, rx: 3 });
    r.append(svg("title", {}, `${s.name}: marked by you, ${driveClock(s.start)}–${driveClock(s.end)}`));
    node.append(r);
  }
  timeAxis(node, frame, top + Math.max(lanes, 1) * lane + 2, span);
  node.append(svg("line", { id: "timeline-playhead", class: "playhead", x1: -10, x2: -10, y1: top, y2: top + Math.max(lanes, 1) * lane }));
}

function renderSpeed() {
  const node = $("speed");
  node.replaceChildren();
  const frame = plotFrame(node);
  node._frame = frame;
  const t = state.trajectory;
  const top = 18, height = frame.narrow ? 110 : 130;
  node.setAttribute("viewBox", `0 0 ${frame.width} ${top + height + 24}`);
  node.setAttribute("height", top + height + 24);
  const span = driveSpan();
  const { left, right } = frame;
  const xOf = (s) => left + (s / span) * (right - left);
  const maxKmh = Math.max(10, ...(t ? t.speed.map((v) => v * 3.6) : [0]));
  const yStep = niceStep(maxKmh, 4);
  const yMax = Math.ceil(maxKmh / yStep) * yStep;
  const yOf = (v) => top + height - (v / yMax) * height;
  node._yOf = yOf;
  for (const [a, b] of stoppedIntervals()) node.append(svg("rect", { class: "stopped", x: xOf(a), y: top, width: Math.max(1, xOf(b) - xOf(a)), height }));
  for (const e of driveEvents()) {
    if (e.start === null) continue;
    const band = svg("rect", { class: "band", "data-key": keyOf(e), x: xOf(e.start), y: top, width: Math.max(2, xOf(e.end ?? e.start) - xOf(e.start)), height, fill: typeColour(e.type) });
    band.append(svg("title", {}, `${typeWords(e.type)}, ${eventName(e)}`));
    node.append(band);
  }
  for (let v = 0; v <= yMax + 1e-9; v += yStep) {
    node.append(svg("line", { class: "axis", x1: left - 4, y1: yOf(v), x2: left, y2: yOf(v) }));
    node.append(svg("text", { x: left - 7, y: yOf(v) + 4, "text-anchor": "end" }, `${v}`));
  }
  node.append(svg("text", { x: left - 7, y: top - 8, "text-anchor": "end" }, "km/h"));
  node.append(svg("line", { class: "axis", x1: left, y1: top, x2: left, y2: top + height }));
  if (t && t.t.length > 1) node.append(svg("polyline", { class: "line", points: t.t.map((s, i) => `${xOf(s).toFixed(1)},${yOf(t.speed[i] * 3.6).toFixed(1)}`).join(" ") }));
  timeAxis(node, frame, top + height, span);
  node.append(svg("line", { id: "speed-hover", class: "hover", x1: -10, x2: -10, y1: top, y2: top + height }));
  node.append(svg("line", { id: "speed-playhead", class: "playhead", x1: -10, x2: -10, y1: top, y2: top + height }));
}

function speedAt(s) {
  const t = state.trajectory;
  if (!t || !t.t.length) return null;
  let i = 0;
  while (i + 1 < t.t.length && t.t[i + 1] < s) i++;
  const j = Math.min(i + 1, t.t.length - 1);
  const u = t.t[j] > t.t[i] ? Math.min(1, Math.max(0, (s - t.t[i]) / (t.t[j] - t.t[i]))) : 0;
  return { i, j, u, speed: t.speed[i] + (t.speed[j] - t.speed[i]) * u };
}

function speedHover(ev) {
  const node = $("speed");
  const s = plotTime(node, ev);
  const line = $("speed-hover");
  if (s === null) { line.setAttribute("x1", -10); line.setAttribute("x2", -10); return; }
  const f = node._frame;
  const x = f.left + (s / driveSpan()) * (f.right - f.left);
  line.setAttribute("x1", x);
  line.setAttribute("x2", x);
  const at = speedAt(s);
  const here = driveEvents().filter((e) => e.start !== null && s >= e.start && s <= (e.end ?? e.start)).map((e) => typeWords(e.type));
  $("speed-readout").textContent = `${driveClock(s).replace(/\.\d$/, "")} into the drive: ${at ? `${(at.speed * 3.6).toFixed(0)} km/h` : "no speed"}${here.length ? ` · ${here.join(", ")}` : ""}. Click to watch.`;
}

function updatePlayheads() {
  const s = videoDriveTime();
  const span = driveSpan();
  const on = s !== null && state.selected && state.selected.drive === state.driveId;
  for (const id of ["timeline-playhead", "speed-playhead"]) {
    const line = $(id);
    if (!line) continue;
    const f = line.ownerSVGElement._frame;
    const x = on && f ? f.left + (Math.max(0, s) / span) * (f.right - f.left) : -10;
    line.setAttribute("x1", x);
    line.setAttribute("x2", x);
  }
  updateScrubber();
  const car = $("map-car");
  const t = state.trajectory;
  if (!car || !project || !t || !t.t.length || !on) { if (car) car.setAttribute("cx", -100); return; }
  const at = speedAt(s);
  const [px, py] = project(t.x[at.i] + (t.x[at.j] - t.x[at.i]) * at.u, t.z[at.i] + (t.z[at.j] - t.z[at.i]) * at.u);
  car.setAttribute("cx", px);
  car.setAttribute("cy", py);
}

// --- stretches the driver marks as events ---------------------------------------

function renderStretches() {
  const list = $("stretch-list");
  const mine = state.stretches.filter((s) => s.drive === state.driveId);
  list.replaceChildren(...mine.map((s) => {
    const remove = el("button", { type: "button", text: "remove" });
    remove.addEventListener("click", async () => {
      try { await postMark({ id: s.id, mark: null }); } catch (err) { setStatus(err.message); return; }
      state.stretches = state.stretches.filter((x) => x.id !== s.id);
      renderStretches();
      renderTimeline();
      markSelection();
      updatePlayheads();
    });
    return el("li", {}, el("span", { text: `${s.name}, ${driveClock(s.start)}–${driveClock(s.end)} into the drive` }), remove);
  }));
}

async function markStretch(ev) {
  ev.preventDefault();
  if (state.driveId === null) return;
  const body = { drive: state.driveId, mark: "event", name: $("s-name").value.trim(), start: Number($("s-from").value), end: Number($("s-to").value) };
  try {
    const mark = await postMark(body);
    state.stretches.push(mark);
  } catch (err) {
    setStatus(err.message);
    return;
  }
  setStatus(`Marked ${body.name} at ${driveClock(body.start)}: ppd-diary teach --from-marks makes it a lesson for the recogniser.`);
  renderStretches();
  renderTimeline();
  markSelection();
  updatePlayheads();
}

function prefillStretch() {
  const s = videoDriveTime();
  if (s === null || $("s-from").value) return;
  $("s-from").value = Math.max(0, s - 2).toFixed(1);
  $("s-to").value = (s + 3).toFixed(1);
}

// --- driving habits -------------------------------------------------------------

function enoughForRates(drivingS, distanceM) {
  return { perHour: drivingS >= RATE_MIN_DRIVING_S, per100km: distanceM >= RATE_MIN_DISTANCE_M };
}

function summaryBlock(title, s) {
  const block = el("div", { class: "summary" }, el("h3", { class: "muted", text: title }));
  const figure = (value, label) => el("div", { class: "figure" }, el("div", { class: "value", text: value }), el("div", { class: "label", text: label }));
  const ok = enoughForRates(s.driving, s.distance);
  const hard = Object.entries(s.by_type).filter(([t]) => HARD_BRAKES.has(t)).reduce((n, [, k]) => n + k, 0);
  block.append(el("div", { class: "figures" },
    figure(distance(s.distance), "driven"),
    figure(duration(s.driving), "driving"),
    figure(duration(s.stopped), "stopped"),
    figure(String(s.events), s.events === 1 ? "event" : "events"),
    figure(String(hard), hard === 1 ? "hard brake" : "hard brakes"),
    ok.per100km ? figure(s.per_100km.toFixed(1), "events per 100 km") : ok.perHour ? figure((s.events / (s.driving / 3600)).toFixed(1), "events per hour driving") : figure("—", "too short for a rate")));
  return block;
}

function renderSummary(drive) {
  $("summary-drive").replaceChildren(summaryBlock(`Drive ${drive.id}`, drive.summary));
}

// Monday of the week of `date`, local time.
function weekStart(date) {
  const d = new Date(date.getFullYear(), date.getMonth(), date.getDate());
  d.setDate(d.getDate() - ((d.getDay() + 6) % 7));
  return d;
}

function renderHabits() {
  const byWeek = state.period === "week";
  $("by-week").setAttribute("aria-pressed", byWeek ? "true" : "false");
  $("by-month").setAttribute("aria-pressed", byWeek ? "false" : "true");
  const periods = new Map();
  const periodOf = (iso) => {
    if (!iso) return { key: "unknown", label: "Date unknown" };
    const d = new Date(iso);
    if (byWeek) {
      const w = weekStart(d);
      const end = new Date(w);
      end.setDate(end.getDate() + 6);
      return { key: w.toISOString(), label: `${shortDay.format(w)}–${shortDay.format(end)} ${end.getFullYear()}` };
    }
    return { key: `${d.getFullYear()}-${String(d.getMonth() + 1).padStart(2, "0")}`, label: monthFormat.format(d) };
  };
  for (const d of state.drives.values()) {
    const p = periodOf(d.wall_start);
    if (!periods.has(p.key)) periods.set(p.key, { ...p, drives: 0, distance: 0, driving: 0, stopped: 0, events: 0, hard: 0, falseAlarms: 0 });
    const row = periods.get(p.key);
    row.drives++;
    row.distance += d.distance;
    row.driving += d.duration - d.stopped;
    row.stopped += d.stopped;
  }
  for (const e of state.all) {
    const d = state.drives.get(e.drive);
    const row = periods.get(periodOf(d ? d.wall_start : null).key);
    if (!row) continue;
    if (e.mark === "false-alarm") { row.falseAlarms++; continue; }  // the driver says it did not happen
    row.events++;
    if (HARD_BRAKES.has(e.type)) row.hard++;
  }
  const rows = [...periods.values()].sort((a, b) => (a.key < b.key ? 1 : -1));
  const table = el("table");
  table.append(el("thead", {}, el("tr", {}, ...[byWeek ? "Week" : "Month", "Drives", "Distance", "Driving", "Events", "Per 100 km", "Hard brakes", "Stopped"].map((h) => el("th", { text: h })))));
  const body = el("tbody");
  rows.forEach((r, i) => {
    const ok = enoughForRates(r.driving, r.distance);
    const rate = ok.per100km ? r.events / (r.distance / 100000) : null;
    const older = rows[i + 1];
    const olderRate = older && enoughForRates(older.driving, older.distance).per100km ? older.events / (older.distance / 100000) : null;
    const rateCell = el("td", { text: rate === null ? "—" : rate.toFixed(1), title: rate === null ? "fewer than 20 km: counts only" : "" });
    if (rate !== null && olderRate !== null && Math.abs(rate - olderRate) >= 0.05 * olderRate) {
      const up = rate > olderRate;
      rateCell.append(el("span", { class: up ? "trend-up" : "trend-down", text: up ? " ▲" : " ▼", title: up ? "more than the period before" : "fewer than the period before" }));
    }
    const stoppedShare = r.driving + r.stopped > 0 ? ` (${Math.round((100 * r.stopped) / (r.driving + r.stopped))} %)` : "";
    body.append(el("tr", {},
      el("td", { text: r.label }),
      el("td", { text: String(r.drives) }),
      el("td", { text: distance(r.distance) }),
      el("td", { text: duration(r.driving) }),
      el("td", { text: String(r.events) + (r.falseAlarms ? ` (+${r.falseAlarms} false)` : "") }),
      rateCell,
      el("td", { text: String(r.hard) }),
      el("td", { text: duration(r.stopped) + stoppedShare })));
  });
  table.append(body);
  $("habits-table").replaceChildren(table);
}

// --- start ------------------------------------------------------------------------

let debounce = null;
function filtersChanged(ev) {
  clearTimeout(debounce);
  // The search and "show" are answered here; the rest asks the server.
  const local = ev && ev.target && (ev.target.id === "f-text" || ev.target.id === "f-show");
  debounce = setTimeout(local ? renderLog : loadEvents, local ? 80 : 150);
}

function typing(ev) {
  const t = ev.target;
  return t && (t.isContentEditable || ["INPUT", "SELECT", "TEXTAREA"].includes(t.tagName));
}

function onKey(ev) {
  if (typing(ev) || ev.ctrlKey || ev.metaKey || ev.altKey) return;
  const key = ev.key;
  if (key === "j" || key === "ArrowDown") { ev.preventDefault(); step(1); }
  else if (key === "k" || key === "ArrowUp") { ev.preventDefault(); step(-1); }
  else if (key === "r") setMark("reviewed");
  else if (key === "f") setMark("false-alarm");
}

let resizeTimer = null;
function onResize() {
  clearTimeout(resizeTimer);
  resizeTimer = setTimeout(() => { if (state.driveId !== null) { renderTimeline(); renderSpeed(); markSelection(); updatePlayheads(); } }, 120);
}

async function start() {
  let drives, summary, all, marks;
  try {
    [drives, summary, all, marks] = await Promise.all([getJson("/api/drives"), getJson("/api/summary"), getJson("/api/events"), getJson("/api/marks")]);
  } catch (err) {
    setStatus(`Cannot read the diary: ${err.message}`);
    return;
  }
  for (const d of drives) state.drives.set(d.id, d);
  state.all = all;
  state.stretches = marks.filter((m) => m.event === null);
  $("diary-name").textContent = `${drives.length} drive${drives.length === 1 ? "" : "s"}, ${summary.events} events, ${distance(summary.distance)}`;
  for (const type of Object.keys(summary.by_type).sort((a, b) => typeWords(a).localeCompare(typeWords(b)))) {
    $("f-type").append(el("option", { value: type, text: typeWords(type) }));
    $("known-names").append(el("option", { value: type }));
  }
  for (const d of [...drives].sort((a, b) => b.id - a.id)) {
    const when = d.wall_start ? dateFormat.format(new Date(d.wall_start)) : "time unknown";
    $("f-drive").append(el("option", { value: String(d.id), text: `Drive ${d.id}: ${when}${d.vehicle ? `, ${d.vehicle}` : ""}` }));
  }
  // A fleet's diary: its cars to choose from (a car's own diary names none).
  const vehicles = [...new Set(drives.map((d) => d.vehicle).filter((v) => v))].sort((a, b) => a.localeCompare(b));
  for (const v of vehicles) $("f-vehicle").append(el("option", { value: v, text: v }));
  $("f-vehicle-field").hidden = vehicles.length === 0;
  const form = $("filters");
  form.addEventListener("input", filtersChanged);
  form.addEventListener("change", filtersChanged);
  form.addEventListener("submit", (ev) => ev.preventDefault());
  form.addEventListener("reset", () => setTimeout(loadEvents, 0));
  const video = $("clip");
  video.addEventListener("timeupdate", updatePlayheads);
  video.addEventListener("seeked", updatePlayheads);
  video.addEventListener("loadedmetadata", updateScrubber);
  video.addEventListener("error", clipFailed);
  $("scrubber").addEventListener("click", scrubTo);
  $("prev").addEventListener("click", () => step(-1));
  $("next").addEventListener("click", () => step(1));
  $("mark-reviewed").addEventListener("click", () => setMark("reviewed"));
  $("mark-false").addEventListener("click", () => setMark("false-alarm"));
  $("by-week").addEventListener("click", () => { state.period = "week"; renderHabits(); });
  $("by-month").addEventListener("click", () => { state.period = "month"; renderHabits(); });
  for (const id of ["timeline", "speed"]) {
    $(id).addEventListener("click", (ev) => { const s = plotTime($(id), ev); if (s !== null) watchDriveTime(s); });
  }
  $("speed").addEventListener("pointermove", speedHover);
  $("stretch").addEventListener("toggle", prefillStretch);
  $("stretch-form").addEventListener("submit", markStretch);
  document.addEventListener("keydown", onKey);
  window.addEventListener("resize", onResize);
  renderHabits();
  await loadEvents();
  document.body.dataset.ready = "true";
}

document.addEventListener("DOMContentLoaded", start);
