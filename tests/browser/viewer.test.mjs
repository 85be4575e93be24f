// The viewer in headless Chromium, as a person uses it: open the diary,
// filter the log to one event type, click an event, and see its clip play
// from the event's start while the map highlights its marker; then open an
// event from its map marker. On the way: names a user taught that are
// markup show as text and run nothing. A screenshot goes to the test log.
//
// Run by run-browser-test.sh (meson test browser-viewer), which installs
// playwright-core and finds the system's Chromium.
import assert from "node:assert/strict";
import { spawn, execFileSync } from "node:child_process";
import { mkdtempSync, mkdirSync, rmSync } from "node:fs";
import { createRequire } from "node:module";
import { tmpdir } from "node:os";
import path from "node:path";

const env = (name) => {
  const v = process.env[name];
  if (!v) throw new Error(`${name} is not set`);
  return v;
};
const require = createRequire(path.join(env("PPD_BROWSER_DEPS"), "package.json"));
const { chromium } = require("playwright-core");

const SCRIPT_NAME = "<script>window.__ppdInjected=1</script>";
const IMG_NAME = '<img src=x onerror="window.__ppdInjected=2">';
const TYPE = "sudden-stop-pedestrian";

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

async function main() {
  const work = mkdtempSync(path.join(tmpdir(), "ppd-viewer-test-"));
  const logDir = process.env.PPD_TEST_LOG_DIR || work;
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
    const page = await browser.newPage({ viewport: { width: 1440, height: 1100 } });
    const problems = [];
    page.on("pageerror", (err) => problems.push(`page error: ${err.message}`));
    page.on("dialog", (d) => { problems.push(`dialog: ${d.message()}`); d.dismiss(); });
    page.on("console", (m) => { if (m.type() === "error") problems.push(`console: ${m.text()}`); });

    await page.goto(url);
    await page.waitForSelector("body[data-ready=true]", { timeout: 15000 });
    const all = await (await page.request.get(`${url}api/events`)).json();
    assert.equal(await page.locator(".event-card").count(), all.length, "the log lists every event");

    // Taught names are text in the log, the filter and the summary, and ran nothing.
    for (const name of [SCRIPT_NAME, IMG_NAME]) {
      const card = page.locator(".event-card .type", { hasText: name });
      assert.equal(await card.count(), 1, `the event named ${name} shows its name as text`);
      assert.equal(await card.textContent(), name);
      assert.equal(await page.locator("#f-type option", { hasText: name }).count(), 1);
    }
    assert.equal(await page.locator("#event-log script, #event-log img, #summary-drive img, #f-type script").count(), 0, "no element made from a name");
    assert.equal(await page.evaluate(() => window.__ppdInjected), undefined, "a name's markup ran");

    // Filter to one type: the log shows exactly the API's events of that type.
    await page.selectOption("#f-type", TYPE);
    const expected = all.filter((e) => e.type === TYPE);
    await page.waitForFunction(
      ([type, n]) => { const t = [...document.querySelectorAll(".event-card .type")].map((x) => x.textContent); return t.length === n && t.every((x) => x === type); },
      [TYPE, expected.length], { timeout: 10000 });
    log(`filtered to ${TYPE}: ${expected.length} event(s)`);
    const target = expected.find((e) => e.clips.some((c) => c.url));
    assert.ok(target, `a ${TYPE} event with a clip`);
    const key = `${target.drive}:${target.id}`;
    const clip = target.clips.find((c) => c.url);
    const offset = target.stream_start - clip.stream_start;  // where the event starts in the clip

    // Click it: the clip plays from the event's start.
    await page.click(`.event-card[data-key="${key}"]`);
    await page.waitForFunction(() => { const v = document.getElementById("clip"); return !v.paused && v.played.length > 0 && v.currentTime > 0; }, null, { timeout: 20000 });
    const first = await page.evaluate(() => { const v = document.getElementById("clip"); return { src: v.currentSrc, t: v.currentTime, playedFrom: v.played.start(0) }; });
    await page.waitForTimeout(1200);
    const later = await page.evaluate(() => { const v = document.getElementById("clip"); return { t: v.currentTime, paused: v.paused, ended: v.ended }; });
    log(`clip ${first.src}: played from ${first.playedFrom.toFixed(3)} s (event offset ${offset.toFixed(3)} s), ${first.t.toFixed(3)} -> ${later.t.toFixed(3)} s`);
    assert.ok(first.src.endsWith(clip.url), `the video plays ${clip.url}`);
    assert.ok(Math.abs(first.playedFrom - offset) < 0.5, `playback starts at the event's start (${first.playedFrom} vs ${offset})`);
    assert.ok(Math.abs(first.t - offset) < 1.0, `the video is near the event's start when playing (${first.t})`);
    assert.ok(later.t > first.t + 0.3, `the video's time advances (${first.t} -> ${later.t})`);
    assert.equal(later.paused, false, "the video keeps playing");

    // The map highlights its marker, and only its; the details are the event's.
    const selected = page.locator("#map .marker.selected");
    assert.equal(await selected.count(), 1, "one highlighted marker");
    assert.equal(await selected.getAttribute("data-key"), key, "the selected event's marker is highlighted");
    assert.equal(await page.locator(`.event-card.selected`).getAttribute("data-key"), key);
    assert.equal(await page.locator("#details-type").textContent(), TYPE);
    const details = await page.locator("#details").textContent();
    assert.match(details, /pedestrian/, "the cause is shown");
    assert.match(details, new RegExp(`${target.stop_distance.toFixed(1)} m`), "the stop distance is shown");
    assert.match(details, /km\/h/, "the average speed is shown");
    assert.equal(await page.locator(`#timeline .bar.selected[data-key="${key}"]`).count(), 1, "the timeline marks it too");

    const screenshot = path.join(logDir, "browser-viewer.png");
    await page.screenshot({ path: screenshot, fullPage: true });
    log("screenshot:", screenshot);

    // Clicking a marker opens its event: clear the filter, click another.
    await page.click("#f-clear");
    const other = all.find((e) => e.drive === target.drive && e.type === "long-stopping");
    const otherKey = `${other.drive}:${other.id}`;
    await page.waitForSelector(`#map .marker[data-key="${otherKey}"]`, { timeout: 10000 });
    await page.locator(`#map .marker[data-key="${otherKey}"]`).click();
    await page.waitForFunction((k) => document.querySelector("#map .marker.selected")?.getAttribute("data-key") === k, otherKey, { timeout: 10000 });
    await page.waitForFunction(() => document.getElementById("details-type").textContent === "long-stopping", null, { timeout: 10000 });
    assert.equal(await page.locator(".event-card.selected").getAttribute("data-key"), otherKey, "the marker's event is selected in the log");
    assert.match(await page.locator("#video-note").textContent(), /no clip/, "an event without a clip says so");

    assert.equal(await page.evaluate(() => window.__ppdInjected), undefined, "a name's markup ran");
    assert.deepEqual(problems, [], "the page reported no errors");
    log("passed");
  } finally {
    await browser.close();
    server.kill("SIGTERM");
    rmSync(work, { recursive: true, force: true });
  }
}

main().then(() => process.exit(0), (err) => { console.error("[browser-viewer] FAILED:", err.stack || err); process.exit(1); });
