// The viewer in headless Chromium, as a driver uses it, at 1366x768 and on
// a phone (390x844, touch):
// - the review list is newest first, grouped by day and drive, with a
//   picture from each clip, taught names that are markup shown as text;
// - filtering, the search over the words the page shows, and picking an
//   event: its clip plays from the event's start, its stretch marked on the
//   scrubber, the map and the timeline mark it, the details say it in words;
// - clicking the timeline watches that moment, the speed shows under the
//   pointer, a missing clip says so, next/previous keys, habits by month;
// - marking a false alarm persists in the diary and shows after a reload,
//   and ppd-train fed with the diary's marks (ppd-diary teach --from-marks)
//   gains that negative example;
// - on the phone, after a tap the player is on the screen and the plots are
//   drawn at the phone's width.
// The screenshots of both layouts go to docs/ (viewer-desktop.png,
// viewer-phone.png) and to the test log.
//
// Run by run-browser-test.sh (meson test browser-viewer), which installs
// playwright-core and finds the system's Chromium.
import assert from "node:assert/strict";
import { spawn, execFileSync } from "node:child_process";
import { copyFileSync, mkdtempSync, mkdirSync, readFileSync, rmSync } from "node:fs";
import { createRequire } from "node:module";
import { tmpdir } from "node:os";
import path from "node:path";
import { fileURLToPath } from "node:url";

const env = (name) => {
  const v = process.env[name];
  if (!v) throw new Error(`${name} is not set`);
  return v;
};
const require = createRequire(path.join(env("PPD_BROWSER_DEPS"), "package.json"));
const { chromium } = require("playwright-core");
const sourceRoot = process.env.PPD_SOURCE_ROOT || path.resolve(path.dirname(fileURLToPath(import.meta.url)), "../..");

const SCRIPT_NAME = "<script>window.__ppdInjected=1</script>";
const IMG_NAME = '<img src=x onerror="window.__ppdInjected=2">';
const TYPE = "sudden-stop-pedestrian";
const TYPE_WORDS = "Sudden stop for a pedestrian";

function log(...args) { console.log("[browser-viewer]", ...args); }

// ppd-diary serve on a free port; resolves with its URL once it listens.
function startServer(diary, clips) {
  return new Promise((resolve, reject) => {
    const child = spawn(env("PPD_DIARY"), ["serve", diary, "--port", "0", "--clips", clips], { stdio: ["ignore", "pipe", "inherit"] });
    let out = "";
    const timer = setTimeout(() => reject(new Error(`ppd-diary serve did not start: ${out}`)), 20000);
    child.stdout.on("data", (chunk) => {
      out += chunk;
      const m = out.match(/at (http:\/\/127\.0\.0\.1:\d+\/)/);
      if (m) { clearTimeout(timer); resolve({ child, url: m[1] }); }
    });
    child.on("exit", (code) => reject(new Error(`ppd-diary serve exited (${code}): ${out}`)));
  });
}

function watchProblems(page, problems) {
  page.on("pageerror", (err) => problems.push(`page error: ${err.message}`));
  page.on("dialog", (d) => { problems.push(`dialog: ${d.message()}`); d.dismiss(); });
  page.on("console", (m) => {
    // The missing clip's 404 is what the page is there to explain.
    if (m.type() === "error" && !/404|Not Found/.test(m.text())) problems.push(`console: ${m.text()}`);
  });
}

async function open(page, url) {
  await page.goto(url);
  await page.waitForSelector("body[data-ready=true]", { timeout: 15000 });
}

// The video held at the event's start, so that a screenshot is the same
// from one run to the next (docs/ then changes only when the page does).
async function still(page) {
  await page.evaluate(() => new Promise((resolve) => {
    const v = document.getElementById("clip");
    v.pause();
    v.controls = false;  // the browser's own controls fade in and out
    v.addEventListener("seeked", () => resolve(), { once: true });
    v.currentTime = state.clip ? state.clip.offset : 0;
  }));
  await page.waitForTimeout(300);
}

const playing = () => { const v = document.getElementById("clip"); return !v.paused && v.played.length > 0 && v.currentTime > 0; };

// Newest first, as the list must be: the API's events by wall clock.
function newestFirst(events) {
  return [...events].sort((a, b) => Date.parse(b.wall_start) - Date.parse(a.wall_start) || b.drive - a.drive || b.start - a.start);
}

// The sudden-stop-pedestrian tree's examples in a model file.
function examplesOf(modelPath, event) {
  const model = JSON.parse(readFileSync(modelPath, "utf8"));
  const e = model.events.find((x) => x.name === event);
  assert.ok(e, `${modelPath} has ${event}`);
  return e.tree.examples;
}

async function desktop(browser, url, all, docs, logDir) {
  const page = await browser.newPage({ viewport: { width: 1366, height: 768 } });
  const problems = [];
  watchProblems(page, problems);
  await open(page, url);
  assert.equal(await page.locator(".event-card").count(), all.length, "the list has every event");

  // Newest first, grouped by day (headings newest first, each once) and by drive.
  const order = await page.evaluate(() => [...document.querySelectorAll(".event-card")].map((c) => c.dataset.key));
  assert.deepEqual(order, newestFirst(all).map((e) => `${e.drive}:${e.id}`), "the list is newest first");
  const groups = await page.evaluate(() => ({
    headings: [...document.querySelectorAll("#event-log .day")].map((h) => h.textContent),
    cards: [...document.querySelectorAll(".event-card")].map((c) => ({ key: c.dataset.key, day: c.closest("ul").dataset.day, drive: c.closest("ul").dataset.drive })),
  }));
  const dayOf = (iso) => page.evaluate((i) => new Intl.DateTimeFormat(undefined, { weekday: "long", day: "numeric", month: "long", year: "numeric" }).format(new Date(i)), iso);
  const wantDays = [];
  for (const e of newestFirst(all)) { const d = await dayOf(e.wall_start); if (!wantDays.includes(d)) wantDays.push(d); }
  assert.deepEqual(groups.headings, wantDays, "one heading a day, the newest first");
  assert.ok(wantDays.length >= 2, "the diary spans two days");
  assert.match(wantDays[0], /Sunday/, "the day is named");
  for (const c of groups.cards) {
    const e = all.find((x) => `${x.drive}:${x.id}` === c.key);
    assert.equal(c.day, await dayOf(e.wall_start), `${c.key} is under its day`);
    assert.equal(c.drive, String(e.drive), `${c.key} is under its drive`);
  }
  log(`list: ${order.length} events newest first under ${groups.headings.length} days: ${groups.headings.join(" / ")}`);

  // Words for people, and an identity unique on the page.
  assert.equal(await page.locator(`.event-card[data-type="${TYPE}"] .type`).first().textContent(), TYPE_WORDS);
  const names = await page.evaluate(() => [...document.querySelectorAll(".event-card")].map((c) => c.textContent.match(/drive \d+, event \d+/)[0]));
  assert.equal(new Set(names).size, names.length, "every event is named once on the page");
  assert.match(await page.locator('.event-card[data-key="1:2"]').textContent(), /\d+ m into the drive|km into the drive/, "places in words");

  // Taught names are text in the list and the filter, and ran nothing.
  for (const name of [SCRIPT_NAME, IMG_NAME]) {
    const card = page.locator(".event-card .type", { hasText: name });
    assert.equal(await card.count(), 1, `the event named ${name} shows its name as text`);
    assert.equal(await card.textContent(), name);
    assert.equal(await page.locator("#f-type option", { hasText: name }).count(), 1);
  }
  assert.equal(await page.locator("#event-log script, #event-log img, #summary-drive img, #f-type script").count(), 0, "no element made from a name");

  // Pictures from the clips in the cards.
  await page.waitForFunction(() => document.body.dataset.thumbnails === "done", null, { timeout: 20000 });
  const pictures = await page.evaluate(() => [...document.querySelectorAll(".event-card canvas[data-picture=true]")].map((c) => c.closest(".event-card").dataset.key));
  log("cards with a picture from their clip:", pictures.join(", "));
  assert.ok(pictures.includes("3:1"), "the newest clip's card has its picture");

  // The search matches the words the page shows.
  await page.fill("#f-text", "stop for a pedestrian");
  await page.waitForFunction((n) => document.querySelectorAll(".event-card").length === n, all.filter((e) => e.type === TYPE).length, { timeout: 5000 });
  await page.fill("#f-text", "sunday");
  await page.waitForFunction(() => [...document.querySelectorAll(".event-card")].every((c) => c.dataset.key.startsWith("3:")) && document.querySelectorAll(".event-card").length === 2, null, { timeout: 5000 });
  await page.fill("#f-text", "");

  // Filter to one type: the list shows exactly the API's events of that type.
  await page.selectOption("#f-type", TYPE);
  const expected = all.filter((e) => e.type === TYPE);
  await page.waitForFunction(
    ([type, n]) => { const t = [...document.querySelectorAll(".event-card")].map((x) => x.dataset.type); return t.length === n && t.every((x) => x === type); },
    [TYPE, expected.length], { timeout: 10000 });
  const target = expected.find((e) => e.clips.some((c) => c.url));
  assert.ok(target, `a ${TYPE} event with a clip`);
  const key = `${target.drive}:${target.id}`;
  const clip = target.clips.find((c) => c.url);
  const offset = target.stream_start - clip.stream_start;

  // Pick it: the clip plays from the event's start.
  await page.click(`.event-card[data-key="${key}"]`);
  await page.waitForFunction(playing, null, { timeout: 20000 });
  const first = await page.evaluate(() => { const v = document.getElementById("clip"); return { src: v.currentSrc, t: v.currentTime, playedFrom: v.played.start(0), duration: v.duration }; });
  await page.waitForTimeout(1200);
  const later = await page.evaluate(() => { const v = document.getElementById("clip"); return { t: v.currentTime, paused: v.paused }; });
  log(`clip ${first.src}: played from ${first.playedFrom.toFixed(3)} s (event offset ${offset.toFixed(3)} s), ${first.t.toFixed(3)} -> ${later.t.toFixed(3)} s`);
  assert.ok(first.src.endsWith(clip.url), `the video plays ${clip.url}`);
  assert.ok(Math.abs(first.playedFrom - offset) < 0.5, `playback starts at the event's start (${first.playedFrom} vs ${offset})`);
  assert.ok(later.t > first.t + 0.3, `the video's time advances (${first.t} -> ${later.t})`);
  assert.equal(later.paused, false, "the video keeps playing");
  // The event's stretch on the scrubber: from its offset, for its length.
  const band = await page.evaluate(() => {
    const s = document.getElementById("scrubber").getBoundingClientRect(), b = document.getElementById("scrub-event").getBoundingClientRect();
    return { from: (b.left - s.left) / s.width, width: b.width / s.width };
  });
  assert.ok(Math.abs(band.from - offset / first.duration) < 0.03, `the scrubber marks the event from ${offset} s (${band.from})`);
  assert.ok(Math.abs(band.width - (target.end - target.start) / first.duration) < 0.03, `for its length (${band.width})`);
  assert.equal(await page.locator("#download").getAttribute("href"), clip.url, "the clip can be downloaded");
  assert.notEqual(await page.locator("#download").getAttribute("download"), null);

  // The map, the timeline and the details say which event it is, in words.
  assert.equal(await page.locator("#map .marker.selected").count(), 1, "one highlighted marker");
  assert.equal(await page.locator("#map .marker.selected").getAttribute("data-key"), key);
  assert.equal(await page.locator(`#timeline .bar.selected[data-key="${key}"]`).count(), 1, "the timeline marks it too");
  assert.equal(await page.locator("#player-title").textContent(), TYPE_WORDS);
  const details = await page.locator("#details").textContent();
  assert.match(details, /a pedestrian/, "the cause is in words");
  assert.match(details, new RegExp(`${target.stop_distance.toFixed(1)} m`), "the stop distance is shown");
  assert.match(details, /into the drive/, "the place is how far into the drive");
  assert.match(details, /day,/, "the date has its day");

  // The speed under the pointer, and a click on the timeline watches that
  // moment: 28 s into drive 1 is in the overtake's clip (15-31 s), 13 s in.
  const at = async (id, t) => page.evaluate(([svgId, s]) => {
    const node = document.getElementById(svgId);
    const f = node._frame, box = node.getBoundingClientRect();
    return { x: box.left + ((f.left + (s / driveSpan()) * (f.right - f.left)) / f.width) * box.width, y: box.top + box.height * 0.4 };
  }, [id, t]);
  await page.locator("#speed").scrollIntoViewIfNeeded();
  const p50 = await at("speed", 30);
  await page.mouse.move(p50.x, p50.y);
  await page.waitForFunction(() => /0:(29|30) into the drive: 43 km\/h/.test(document.getElementById("speed-readout").textContent), null, { timeout: 5000 });
  await page.selectOption("#f-type", "");
  await page.waitForFunction((n) => document.querySelectorAll(".event-card").length === n, all.length, { timeout: 10000 });
  const p28 = await at("timeline", 28);
  await page.mouse.click(p28.x, p28.y + 6);
  await page.waitForFunction(() => document.querySelector(".event-card.selected")?.dataset.key === "1:1", null, { timeout: 10000 });
  await page.waitForFunction(() => { const v = document.getElementById("clip"); return v.currentSrc.endsWith("drive1-event-1.webm") && Math.abs(v.currentTime - 13) < 1.2; }, null, { timeout: 10000 });
  log("a click on the timeline at 0:28 plays the overtake's clip 13 s in");

  // Next and previous: keys j and k move along the list.
  const keys = await page.evaluate(() => [...document.querySelectorAll(".event-card")].map((c) => c.dataset.key));
  const i = keys.indexOf("1:1");
  await page.locator("body").press("k");
  await page.waitForFunction((k) => document.querySelector(".event-card.selected")?.dataset.key === k, keys[i - 1], { timeout: 10000 });
  await page.locator("body").press("j");
  await page.waitForFunction((k) => document.querySelector(".event-card.selected")?.dataset.key === k, keys[i], { timeout: 10000 });

  // A missing clip says so, over the video.
  await page.click('.event-card[data-key="3:2"]');
  await page.waitForFunction(() => !document.getElementById("clip-message").hidden && /missing/.test(document.getElementById("clip-message").textContent), null, { timeout: 15000 });
  log("missing clip:", await page.locator("#clip-message").textContent());

  // Habits: counts for short drives, not rates; by week and by month.
  const habits = await page.locator("#summary-drive").textContent();
  assert.doesNotMatch(habits, /per hour/, "a 3-minute drive shows no hourly rate");
  assert.match(habits, /too short for a rate/);
  await page.click("#by-month");
  assert.match(await page.locator("#habits-table").textContent(), /December 2025/);
  await page.click("#by-week");

  // A false alarm: marked, persisted in the diary, shown after a reload.
  await page.click(`.event-card[data-key="${key}"]`);
  await page.waitForFunction(playing, null, { timeout: 20000 });
  await page.click("#mark-false");
  await page.waitForFunction((k) => document.querySelector(`.event-card[data-key="${k}"]`)?.dataset.mark === "false-alarm", key, { timeout: 10000 });
  assert.equal(await page.locator("#mark-false").getAttribute("aria-pressed"), "true");
  await page.click('.event-card[data-key="3:1"]');
  await page.click("#mark-reviewed");
  await page.waitForFunction(() => document.querySelector('.event-card[data-key="3:1"]')?.dataset.mark === "reviewed", null, { timeout: 10000 });
  // The page before the reload is the desktop screenshot: a reviewed card,
  // a false alarm, the newest clip playing.
  await page.waitForFunction(playing, null, { timeout: 20000 });
  await page.evaluate(() => { document.getElementById("event-log").scrollTop = 0; window.scrollTo(0, 0); });
  await still(page);
  const shot = path.join(logDir, "viewer-desktop.png");
  await page.screenshot({ path: shot });
  copyFileSync(shot, path.join(docs, "viewer-desktop.png"));

  await page.reload();
  await page.waitForSelector("body[data-ready=true]", { timeout: 15000 });
  const card = page.locator(`.event-card[data-key="${key}"]`);
  assert.equal(await card.getAttribute("data-mark"), "false-alarm", "the mark is there after a reload");
  assert.match(await card.textContent(), /False alarm/);
  assert.equal(await page.locator('.event-card[data-key="3:1"]').getAttribute("data-mark"), "reviewed");
  await card.click();
  await page.waitForFunction(() => document.getElementById("mark-false").getAttribute("aria-pressed") === "true", null, { timeout: 10000 });
  await page.selectOption("#f-show", "false-alarm");
  await page.waitForFunction((k) => { const c = [...document.querySelectorAll(".event-card")]; return c.length === 1 && c[0].dataset.key === k; }, key, { timeout: 5000 });

  assert.equal(await page.evaluate(() => window.__ppdInjected), undefined, "a name's markup ran");
  assert.deepEqual(problems, [], "the page reported no errors");
  await page.close();
  return key;
}

async function phone(browser, url, docs, logDir, key) {
  const context = await browser.newContext({ viewport: { width: 390, height: 844 }, isMobile: true, hasTouch: true, deviceScaleFactor: 1 });
  const page = await context.newPage();
  const problems = [];
  watchProblems(page, problems);
  await open(page, url);
  assert.equal(await page.locator("#player").isVisible(), false, "no empty player on the phone before a tap");
  // The false alarm is lower down the list: scroll to it and tap.
  const card = page.locator(`.event-card[data-key="${key}"]`);
  await card.scrollIntoViewIfNeeded();
  const before = await page.evaluate(() => window.scrollY);
  assert.ok(before > 300, `the card is well down the page (${before} px)`);
  await card.tap();
  await page.waitForFunction(playing, null, { timeout: 20000 });
  await page.waitForTimeout(400);
  const seen = await page.evaluate((k) => {
    const box = (el) => { const r = el.getBoundingClientRect(); return { top: r.top, bottom: r.bottom, left: r.left, right: r.right }; };
    return { video: box(document.getElementById("clip")), player: box(document.getElementById("player")), card: box(document.querySelector(`.event-card[data-key="${k}"]`)), height: innerHeight, width: innerWidth };
  }, key);
  log("phone after the tap:", JSON.stringify(seen));
  for (const what of ["video", "player"]) {
    const b = seen[what];
    assert.ok(b.top >= -1 && b.bottom <= seen.height + 1 && b.left >= -1 && b.right <= seen.width + 1, `the ${what} is on the screen after the tap: ${JSON.stringify(b)}`);
  }
  assert.ok(seen.card.top >= seen.player.bottom - 1 && seen.card.bottom <= seen.height + 1, `the tapped card shows below the player: ${JSON.stringify(seen.card)}`);
  // The player stays while the list scrolls under it.
  await page.mouse.wheel(0, 400);
  await page.waitForTimeout(300);
  const stays = await page.evaluate(() => document.getElementById("player").getBoundingClientRect().top);
  assert.ok(Math.abs(stays) < 2, `the player stays at the top (${stays})`);

  // The plots are drawn at the phone's width: their text at its own size.
  for (const id of ["timeline", "speed"]) {
    const scale = await page.evaluate((i) => { const n = document.getElementById(i); return n.getBoundingClientRect().width / n.viewBox.baseVal.width; }, id);
    assert.ok(Math.abs(scale - 1) < 0.02, `the ${id} is drawn at the width it is shown (scale ${scale})`);
  }
  await page.evaluate(() => window.scrollTo(0, document.querySelector(".event-card.selected").getBoundingClientRect().top + window.scrollY - 420));
  await still(page);
  const shot = path.join(logDir, "viewer-phone.png");
  await page.screenshot({ path: shot });
  copyFileSync(shot, path.join(docs, "viewer-phone.png"));
  assert.deepEqual(problems, [], "the page reported no errors on the phone");
  await context.close();
}

async function main() {
  const work = mkdtempSync(path.join(tmpdir(), "ppd-viewer-test-"));
  const logDir = process.env.PPD_TEST_LOG_DIR || work;
  const docs = path.join(sourceRoot, "docs");
  mkdirSync(logDir, { recursive: true });
  const diary = execFileSync(env("PPD_VIEWER_DIARY"), [work], { encoding: "utf8" }).trim();
  log("diary", diary);
  const { child: server, url } = await startServer(diary, path.join(work, "clips"));
  log("serving at", url);
  const browser = await chromium.launch({
    executablePath: env("PPD_CHROMIUM"),
    headless: true,
    // Root in a container has no user namespaces for Chromium's sandbox.
    args: [...(process.getuid && process.getuid() === 0 ? ["--no-sandbox"] : []), "--autoplay-policy=no-user-gesture-required", "--mute-audio"],
  });
  try {
    const all = await (await fetch(`${url}api/events`)).json();
    const key = await desktop(browser, url, all, docs, logDir);
    await phone(browser, url, docs, logDir, key);
    log("screenshots:", path.join(docs, "viewer-desktop.png"), path.join(docs, "viewer-phone.png"));

    // The marks are in the diary: teach reads the file itself, and ppd-train
    // fed with them gains the false alarm as a negative example.
    const labels = path.join(work, "teach", "labels.json");
    mkdirSync(path.dirname(labels), { recursive: true });
    const said = execFileSync(env("PPD_DIARY"), ["teach", diary, "--from-marks", "--output", labels], { encoding: "utf8" });
    log(said.trim().split("\n")[0]);
    const entries = JSON.parse(readFileSync(labels, "utf8"));
    const [drive, id] = key.split(":").map(Number);
    const alarm = all.find((e) => e.drive === drive && e.id === id);
    assert.ok(entries.some((l) => l["not-event"] === TYPE && l.start === alarm.start && l.end === alarm.end), "the false alarm is a not-event label");
    assert.ok(entries.some((l) => l.event === "cut-in"), "the reviewed event is a positive label");
    const model = path.join(work, "teach", "my-events.json");
    const trained = execFileSync(env("PPD_TRAIN"), ["--model", model, labels], { encoding: "utf8" });
    log(trained.trim().split("\n").filter((l) => l.includes(TYPE)).join("\n"));
    const was = examplesOf(path.join(sourceRoot, "models", "events-default.json"), TYPE);
    const now = examplesOf(model, TYPE);
    const negatives = (list) => list.filter((x) => !x.positive).length;
    assert.equal(now.length, was.length + 1, "one more example of the event");
    assert.equal(negatives(now), negatives(was) + 1, "and it is a negative");
    const added = now.find((x) => !x.positive && x.anchor.start >= alarm.start - 1 && x.anchor.end <= alarm.end + 1);
    assert.ok(added, `the new negative is the false alarm's braking (${alarm.start}-${alarm.end} s)`);
    log(`ppd-train learned the false alarm: ${TYPE} ${was.length} -> ${now.length} examples, anchor ${added.anchor.type} ${added.anchor.start}-${added.anchor.end} s`);
    log("passed");
  } finally {
    await browser.close();
    server.kill("SIGTERM");
    rmSync(work, { recursive: true, force: true });
  }
}

main().then(() => process.exit(0), (err) => { console.error("[browser-viewer] FAILED:", err.stack || err); process.exit(1); });
