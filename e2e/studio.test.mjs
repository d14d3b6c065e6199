// End-to-end test of the teaching studio: `helplab serve` on loopback, each study's participant
// page in headless Chromium driven with real key presses and mouse drags, then the database read
// back through `helplab sessions list|export|replay` once the server has stopped.
//
// Run by e2e/run.sh (which builds helplab in release); by hand:
//   HELPLAB=target/release/helplab node --test e2e/studio.test.mjs
// Environment: HELPLAB (the binary), CHROMIUM (default /usr/bin/chromium), E2E_SHOTS (where the
// screenshots go; default a temporary folder, printed).

import { test, before, after } from "node:test";
import assert from "node:assert/strict";
import { execFileSync } from "node:child_process";
import { mkdtempSync, readFileSync, rmSync, symlinkSync, writeFileSync } from "node:fs";
import { createServer } from "node:http";
import { tmpdir } from "node:os";
import path from "node:path";
import { fileURLToPath } from "node:url";
import { chromium } from "playwright-core";
import { reviewing, request, setSpeed, sleep, startServer as startHelplab } from "./harness.mjs";

const here = path.dirname(fileURLToPath(import.meta.url));
const HELPLAB = path.resolve(process.env.HELPLAB || path.join(here, "..", "target", "release", "helplab"));
const CHROMIUM = process.env.CHROMIUM || "/usr/bin/chromium";
const work = mkdtempSync(path.join(tmpdir(), "help-e2e-"));
const shots = process.env.E2E_SHOTS || path.join(work, "screenshots");
const db = path.join(work, "studio.db");
// The built-in study's conditions, with questionnaires (NASA-TLX and two items of its own).
const studyFile = path.join(work, "study.toml");
writeFileSync(studyFile, `name = "studio"
[[conditions]]
name = "taxi-mbp"
study = "apprenticeship"
learner = "mbp-doormax"
[[conditions]]
name = "taxi-asking"
study = "apprenticeship"
learner = "mbp-doormax"
initiative = "agent"
[[conditions]]
name = "taxi-choose"
study = "apprenticeship"
learner = "mbp-doormax"
initiative = "teacher-chooses-start"
[[conditions]]
name = "taxi-practice"
study = "apprenticeship"
learner = "mbp-doormax"
practice = true
[[conditions]]
name = "highway-motivational"
study = "instruction"
learner = "q-learning"
instructor = "motivational"
[[conditions]]
name = "highway-directive"
study = "instruction"
learner = "rmax"
instructor = "directive"
[[conditions]]
name = "highway-associative"
study = "instruction"
learner = "q-learning"
instructor = "associative"
[[conditions]]
name = "mouse-task"
study = "demonstration"
[[conditions]]
name = "highway-practice"
study = "instruction"
learner = "rmax"
instructor = "directive"
practice = true
[[questionnaires]]
name = "workload"
nasa_tlx = true
[[questionnaires]]
name = "experience"
items = [{ id = "clear", likert = "The task was clear.", points = 7 }, { id = "comments", text = "Anything else?" }]
`);

let server = null, base = "", researcher = "", context = null, extraSessions = 0, wsSession = null;
// Per study: the session id, its token, what the page sent, the live metrics, the page's errors.
const sessions = {};

/** Starts `helplab serve` on a free loopback port and reads its address and researcher token. */
const startServer = (database = db, study = studyFile) => startHelplab(HELPLAB, database, study);

/** Stops the server with Ctrl-C (SIGINT), then SIGKILL if it lingers. */
async function stopServer() {
  if (!server || server.exitCode !== null) return;
  const exited = new Promise((r) => server.once("exit", r));
  server.kill("SIGINT");
  const done = await Promise.race([exited.then(() => true), sleep(10_000).then(() => false)]);
  if (!done) { server.kill("SIGKILL"); await exited; }
}

const api = (method, url, body, auth = true) => request(base, researcher, method, url, body, auth);

const helplab = (...args) => execFileSync(HELPLAB, [...args, "--db", db], { encoding: "utf8" });

/** Creates a participant in `condition` and opens their page; records what the page sends. */
async function open(condition) {
  const created = await api("POST", "/api/r/participants", { condition });
  const page = await context.newPage();
  const errors = [];
  page.on("pageerror", (e) => errors.push(String(e)));
  page.on("console", (m) => { if (m.type() === "error") errors.push(`${m.text()} (${m.location().url})`); });
  await page.goto(base + created.path);
  await page.waitForFunction(() => document.querySelector("#counters dd") !== null);
  assert.equal(await page.locator('meta[name="viewport"]').count(), 1, "the page sets a viewport for small screens");
  const s = { id: created.session, token: created.token, condition, page, errors };
  sessions[condition] = s;
  return s;
}

/** The session's view through the participant API. */
const view = (s) => api("GET", `/api/s/${s.token}/view`, undefined, false);

/** The events the page sent over its websocket (the init script records them). */
const sent = (s) => s.page.evaluate(() => window.__sent.map((t) => JSON.parse(t)).filter((e) => e.type !== "view"));

/** Waits until every message the page sent has been answered and the view says `pred`. */
async function settle(s, pred = () => true, what = "the expected state") {
  const deadline = Date.now() + 30_000;
  for (;;) {
    const n = (await sent(s)).length;
    const v = await view(s);
    if (v.seq === n && pred(v)) return v;
    if (Date.now() > deadline) throw new Error(`${s.condition}: timed out waiting for ${what}: ${JSON.stringify(v.metrics)}`);
    await sleep(50);
  }
}

/** Sets the page's speed slider as a person would (an input event). */

/** The page's counter `key` once it shows `want` (the page redraws after the server answers), or what it shows after 10 s. */
async function counter(s, key, want) {
  await s.page
    .waitForFunction(([k, w]) => document.querySelector(`#counters dd[data-key="${k}"]`)?.textContent === w, [key, want], { timeout: 10_000 })
    .catch(() => {});
  return s.page.locator(`#counters dd[data-key="${key}"]`).textContent();
}

async function finish(s, name) {
  await s.page.screenshot({ path: path.join(shots, name + ".png") });
  s.sent = await sent(s);
  s.view = await view(s);
  assert.deepEqual(s.errors, [], `${s.condition}: the page logged errors`);
}

before(async () => {
  ({ child: server, addr: base, token: researcher } = await startServer());
  context = await chromium.launchPersistentContext(path.join(work, "profile"), {
    executablePath: CHROMIUM,
    headless: true,
    viewport: { width: 1400, height: 900 },
    args: ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
      "--disable-background-networking", "--disable-component-update", "--disable-sync"],
  });
  await context.addInitScript(() => {
    window.__sent = [];
    const send = WebSocket.prototype.send;
    WebSocket.prototype.send = function (data) {
      window.__sent.push(String(data)); window.__ws = this;
      const r = send.call(this, data);
      if (window.__afterSend) window.__afterSend(String(data));
      return r;
    };
    // Every caption the page shows, in order (what the person saw).
    window.__captions = [];
    document.addEventListener("DOMContentLoaded", () => {
      const el = document.getElementById("phase");
      if (el) new MutationObserver(() => window.__captions.push(el.textContent)).observe(el, { childList: true, characterData: true, subtree: true });
    });
  });
});

after(async () => {
  if (context) await context.close().catch(() => {});
  await stopServer();
  if (!process.env.E2E_SHOTS && !process.env.E2E_KEEP) rmSync(work, { recursive: true, force: true });
});

test("apprenticeship: watch the agent's episode, then give a trace with the arrow keys, P and D", async () => {
  const s = await open("taxi-mbp");
  const { page } = s;
  await setSpeed(page, 30);
  await page.waitForFunction(() => /Did the agent do well/.test(document.getElementById("phase").textContent), null, { timeout: 30_000 });
  // Click "Give a trace", then drive and hand it over with the keys: Enter must only hand the
  // trace over, not also click the button clicked last (which would start another trace).
  await page.locator("#trace").click();
  await page.waitForFunction(() => /Your trace/.test(document.getElementById("phase").textContent));
  // "valid traces" says what it means where it is shown.
  assert.match(await page.locator("#counters dt", { hasText: "valid traces" }).getAttribute("title"), /does better than the agent/);
  const keys = ["ArrowDown", "ArrowRight", "ArrowUp", "ArrowLeft", "p", "ArrowDown", "d"];
  for (const k of keys) await page.keyboard.press(k);
  let v = await settle(s, (v) => v.world.trace && v.world.trace.steps.length === keys.length, "the trace's moves");
  // The moves follow the real dynamics: each step starts where the previous one ended.
  const steps = v.world.trace.steps;
  assert.equal(steps[0][0], v.world.trace.start);
  for (let i = 1; i < steps.length; i++) assert.equal(steps[i][0], steps[i - 1][3]);
  assert.deepEqual(steps.map((t) => t[1]), [0, 2, 1, 3, 4, 0, 5]);
  assert.equal(v.world.state, steps[steps.length - 1][3]);
  await page.screenshot({ path: path.join(shots, "apprenticeship-trace.png") });
  await page.keyboard.press("Enter");
  v = await settle(s, (v) => v.metrics.traces === 1 && v.metrics.phase === "review", "the next episode");
  assert.deepEqual((await sent(s)).map((e) => e.type).filter((t) => t !== "move"), ["start_trace", "finish_trace"], "one key, one action");
  assert.equal(v.metrics.episodes, 2);
  assert.equal(await counter(s, "traces", "1"), "1");
  // The next episode: watch it, then let the agent go on.
  await page.waitForFunction(() => /Did the agent do well/.test(document.getElementById("phase").textContent), null, { timeout: 30_000 });
  await page.keyboard.press("n");
  v = await settle(s, (v) => v.metrics.declined === 1, "the decline");
  await finish(s, "apprenticeship");
  assert.deepEqual(s.sent.map((e) => e.type), ["start_trace", ...keys.map(() => "move"), "finish_trace", "decline"]);
});

test("apprenticeship, agent-initiated: the agent asks before its episode, the person answers with a trace, then declines", async () => {
  const s = await open("taxi-asking");
  const { page } = s;
  await setSpeed(page, 30);
  await page.waitForFunction(() => /The agent asks/.test(document.getElementById("phase").textContent), null, { timeout: 30_000 });
  let v = await settle(s, (v) => v.metrics.phase === "question", "the question");
  assert.equal(v.metrics.episodes, 0, "it asks before it acts");
  assert.equal(v.world.state, v.world.question, "the page shows the start it asks about");
  await page.keyboard.press("t");
  await page.waitForFunction(() => /Your trace/.test(document.getElementById("phase").textContent));
  v = await settle(s, (v) => v.metrics.phase === "tracing", "the trace");
  assert.equal(v.world.trace.start, v.world.question, "the trace starts where the agent asked");
  for (const k of ["ArrowUp", "ArrowRight"]) await page.keyboard.press(k);
  await settle(s, (v) => v.world.trace && v.world.trace.steps.length === 2, "the trace's moves");
  await page.keyboard.press("Enter");
  v = await settle(s, (v) => v.metrics.traces === 1 && v.metrics.phase !== "tracing", "the answer");
  assert.equal(v.metrics.questions, 1);
  assert.ok(v.metrics.episodes >= 1, "the episode from that start played");
  if (v.metrics.phase === "question") {
    await page.waitForFunction(() => /The agent asks/.test(document.getElementById("phase").textContent), null, { timeout: 30_000 });
    await page.keyboard.press("n");
    v = await settle(s, (v) => v.metrics.declined === 1, "the decline");
    assert.equal(v.metrics.questions, 2, "a declined question counts too");
  }
  await page.screenshot({ path: path.join(shots, "apprenticeship-asking.png") });
  await finish(s, "apprenticeship-asking");
});

/** Opens a participant page of `condition` that is not one of the sessions checked at the end. */
async function openExtra(condition) {
  const created = await api("POST", "/api/r/participants", { condition });
  extraSessions += 1;
  const page = await context.newPage();
  const errors = [];
  page.on("pageerror", (e) => errors.push(String(e)));
  await page.goto(base + created.path);
  await page.waitForFunction(() => document.querySelector("#counters dd") !== null);
  return { id: created.session, token: created.token, path: created.path, condition, page, errors };
}

/** The state drawn on the grid. */
const drawn = (page) => page.locator("#grid").evaluate((el) => Number(el.dataset.state));
/** The page's captions since `from` (what the person saw, in order). */
const captions = (page, from = 0) => page.evaluate((f) => window.__captions.slice(f), from);

test("apprenticeship review: step through the episode; the screen stays on the step chosen whatever the server sends; a trace starts from the episode's start and says so", async () => {
  const s = await openExtra("taxi-mbp");
  const { page } = s;
  await setSpeed(page, 30);
  await reviewing(page);
  let v = await view(s);
  const n = v.world.episode.length;
  const stateAt = (i) => (i === 0 ? v.world.episode_start : v.world.episode[i - 1][3]);
  assert.equal(await page.locator("#step-label").textContent(), `step ${n} of ${n}`, "the review opens at the episode's end");
  assert.equal(await drawn(page), v.world.state);
  for (let k = 0; k < 3; k++) await page.keyboard.press("ArrowLeft");
  assert.equal(await page.locator("#step-label").textContent(), `step ${n - 3} of ${n}`);
  assert.equal(await drawn(page), stateAt(n - 3), "the state after the step chosen");
  // Whatever comes from the server now, the screen stays where the person put it: a view sent
  // to the page unasked, the answer to a refused click, the speed control, a resize.
  const sentBefore = (await sent(s)).length;
  await page.evaluate(() => window.__ws.send('{"type":"view"}'));
  // A button that does nothing in the review is disabled; the same input sent anyway is refused.
  assert.equal(await page.locator("#finish").isDisabled(), true, "no trace to hand over in the review");
  await page.evaluate(() => window.__ws.send('{"type":"finish_trace"}'));
  await page.waitForFunction(() => /not possible now/.test(document.getElementById("message").textContent));
  await setSpeed(page, 3);
  await page.setViewportSize({ width: 700, height: 900 });
  await sleep(1500);
  assert.equal((await sent(s)).length, sentBefore + 1, "the refused input reached the server");
  assert.equal(await drawn(page), stateAt(n - 3), "the screen stayed on the chosen step");
  assert.equal(await page.locator("#step-label").textContent(), `step ${n - 3} of ${n}`);
  assert.match(await page.locator("#phase").textContent(), new RegExp(`^Step ${n - 3} of ${n}`));
  // The slider goes anywhere; Home to the start.
  await page.locator("#step").evaluate((el) => { el.value = "1"; el.dispatchEvent(new Event("input", { bubbles: true })); });
  assert.equal(await drawn(page), stateAt(1));
  await page.keyboard.press("Home");
  assert.equal(await drawn(page), v.world.episode_start);
  await page.keyboard.press("End");
  assert.equal(await drawn(page), v.world.state);
  await page.keyboard.press("ArrowLeft");
  // A trace starts from the episode's start, whatever step is shown, and the page says so.
  await page.keyboard.press("t");
  v = await settle(s, (v) => v.metrics.phase === "tracing", "the trace");
  assert.equal(v.world.trace.start, v.world.episode_start);
  await page.waitForFunction(() => /Your trace from the episode's start/.test(document.getElementById("phase").textContent));
  assert.equal(await drawn(page), v.world.episode_start);
  assert.equal(await page.locator("#stepper").isVisible(), false, "no stepping while tracing");
  // Thrown away: back to the review, on the step the person had chosen.
  await page.keyboard.press("Escape");
  await settle(s, (v) => v.metrics.phase === "review", "the review again");
  await reviewing(page);
  assert.equal(await page.locator("#step-label").textContent(), `step ${n - 1} of ${n}`);
  assert.equal(await drawn(page), stateAt(n - 1));
  // Ending the session mid-trace: the screen stays on the trace, not the episode's end.
  await page.keyboard.press("t");
  await settle(s, (v) => v.metrics.phase === "tracing", "another trace");
  await page.keyboard.press("ArrowUp");
  v = await settle(s, (v) => v.world.trace && v.world.trace.steps.length === 1, "its move");
  const traced = v.world.state;
  await page.waitForFunction((st) => document.getElementById("grid").dataset.state === String(st), traced);
  page.once("dialog", (d) => d.accept());
  await page.locator("#end").click();
  v = await settle(s, (v) => v.metrics.ended, "the end");
  await page.waitForFunction(() => document.getElementById("ended").style.display === "block");
  assert.equal(await drawn(page), traced, "the end keeps the state the person was looking at");
  assert.deepEqual(s.errors, []);
  await page.close();
});

test("the server killed (kill -9) during the review: the screen stays on the step chosen, and a key pressed says the page is disconnected", async () => {
  // A server of its own (another database), so that the other tests' server runs on.
  const own = await startServer(path.join(work, "killed.db"));
  const created = await (await fetch(own.addr + "/api/r/participants", {
    method: "POST", body: JSON.stringify({ condition: "taxi-mbp" }), headers: { Authorization: "Bearer " + own.token },
  })).json();
  const page = await context.newPage();
  const errors = [];
  page.on("pageerror", (e) => errors.push(String(e)));
  await page.goto(own.addr + created.path);
  await setSpeed(page, 30);
  await reviewing(page);
  for (let k = 0; k < 4; k++) await page.keyboard.press("ArrowLeft");
  const label = await page.locator("#step-label").textContent(), state = await drawn(page);
  const exited = new Promise((r) => own.child.once("exit", r));
  own.child.kill("SIGKILL");
  await exited;
  await page.waitForFunction(() => /Disconnected/.test(document.getElementById("message").textContent), null, { timeout: 10_000 });
  assert.deepEqual([await page.locator("#step-label").textContent(), await drawn(page)], [label, state], "the screen stays");
  // A key that would go to the server: nothing is sent, and the page says why.
  await page.keyboard.press("n");
  await sleep(300);
  assert.match(await page.locator("#message").textContent(), /Disconnected: reload the page/);
  assert.deepEqual([await page.locator("#step-label").textContent(), await drawn(page)], [label, state]);
  // Stepping still works: it is the page's own.
  await page.keyboard.press("ArrowRight");
  assert.notEqual(await page.locator("#step-label").textContent(), label);
  assert.deepEqual(errors, []);
  await page.close();
});

test("two tabs of one session: a decision about an episode the session has left is refused, said, and the page plays the current one", async () => {
  const a = await openExtra("taxi-mbp");
  const b = { ...a, page: await context.newPage() };
  await b.page.goto(base + a.path);
  for (const p of [a.page, b.page]) { await setSpeed(p, 30); await reviewing(p); }
  await b.page.keyboard.press("n");
  let v = await settle(b, (v) => v.metrics.declined === 1, "the other tab's decline");
  assert.equal(v.world.episode_number, 2);
  // Tab a still shows episode 1; its decline names it, and is refused.
  await a.page.keyboard.press("n");
  await a.page.waitForFunction(() => /another page of this session moved on/.test(document.getElementById("message").textContent));
  await a.page.waitForFunction(() => /^The agent's episode 2/.test(document.getElementById("phase").textContent), null, { timeout: 10_000 });
  await reviewing(a.page);
  v = await view(a);
  assert.deepEqual([v.metrics.declined, v.metrics.episodes, v.metrics.refused], [1, 2, 1], "nothing declined that was not seen");
  assert.equal(await drawn(a.page), v.world.state);
  const sentA = (await sent(a)).filter((e) => e.type === "decline");
  assert.deepEqual(sentA, [{ type: "decline", episode: 1 }]);
  await a.page.close(); await b.page.close();
});

test("two tabs of one session: a move of a trace the session has left is refused, never added to the next trace", async () => {
  const a = await openExtra("taxi-mbp");
  const b = { ...a, page: await context.newPage() };
  await setSpeed(a.page, 30);
  await reviewing(a.page);
  await a.page.keyboard.press("t");
  await settle(a, (v) => v.metrics.phase === "tracing", "a's trace");
  // Tab b opens on a's trace of episode 1; a hands it over and begins a trace of episode 2.
  await b.page.goto(base + a.path);
  await b.page.waitForFunction(() => /Your trace/.test(document.getElementById("phase").textContent), null, { timeout: 10_000 });
  await a.page.keyboard.press("ArrowUp");
  await a.page.keyboard.press("Enter");
  await settle(a, (v) => v.metrics.traces === 1 && v.metrics.phase === "review", "the next episode");
  await reviewing(a.page);
  await a.page.keyboard.press("t");
  let v = await settle(a, (v) => v.metrics.phase === "tracing" && v.world.episode_number === 2, "a's second trace");
  // b still shows the first trace: its move names episode 1 and is refused.
  await b.page.keyboard.press("ArrowDown");
  await b.page.waitForFunction(() => /this page showed episode 1, but the session is at episode 2/.test(document.getElementById("message").textContent), null, { timeout: 10_000 });
  v = await view(a);
  assert.equal(v.world.trace.steps.length, 0, "nothing added to the second trace");
  await a.page.close(); await b.page.close();
});

// (Waits for the review's words as the old page said them too, so that this test fails on the
// old page for what it did, not for the words.)
const waitReview = (page) => page.waitForFunction(() => /Did the agent do well/.test(document.getElementById("phase").textContent), null, { timeout: 30_000 });
/** Waits until the page has shown the review since caption `from` (not the review shown before). */
const reviewSince = (page, from) => page.waitForFunction((f) => window.__captions.slice(f).some((c) => /Did the agent do well/.test(c)), from, { timeout: 30_000 });

test("practice ending: the study's first episode is played even when it has the practice's number, and starting the study during an animation plays one animation", async () => {
  // Right after watching practice episode 1: the study's episode 1 is a new episode (another
  // seed); the old page took it for the one watched and showed its end without playing it.
  const a = await openExtra("taxi-practice");
  await setSpeed(a.page, 30);
  await waitReview(a.page);
  const practiced = await view(a);
  assert.equal(practiced.world.episode_number, 1);
  let from = (await captions(a.page)).length;
  await a.page.locator("#start-study").click();
  let v = await settle(a, (v) => v.metrics.practice === false, "the start of the study");
  assert.equal(v.world.episode_number, 1, "the same episode number as the practice's");
  await reviewSince(a.page, from);
  let seen = await captions(a.page, from);
  assert.ok(seen.some((c) => new RegExp(`^The agent's episode 1: \\w+ \\(${v.world.episode.length}/${v.world.episode.length}\\)`).test(c)), `the study's episode was played: ${JSON.stringify(seen.slice(0, 3))}`);
  assert.equal(await drawn(a.page), v.world.state);
  await a.page.close();

  // During the animation of practice episode 2: one animation, the study's, and once the review
  // is shown nothing redraws it.
  const b = await openExtra("taxi-practice");
  await setSpeed(b.page, 30);
  await waitReview(b.page);
  await b.page.keyboard.press("n");
  await b.page.waitForFunction(() => /^The agent's episode 2: /.test(document.getElementById("phase").textContent), null, { timeout: 30_000 });
  from = (await captions(b.page)).length;
  await b.page.locator("#start-study").click();
  v = await settle(b, (v) => v.metrics.practice === false, "the start of the study");
  await reviewSince(b.page, from);
  const reviewAt = (await captions(b.page)).length;
  await sleep(3000);
  seen = await captions(b.page, from);
  const after = await captions(b.page, reviewAt);
  assert.ok(after.every((c) => /Did the agent do well/.test(c)), `nothing but the review after it is shown: ${JSON.stringify(after.slice(0, 3))}`);
  const frames = seen.filter((c) => /^The agent's episode \d+: /.test(c));
  const firstStudy = frames.findIndex((c) => /^The agent's episode 1: /.test(c));
  assert.ok(firstStudy >= 0, "the study's episode was played");
  assert.ok(frames.slice(firstStudy).every((c) => /^The agent's episode 1: /.test(c)), "the practice's animation stopped: no two animations at once");
  assert.equal(await drawn(b.page), v.world.state);
  assert.deepEqual([...a.errors, ...b.errors], []);
  await b.page.close();
});

test("apprenticeship, teacher-chooses-start: the question shows the agent's suggestion; the person picks a start; the trace starts there; the log and replay show it", async () => {
  const s = await open("taxi-choose");
  const { page } = s;
  await setSpeed(page, 30);
  await page.waitForFunction(() => /The agent asks about a start it is not sure of/.test(document.getElementById("phase").textContent), null, { timeout: 30_000 });
  let v = await settle(s, (v) => v.metrics.phase === "question", "the question");
  assert.equal(v.world.may_choose_start, true);
  const asked = v.world.question, suggested = v.world.suggestion.start;
  // The caption says "another" start only when the suggestion is another.
  assert.match(await page.locator("#phase").textContent(), suggested === asked ? /suggests a trace from that start itself/ : /, and suggests another\./);
  assert.equal(await page.locator("#choose").isVisible(), true);
  assert.match(await page.locator("#suggested-start").textContent(), /^taxi at row \d, column \d; passenger at [RGYB]; destination [RGYB] \(its plan from there meets \d+ moves/);
  assert.equal(await drawn(page), suggested, "the suggested start is shown first");
  await page.locator('input[name="start-choice"][value="asked"]').check();
  assert.equal(await drawn(page), asked, "then the start it asks about");
  // Pick a terminal state (taxi at R, passenger delivered at R): refused, with the reason.
  const grid = page.locator("#grid");
  await grid.click({ position: { x: 40, y: 40 } });
  await page.locator("#pick-pass").selectOption("0");
  await page.locator("#pick-dest").selectOption("0");
  assert.equal(await drawn(page), 0);
  await page.keyboard.press("t");
  await page.waitForFunction(() => /terminal/.test(document.getElementById("message").textContent));
  v = await settle(s, (v) => v.metrics.refused === 1, "the refused start");
  assert.equal(v.metrics.phase, "question", "a refused start changes nothing");
  // A start of one's own: taxi at row 3, column 3, passenger at R, destination G.
  await page.locator("#pick-dest").selectOption("1");
  await grid.click({ position: { x: 200, y: 200 } });
  const picked = ((2 * 5 + 2) * 5 + 0) * 4 + 1;
  assert.equal(await drawn(page), picked);
  await page.locator("#trace").click();
  v = await settle(s, (v) => v.metrics.phase === "tracing", "the trace");
  assert.equal(v.world.trace.start, picked, "the trace starts where the person picked");
  await page.waitForFunction(() => /^Your trace from taxi at row 3, column 3; passenger at R; destination G/.test(document.getElementById("phase").textContent));
  for (const k of ["ArrowUp", "ArrowLeft"]) await page.keyboard.press(k);
  v = await settle(s, (v) => v.world.trace && v.world.trace.steps.length === 2, "the trace's moves");
  assert.equal(v.world.trace.steps[0][0], picked);
  await page.keyboard.press("Enter");
  v = await settle(s, (v) => v.metrics.traces === 1 && v.metrics.phase !== "tracing", "the answer");
  assert.equal(v.metrics.questions, 1, "one question, one trace, whatever the start");
  if (v.metrics.phase === "question") {
    // The next question opens on the start the agent suggests, not on the one picked before.
    await page.waitForFunction((st) => document.getElementById("grid").dataset.state === String(st), v.world.suggestion.start, { timeout: 10_000 });
    assert.equal(await page.locator('input[name="start-choice"][value="suggested"]').isChecked(), true);
  }
  await finish(s, "apprenticeship-choose");
  const starts = s.sent.filter((e) => e.type === "start_trace");
  assert.deepEqual(starts, [{ type: "start_trace", start: 0, episode: 0 }, { type: "start_trace", start: picked, episode: 0 }], "the event carries the start (and the episode shown: none yet)");
  // The log: the start as sent, the terminal one refused with its reason.
  const [, ...events] = helplab("sessions", "export", String(s.id)).trim().split("\n").map((l) => JSON.parse(l));
  const logged = events.filter((e) => e.event.type === "start_trace");
  assert.deepEqual(logged.map((e) => [e.event.start, e.accepted]), [[0, false], [picked, true]]);
  assert.match(logged[0].error, /terminal/);
  // The researcher's replay at the event after the start: the trace from the picked start.
  const at = events.findIndex((e) => e.event.start === picked) + 1;
  const replayed = await api("GET", `/api/r/sessions/${s.id}/view?at=${at}`);
  assert.equal(replayed.world.trace.start, picked);
  assert.equal(replayed.metrics.phase, "tracing");
});

/** Runs the highway for a few steps (space, wait, space) and waits for the page to settle. */
async function drive(s, steps) {
  const before = (await view(s)).metrics.steps;
  await s.page.keyboard.press(" ");
  await s.page.waitForFunction(([b, n]) => {
    const dd = document.querySelector('#counters dd[data-key="steps"]');
    return dd && Number(dd.textContent) >= b + n;
  }, [before, steps], { timeout: 30_000 });
  await s.page.keyboard.press(" ");
  await s.page.waitForFunction(() => /PAUSED/.test(document.getElementById("phase").textContent));
  return settle(s, () => true, "the paused highway");
}

test("instruction, motivational: pause with space, reward with + and - and a digit", async () => {
  const s = await open("highway-motivational");
  const { page } = s;
  await setSpeed(page, 30);
  assert.match(await page.locator("#phase").textContent(), /PAUSED/);
  await drive(s, 8);
  await page.keyboard.type("+");
  await page.waitForFunction(() => /reward \+_/.test(document.getElementById("phase").textContent));
  await page.keyboard.type("5");
  let v = await settle(s, (v) => v.metrics.rewards === 1, "the first reward");
  // A second reward in the same pause is refused by the server: the page says why and goes on.
  await page.keyboard.type("-");
  await page.keyboard.press("Enter");
  v = await settle(s, (v) => v.metrics.refused === 1, "the refused reward");
  await page.waitForFunction(() => /one input of each kind per pause/.test(document.getElementById("message").textContent));
  assert.equal(await page.locator("#message").getAttribute("class"), "message error");
  assert.equal(v.metrics.rewards, 1);
  await drive(s, 5);
  await page.keyboard.type("-");
  await page.keyboard.press("Enter");
  await drive(s, 3);
  await page.keyboard.type("-");
  await page.keyboard.type("3");
  v = await settle(s, (v) => v.metrics.rewards === 3, "three rewards");
  assert.equal(v.metrics.interactions, 3);
  assert.equal(await counter(s, "rewards", "3"), "3");
  await finish(s, "instruction-motivational");
  const rewards = s.sent.filter((e) => e.type === "reward").map((e) => e.value);
  assert.deepEqual(rewards, [5, -1, -1, -3]);
  assert.ok(s.sent.filter((e) => e.type === "advance").every((e) => e.steps === 1));
  assert.equal(s.view.metrics.steps, s.sent.filter((e) => e.type === "advance").length);
});

test("instruction: a pause while a step is on its way says that the world moved once more", async () => {
  const s = await openExtra("highway-directive");
  const { page } = s;
  await setSpeed(page, 30);
  // The person presses space just as the page sends a step: the step's answer still comes.
  await page.evaluate(() => {
    window.__afterSend = (d) => {
      if (!d.includes('"advance"')) return;
      window.__afterSend = null;
      document.dispatchEvent(new KeyboardEvent("keydown", { key: " " }));
    };
  });
  await page.keyboard.press(" ");
  await page.waitForFunction(() => /one more step as you paused/.test(document.getElementById("message").textContent), null, { timeout: 10_000 });
  assert.match(await page.locator("#phase").textContent(), /PAUSED/);
  const v = await view(s);
  assert.equal(v.metrics.steps, 1, "the step on its way was taken, and no other");
  assert.deepEqual(s.errors, []);
  await page.close();
});

test("instruction, directive: pause with space, give an action with an arrow", async () => {
  const s = await open("highway-directive");
  const { page } = s;
  await setSpeed(page, 30);
  await drive(s, 6);
  await page.keyboard.press("ArrowLeft");
  await settle(s, (v) => v.metrics.actions === 1, "the action");
  // A reward is not an input of a directive session: the page gives none.
  await page.keyboard.type("+");
  await page.keyboard.type("4");
  await drive(s, 4);
  await page.keyboard.press("ArrowRight");
  await settle(s, (v) => v.metrics.actions === 2, "the second action");
  assert.equal(await page.locator('#counters dd[data-key="practice_events"]').count(), 0, "no practice, no practice counter");
  await finish(s, "instruction-directive");
  const inputs = s.sent.filter((e) => e.type !== "advance");
  assert.deepEqual(inputs.map(({ at, ...e }) => e), [{ type: "action", action: 0 }, { type: "action", action: 2 }]);
  // Each names the step it was given on: the steps advanced before it.
  assert.deepEqual(inputs.map((e) => e.at), inputs.map((e) => s.sent.slice(0, s.sent.indexOf(e)).filter((x) => x.type === "advance").length));
  assert.equal(s.view.metrics.rewards, 0);
});

test("instruction, associative: name a cluster with a digit, end (said once, controls disabled), answer the questionnaires", async () => {
  const s = await open("highway-associative");
  const { page } = s;
  await setSpeed(page, 30);
  await drive(s, 5);
  await page.keyboard.type("2");
  const v = await settle(s, (v) => v.metrics.clusters === 1, "the cluster");
  assert.equal(v.world.active_cluster, 2);
  // The end: said once, and the controls are disabled.
  page.once("dialog", (d) => d.accept());
  await page.locator("#end").click();
  await settle(s, (v) => v.metrics.ended, "the end");
  await page.waitForFunction(() => document.getElementById("pause").disabled && document.getElementById("end").disabled);
  assert.equal((await page.locator("body").innerText()).match(/has ended/g).length, 1, "the end is said once");
  assert.equal(await page.locator("#ended").isVisible(), true);
  // The questionnaires, at the end: a Likert item, the NASA-TLX sliders, free text.
  await page.waitForSelector("#questionnaire fieldset");
  assert.equal(await page.locator("#questionnaire fieldset").count(), 8);
  await page.locator('#questionnaire input[name="experience/clear"][value="6"]').check();
  for (const [item, value] of [["mental", 75], ["physical", 50], ["temporal", 50], ["performance", 50], ["effort", 50], ["frustration", 50]]) {
    await page.locator(`#questionnaire fieldset[data-item="${item}"] input`).evaluate((el, v) => {
      el.value = String(v);
      el.dispatchEvent(new Event("input", { bubbles: true }));
    }, value);
  }
  await page.locator('#questionnaire fieldset[data-item="comments"] textarea').fill("The clusters were hard to name.");
  await page.locator("#questionnaire-submit").click();
  const answered = await settle(s, (v) => v.metrics.answers === 8, "the answers");
  assert.equal(answered.answered.length, 8);
  await page.waitForFunction(() => /Thank you for your answers/.test(document.getElementById("questionnaire").textContent));
  assert.equal(await page.locator("#ended").textContent(), "The session has ended. Thank you!", "thanked once every answer is stored");
  await finish(s, "instruction-associative");
  assert.deepEqual(s.sent.filter((e) => e.type !== "advance" && e.type !== "answer").map(({ at, ...e }) => e), [{ type: "cluster", cluster: 2 }, { type: "end" }]);
  const answers = Object.fromEntries(s.sent.filter((e) => e.type === "answer").map((e) => [e.questionnaire + "/" + e.item, e.value]));
  assert.deepEqual([answers["experience/clear"], answers["workload/mental"], answers["workload/effort"], answers["experience/comments"]],
    [6, 75, 50, "The clusters were hard to name."]);
});

test("consent first: the agent's first episode plays only after the person agrees", async () => {
  const study = path.join(work, "consent.toml");
  writeFileSync(study, `name = "consent"\nconsent = "I agree that my key presses are recorded."\n[[conditions]]\nname = "taxi"\nstudy = "apprenticeship"\nlearner = "mbp-doormax"\n`);
  const other = await startServer(path.join(work, "consent.db"), study);
  try {
    const r = await fetch(other.addr + "/api/r/participants", { method: "POST", body: JSON.stringify({ condition: "taxi" }), headers: { Authorization: "Bearer " + other.token } });
    const created = await r.json();
    const page = await context.newPage();
    const errors = [];
    page.on("pageerror", (e) => errors.push(String(e)));
    await page.goto(other.addr + created.path);
    await page.waitForSelector("#overlay", { state: "visible" });
    await setSpeed(page, 30);
    await sleep(1500);
    assert.deepEqual((await captions(page)).filter((c) => /The agent's episode/.test(c)), [], "nothing plays behind the consent form");
    assert.equal(await page.locator("#grid").evaluate((el) => el.dataset.state), undefined, "nothing is drawn behind it");
    // Agreed with the keyboard (the form puts the focus on its button): the focus then goes on to a
    // control of the page, not to the page's body behind the closed form.
    assert.equal(await page.evaluate(() => document.activeElement?.id), "consent-accept");
    await page.keyboard.press("Enter");
    await reviewing(page);
    assert.ok((await captions(page)).some((c) => /^The agent's episode 1: /.test(c)), "the first episode plays once agreed");
    const focus = await page.evaluate(() => {
      const el = document.activeElement;
      const visible = !!el && el.getClientRects().length > 0 && getComputedStyle(el).visibility !== "hidden";
      return { tag: el?.tagName, id: el?.id, visible, inOverlay: !!el?.closest("#overlay") };
    });
    assert.ok(focus.tag !== "BODY" && focus.visible && !focus.inOverlay, `after agreeing the focus is on a control of the page: ${JSON.stringify(focus)}`);
    assert.deepEqual(errors, []);
    await page.close();
  } finally {
    const exited = new Promise((r) => other.child.once("exit", r));
    other.child.kill("SIGINT");
    await exited;
  }
});

test("a reload during the review reopens on the step chosen, without playing the episode again", async () => {
  const s = await openExtra("taxi-mbp");
  const { page } = s;
  await setSpeed(page, 30);
  await reviewing(page);
  const v = await view(s);
  const n = v.world.episode.length, back = Math.min(3, n);
  for (let k = 0; k < back; k++) await page.keyboard.press("ArrowLeft");
  assert.equal(await page.locator("#step-label").textContent(), `step ${n - back} of ${n}`);
  await page.reload();
  await page.waitForFunction(() => /^step \d+ of \d+$/.test(document.getElementById("step-label").textContent), null, { timeout: 10_000 });
  await sleep(500);
  assert.equal(await page.locator("#step-label").textContent(), `step ${n - back} of ${n}`, "the step chosen");
  assert.deepEqual((await captions(page)).filter((c) => /^The agent's episode \d+: /.test(c)), [], "no animation after the reload");
  const at = n - back, state = at === 0 ? v.world.episode_start : v.world.episode[at - 1][3];
  assert.equal(await drawn(page), state);
  assert.deepEqual(s.errors, []);
  await page.close();
});

test("two tabs of an instruction session: an input given on a step the session has left is refused, said, and the page shows where it is", async () => {
  const s = await openExtra("highway-directive");
  const { page } = s;
  const other = await context.newPage();
  await other.goto(base + s.path);
  await other.waitForFunction(() => document.querySelector("#counters dd") !== null);
  await setSpeed(page, 30);
  await drive(s, 5);
  const steps = (await view(s)).metrics.steps;
  await other.keyboard.press("ArrowLeft");
  await other.waitForFunction(() => /this page showed step 0, but the session is at step/.test(document.getElementById("message").textContent), null, { timeout: 10_000 });
  assert.equal((await view(s)).metrics.actions, 0, "the stale tab's action is not applied");
  assert.equal(await other.locator('#counters dd[data-key="steps"]').textContent(), String(steps), "the stale tab now shows where the session is");
  await page.keyboard.press("ArrowRight");
  const deadline = Date.now() + 10_000;
  while ((await view(s)).metrics.actions !== 1 && Date.now() < deadline) await sleep(50);
  const events = helplab("sessions", "export", String(s.id)).trim().split("\n").slice(1).map((l) => JSON.parse(l)).filter((e) => e.event.type === "action");
  assert.deepEqual(events.map((e) => [e.event.action, e.event.at, e.accepted]), [[0, 0, false], [2, steps, true]]);
  assert.deepEqual(s.errors, []);
  await other.close();
  await page.close();
});

test("apprenticeship, agent-initiated: between questions the person steps through the agent's own episodes; help and buttons fit the condition", async () => {
  const s = await openExtra("taxi-asking");
  const { page } = s;
  await setSpeed(page, 30);
  await page.waitForFunction(() => /The agent asks/.test(document.getElementById("phase").textContent), null, { timeout: 30_000 });
  assert.match(await page.locator("#help").textContent(), /asks when it is not sure/);
  assert.doesNotMatch(await page.locator("#help").textContent(), /Watch the agent's episode/);
  assert.equal(await page.locator("#decline").textContent(), "Decline: no trace from this start (N)");
  assert.equal(await page.locator("#finish").isDisabled(), true, "no trace to hand over");
  assert.equal(await page.locator("#played").isVisible(), false, "nothing played yet");
  await page.keyboard.press("n");
  const v = await settle(s, (v) => v.metrics.declined === 1 && v.metrics.phase !== "tracing", "the decline");
  if (v.metrics.phase !== "question") return; // the session ended on its budget: nothing to step through
  const played = v.world.played;
  assert.ok(played.length >= 1, "the agent played from the start it asked about");
  assert.equal(played.reduce((n, e) => n + e.steps.length, 0), v.metrics.agent_steps);
  await page.waitForSelector("#played", { state: "visible" });
  assert.match(await page.locator("#played-title").textContent(), new RegExp(`played ${played.length === 1 ? "1 episode" : played.length + " episodes"} on its own \\(${v.metrics.agent_steps} steps`));
  // Step into the first episode: its start, then its first step; back to the question.
  await page.keyboard.press("ArrowRight");
  assert.equal(await drawn(page), played[0].start);
  await page.keyboard.press("ArrowRight");
  assert.equal(await drawn(page), played[0].steps[0][3]);
  assert.match(await page.locator("#phase").textContent(), /The agent's own episode 1: step 1 of/);
  // Back to the question with the keyboard: Enter on the focused button, and the focus stays on a
  // control of the page (the button, or the next one if it is disabled now), never the body.
  await page.locator("#played-question").focus();
  await page.keyboard.press("Enter");
  assert.equal(await drawn(page), v.world.question, "back to the start it asks about");
  const focus = await page.evaluate(() => {
    const el = document.activeElement;
    return { tag: el?.tagName, id: el?.id, visible: !!el && el.getClientRects().length > 0, disabled: !!el?.disabled };
  });
  assert.ok(focus.tag !== "BODY" && focus.visible && !focus.disabled, `after Enter on "back to the question": ${JSON.stringify(focus)}`);
  assert.deepEqual((await sent(s)).map((e) => e.type), ["decline"], "stepping sends nothing");
  assert.deepEqual(s.errors, []);
  await page.close();
});

/** Ends a session from its page (the confirm accepted) and waits for its questionnaire. */
async function endForQuestions(page) {
  page.once("dialog", (d) => d.accept());
  await page.locator("#end").click();
  await page.waitForSelector("#questionnaire fieldset");
}
/** The answer events a session's log holds, from `sessions export`. */
const storedAnswers = (s) => helplab("sessions", "export", String(s.id)).trim().split("\n").slice(1).map((l) => JSON.parse(l))
  .filter((e) => e.event.type === "answer");

test("questionnaire keys belong to the form: space and digits in a text box, arrows on a slider, nothing sent to the paused world", async () => {
  const s = await openExtra("highway-directive");
  const { page } = s;
  await endForQuestions(page);
  await page.locator('#questionnaire fieldset[data-item="comments"] textarea').click();
  await page.keyboard.type("go 2 left");
  await page.locator('#questionnaire fieldset[data-item="mental"] input').focus();
  for (let k = 0; k < 3; k++) await page.keyboard.press("ArrowRight");
  await page.locator('#questionnaire fieldset[data-item="physical"] input').focus();
  for (let k = 0; k < 2; k++) await page.keyboard.press("ArrowLeft");
  await page.locator('#questionnaire input[name="experience/clear"][value="3"]').focus();
  await page.keyboard.press("Space");
  assert.equal(await page.locator('#questionnaire fieldset[data-item="comments"] textarea').inputValue(), "go 2 left", "space and digits go into the text box");
  assert.equal(await page.locator('#questionnaire fieldset[data-item="mental"] input').inputValue(), "65", "arrows move the slider");
  // Send (the form names the three scales left, and sends without them when asked again).
  await page.locator("#questionnaire-submit").click();
  await page.locator("#questionnaire-submit").click();
  await page.waitForFunction(() => /Stored \(4 of 8\)/.test(document.getElementById("questionnaire-status").textContent), null, { timeout: 10_000 });
  const types = (await sent(s)).map((e) => e.type);
  assert.deepEqual(types, ["end", "answer", "answer", "answer", "answer"], "no key became an action of the world");
  const v = await view(s);
  assert.deepEqual(v.stored_answers, { "experience/clear": 3, "experience/comments": "go 2 left", "workload/mental": 65, "workload/physical": 40 });
  assert.equal(v.metrics.refused, 0, "nothing was refused");
  assert.deepEqual(s.errors, []);
  await page.close();
});

test("questionnaire: an untouched slider is unanswered, a resend stores nothing twice, a reload shows what is stored, a change is a logged revision", async () => {
  const s = await openExtra("highway-associative");
  const { page } = s;
  await page.setViewportSize({ width: 1400, height: 950 });
  await endForQuestions(page);
  // The end says the questions are below, and the page shows them; the midpoint is no answer.
  assert.equal(await page.locator("#ended").textContent(), "The session has ended. Please answer the questions below.");
  const top = await page.locator("#questionnaire").evaluate((el) => [el.getBoundingClientRect().top, innerHeight]);
  assert.ok(top[0] >= 0 && top[0] < top[1] / 2, `the questionnaire is in view: its top at ${top[0]} of ${top[1]}`);
  const mental = page.locator('#questionnaire fieldset[data-item="mental"]');
  assert.doesNotMatch(await mental.innerText(), /very high\s*50/);
  assert.match(await mental.innerText(), /not answered yet/);
  // Two answers; the form names the six left and sends nothing until asked again.
  await mental.locator("input").focus();
  for (let k = 0; k < 5; k++) await page.keyboard.press("ArrowRight");
  await page.locator('#questionnaire input[name="experience/clear"][value="6"]').check();
  await page.locator("#questionnaire-submit").click();
  assert.match(await page.locator("#questionnaire-status").textContent(), /6 of 8 questions are not answered: Physical demand; Temporal demand/);
  assert.equal((await sent(s)).filter((e) => e.type === "answer").length, 0, "nothing sent yet");
  await page.locator("#questionnaire-submit").click();
  await page.waitForFunction(() => /Stored \(2 of 8\): Mental demand: 75; The task was clear\.: 6\./.test(document.getElementById("questionnaire-status").textContent), null, { timeout: 10_000 });
  // A resend (a lost reply, a second click on an old page) stores nothing more.
  const before = (await view(s)).seq;
  const replies = await page.evaluate(() => new Promise((resolve) => {
    const got = [];
    const on = (m) => { got.push(JSON.parse(m.data)); if (got.length === 2) { window.__ws.removeEventListener("message", on); resolve(got); } };
    window.__ws.addEventListener("message", on);
    const again = JSON.stringify({ type: "answer", questionnaire: "workload", item: "mental", value: 75 });
    window.__ws.send(again); window.__ws.send(again);
  }));
  assert.deepEqual(replies.map((r) => [r.ok, r.unchanged]), [[true, true], [true, true]]);
  assert.equal((await view(s)).seq, before, "a resend is not stored");
  // Without "revise", another value for a stored item is refused (a stale form never overwrites).
  const refused = await page.evaluate(() => new Promise((resolve) => {
    window.__ws.addEventListener("message", (m) => resolve(JSON.parse(m.data)), { once: true });
    window.__ws.send(JSON.stringify({ type: "answer", questionnaire: "workload", item: "mental", value: 50 }));
  }));
  assert.equal(refused.ok, false);
  assert.match(refused.error, /already answered \(75\); a change is sent as a revision/);
  // A reload shows what is stored, and the untouched sliders still unanswered.
  await page.reload();
  await page.waitForSelector("#questionnaire fieldset");
  assert.equal(await mental.locator("input").inputValue(), "75");
  assert.match(await mental.innerText(), /your answer: 75/);
  assert.equal(await page.locator('#questionnaire input[name="experience/clear"][value="6"]').isChecked(), true);
  assert.match(await page.locator('#questionnaire fieldset[data-item="physical"]').innerText(), /not answered yet/);
  // A change of answer: sent as a revision, logged, and the stored answer is the new one.
  await mental.locator("input").focus();
  await page.keyboard.press("ArrowRight");
  await page.locator("#questionnaire-submit").click();
  await page.locator("#questionnaire-submit").click();
  await page.waitForFunction(() => /Mental demand: 80/.test(document.getElementById("questionnaire-status").textContent), null, { timeout: 10_000 });
  const v = await view(s);
  assert.deepEqual(v.stored_answers, { "experience/clear": 6, "workload/mental": 80 });
  assert.deepEqual([v.metrics.answers, v.metrics.revisions], [2, 1]);
  assert.deepEqual(storedAnswers(s).map((e) => [e.event.item, e.event.value, e.event.revise === true, e.accepted]),
    [["mental", 75, false, true], ["clear", 6, false, true], ["mental", 50, false, false], ["mental", 80, true, true]],
    "one answer per item, the refused overwrite and the revision in the log");
  // No raw TLX for a form with four scales unanswered.
  const rows = (await api("GET", "/api/r/aggregate")).questionnaires.filter((r) => r.session === s.id);
  assert.deepEqual(rows.map((r) => [r.item, r.answers, r.value]), [["raw_tlx", 1, null]]);
  assert.deepEqual(s.errors, []);
  await page.close();
});

/** Drags the mouse from `a` to `b` (canvas coordinates) in `ms`, smoothly, in real time. */
async function drag(page, box, a, b, ms) {
  const n = Math.max(2, Math.round(ms / 16));
  for (let k = 1; k <= n; k++) {
    const u = k / n, e = u * u * (3 - 2 * u);
    await page.mouse.move(box.x + a[0] + e * (b[0] - a[0]), box.y + a[1] + e * (b[1] - a[1]));
    await sleep(ms / n);
  }
}

test("demonstration: drag the cursor to the File and the Bin three times, learn, move the Bin", async () => {
  const s = await open("mouse-task");
  const { page } = s;
  const canvas = page.locator("#canvas");
  // The drawing area's origin on the page (inside the canvas's border).
  const box = await canvas.evaluate((c) => {
    const r = c.getBoundingClientRect();
    return { x: r.left + c.clientLeft, y: r.top + c.clientTop };
  });
  for (let demo = 1; demo <= 3; demo++) {
    const w = (await view(s)).world;
    await page.mouse.move(box.x + w.start[0], box.y + w.start[1]);
    await page.mouse.down();
    await drag(page, box, w.start, w.file, 700);
    await sleep(100);
    await drag(page, box, w.file, w.bin, 700);
    await sleep(150);
    await page.mouse.up();
    const v = await settle(s, (v) => v.metrics.demos === demo, `demonstration ${demo}`);
    assert.equal(v.world.current_samples, 0);
  }
  await page.screenshot({ path: path.join(shots, "demonstration-before-learning.png") });
  // Slow, so that the Bin is moved while the reproduction runs.
  await setSpeed(page, 1);
  await page.locator("#learn").click();
  let v = await settle(s, (v) => v.metrics.phase === "reproducing", "the reproduction");
  assert.equal(v.metrics.learned, 1);
  const before = v.world.reproduction;
  assert.ok(before.length > 50, "a reproduction has a path");
  // What three drags must teach, wherever the session's random layouts put the start, the File
  // and the Bin: a path that passes the File and ends on the Bin (each within the reach radius:
  // the session's success) and stays by the canvas. The learned shape may swing past an edge as
  // the drags swung (by more than 25 px on about one layout in a hundred, more than 100 px on
  // about one in four thousand of the simulated ones). The thesis's model as learned, which the
  // studio used before, left the canvas by 50 px or more in 8 of 18 sessions recorded here, by
  // hundreds in some (two thin frame ellipses multiplied to where their lines cross; help-lfd
  // `LearnParams::isotropic_prior`), and missed the File or the Bin by more than 25 px in 11.
  const onCanvas = (path, what) => {
    const off = Math.max(...path.map(([x, y]) => Math.max(-x, x - v.world.width, -y, y - v.world.height, 0)));
    assert.ok(off <= 100, `${what} stays within 100 px of the canvas: it leaves it by ${off.toFixed(0)} px`);
  };
  const reached = (v, what) => {
    const p = v.curve[v.curve.length - 1];
    assert.ok(p.success && p.file_distance <= v.world.reach_radius && p.bin_distance <= v.world.reach_radius,
      `${what} passes the File and ends on the Bin: File missed by ${p.file_distance}, Bin by ${p.bin_distance}`);
  };
  onCanvas(before, "the reproduction");
  reached(v, "the reproduction");
  await page.waitForFunction(() => /^Reproduction: step ([2-9]\d|\d{3,}) of/.test(document.getElementById("phase").textContent));
  assert.equal(await page.locator("#message").textContent(), "", "the Learning... message is gone");
  // Drag the Bin elsewhere while the reproduction runs; the rest of the path adapts to it.
  const bin = v.world.bin;
  const dist = (p, q) => Math.hypot(p[0] - q[0], p[1] - q[1]);
  // Somewhere clear of the start, the File and the Bin (at least 100 px from each), the nearest
  // such place to the Bin: what the page must show is that the rest of the path goes to where the
  // Bin now is. (How far a model reproduces a jump across the whole canvas, from demonstrations
  // drawn in real time, is the mouse-perturbation experiment's question, not the page's.)
  const clear = (p) => Math.min(dist(p, v.world.start), dist(p, v.world.file), dist(p, bin));
  const places = [];
  for (let x = 80; x <= 560; x += 40) for (let y = 80; y <= 400; y += 40) places.push([x, y]);
  const roomy = places.filter((p) => clear(p) >= 100);
  const to = roomy.length
    ? roomy.reduce((a, b) => (dist(b, bin) < dist(a, bin) ? b : a))
    : places.reduce((a, b) => (clear(b) > clear(a) ? b : a));
  await page.mouse.move(box.x + bin[0], box.y + bin[1]);
  await page.mouse.down();
  await drag(page, box, bin, to, 300);
  await page.mouse.up();
  v = await settle(s, (v) => v.metrics.moves === 1, "the moved Bin");
  const move = v.world.moves[0];
  assert.equal(move.object, "bin");
  assert.ok(dist(move.position, to) < 2, `the Bin is where it was dropped: ${move.position} for ${to}`);
  assert.ok(move.step > 0 && move.step < before.length / 2, `moved at step ${move.step}`);
  const after = v.world.reproduction, end = after[after.length - 1];
  assert.deepEqual(after.slice(0, move.step), before.slice(0, move.step), "the path so far is kept");
  // The rest of the path follows the Bin: it stays by the canvas and ends on the Bin where it was
  // dropped, so its end moves along the Bin's displacement (at least 100 px) by most of it.
  onCanvas(after, "the path after the Bin moved");
  reached(v, "the path after the Bin moved");
  const endBefore = before[before.length - 1];
  const shift = [end[0] - endBefore[0], end[1] - endBefore[1]], moved = [to[0] - bin[0], to[1] - bin[1]];
  const along = (shift[0] * moved[0] + shift[1] * moved[1]) / (moved[0] * moved[0] + moved[1] * moved[1]);
  assert.ok(along > 0.5, `the reproduction's end moves with the Bin: by ${shift} for the Bin's ${moved}, ${along.toFixed(2)} of it (end ${endBefore} -> ${end})`);
  await setSpeed(page, 20);
  await page.waitForFunction(() => /^Reproduction: step (\d+) of \1\./.test(document.getElementById("phase").textContent), null, { timeout: 30_000 });
  // The page draws the Bin where it was dropped, not where it started.
  const binPixels = (c) => page.locator("#canvas").evaluate((el, [x, y]) => {
    const g = el.getContext("2d");
    return [[-18, -18], [18, -18], [-18, 18], [18, 18]].map(([dx, dy]) =>
      Array.from(g.getImageData(Math.round(x + dx), Math.round(y + dy), 1, 1).data.slice(0, 3)).join(",")).filter((p) => p === "109,76,65").length;
  }, c);
  assert.ok((await binPixels(to)) >= 3, "the Bin is drawn where it was dropped");
  assert.ok((await binPixels(bin)) <= 1, "no Bin is left where it was");
  await finish(s, "demonstration");
  const kinds = s.sent.map((e) => e.type).filter((t) => t !== "sample");
  assert.deepEqual(kinds, ["end_demo", "end_demo", "end_demo", "learn", "move_object"]);
  const samples = s.sent.filter((e) => e.type === "sample").length;
  assert.equal(s.view.metrics.samples, samples);
  // About 1.65 s a drag at 20 samples a second.
  assert.ok(samples >= 3 * 20, `${samples} samples`);
});

/** The drawing area's origin on the page (inside the canvas's border). */
const canvasBox = (page) => page.locator("#canvas").evaluate((c) => {
  const r = c.getBoundingClientRect();
  return { x: r.left + c.clientLeft, y: r.top + c.clientTop };
});

test("demonstration: a drag cut off by a reload is thrown away, said so, and never joined onto the next", async () => {
  const created = await api("POST", "/api/r/participants", { condition: "mouse-task" });
  extraSessions += 1;
  const page = await context.newPage();
  const errors = [];
  page.on("pageerror", (e) => errors.push(String(e)));
  await page.goto(base + created.path);
  await page.waitForFunction(() => document.querySelector("#counters dd") !== null);
  const token = created.token;
  const w = (await api("GET", `/api/s/${token}/view`, undefined, false)).world;
  let box = await canvasBox(page);
  // Half a drag: from the start towards the File, then the page reloads with the button down.
  await page.mouse.move(box.x + w.start[0], box.y + w.start[1]);
  await page.mouse.down();
  await drag(page, box, w.start, [(w.start[0] + w.file[0]) / 2, (w.start[1] + w.file[1]) / 2], 600);
  const half = (await sent({ page })).filter((e) => e.type === "sample").length;
  assert.ok(half >= 5, `${half} samples before the reload`);
  await page.reload();
  await page.mouse.up();
  await page.waitForFunction(() => /cut off .* thrown away/.test(document.getElementById("message").textContent), null, { timeout: 10_000 });
  let v = await api("GET", `/api/s/${token}/view`, undefined, false);
  assert.equal(v.world.current_samples, 0, "the half drag is gone");
  assert.equal(v.metrics.interrupted, 1);
  // A whole drag on the reloaded page: one demonstration of its own samples only.
  box = await canvasBox(page);
  await page.mouse.move(box.x + w.start[0], box.y + w.start[1]);
  await page.mouse.down();
  await drag(page, box, w.start, w.file, 500);
  await drag(page, box, w.file, w.bin, 500);
  await page.mouse.up();
  const deadline = Date.now() + 20_000;
  for (;;) {
    v = await api("GET", `/api/s/${token}/view`, undefined, false);
    if (v.metrics.demos === 1) break;
    assert.ok(Date.now() < deadline, "the demonstration after the reload: " + JSON.stringify(v.metrics));
    await sleep(50);
  }
  const whole = (await sent({ page })).filter((e) => e.type === "sample").length;
  assert.equal(v.metrics.samples, whole, "the demonstration holds the second drag's samples, not the first's too");
  assert.equal(await page.locator("#message").textContent(), "", "the notice clears once the person acts again");
  assert.equal(await page.locator('#counters dd[data-key="interrupted"]').textContent(), "1");
  // The log says so, between the two drags.
  const [, ...events] = helplab("sessions", "export", String(created.session)).trim().split("\n").map((l) => JSON.parse(l));
  const types = events.map((e) => e.event.type);
  const runs = types.filter((t, i) => i === 0 || t !== types[i - 1]);
  assert.deepEqual(runs, ["sample", "interrupted", "sample", "end_demo"]);
  assert.equal(types.indexOf("interrupted"), types.lastIndexOf("interrupted"));
  assert.ok(types.indexOf("interrupted") >= half, "every sample of the half drag precedes it");
  assert.deepEqual(errors, []);
  await page.close();
});

test("websocket errors use the HTTP API's words; an over-long message gets a JSON error and close 1009", async () => {
  const created = await api("POST", "/api/r/participants", { condition: "highway-directive" });
  extraSessions += 1;
  wsSession = created;
  const page = await context.newPage();
  await page.goto(base + created.path);
  await page.waitForFunction(() => document.querySelector("#counters dd") !== null);
  const bad = ['{"type":"fly"}', '{"type":"advance","steps":500}', '{"type":"reward","value":1}'];
  const over = JSON.stringify({ type: "advance", steps: 1, pad: "x".repeat(5000) });
  const got = await page.evaluate(([bad, over]) => new Promise((resolve) => {
    const ws = new WebSocket("ws://" + location.host + "/ws/" + location.pathname.split("/").pop());
    const replies = [];
    ws.onopen = () => { for (const b of bad) ws.send(b); };
    ws.onmessage = (m) => { replies.push(JSON.parse(m.data)); if (replies.length === bad.length) ws.send(over); };
    ws.onclose = (e) => resolve({ replies, code: e.code, reason: e.reason });
  }), [bad, over]);
  for (const [i, text] of bad.entries()) {
    const r = await fetch(base + `/api/s/${created.token}/event`, { method: "POST", body: text });
    const http = await r.json();
    assert.equal(got.replies[i].error, http.error, `${text}: the same words over both`);
    assert.ok(http.error, `${text}: ${JSON.stringify(http)}`);
  }
  assert.match(got.replies[0].error, /unknown variant `fly`/);
  assert.match(got.replies[1].error, /= 500 is out of range: 1 to 50/);
  assert.match(got.replies[2].error, /not allowed/);
  assert.equal(got.replies.length, bad.length + 1);
  assert.match(got.replies[bad.length].error, /too long: at most 4096/);
  assert.equal(got.code, 1009);
  assert.match(got.reason, /too long/);
  const r = await fetch(base + `/api/s/${created.token}/event`, { method: "POST", body: over });
  assert.equal(r.status, 413);
  assert.match((await r.json()).error, /too long/);
  // Over 64 KB (more than the websocket layer reads): the same JSON error and close 1009.
  const huge = await page.evaluate((size) => new Promise((resolve) => {
    const ws = new WebSocket("ws://" + location.host + "/ws/" + location.pathname.split("/").pop());
    const replies = [];
    ws.onopen = () => ws.send(JSON.stringify({ type: "advance", steps: 1, pad: "x".repeat(size) }));
    ws.onmessage = (m) => replies.push(JSON.parse(m.data));
    ws.onclose = (e) => resolve({ replies, code: e.code, reason: e.reason });
  }), 100_000);
  assert.equal(huge.replies.length, 1, JSON.stringify(huge));
  assert.match(huge.replies[0].error, /too long: at most 4096/);
  assert.equal(huge.code, 1009);
  await page.close();
});

test("the server: no page of another site opens a session's websocket; a symlink to the database is the same database", async () => {
  const created = await api("POST", "/api/r/participants", { condition: "highway-directive" });
  extraSessions += 1;
  // A page of another origin (a web server of its own on another port) tries the session's socket.
  const foreign = createServer((req, res) => { res.writeHead(200, { "content-type": "text/html" }); res.end("<!doctype html><title>elsewhere</title>"); });
  await new Promise((r) => foreign.listen(0, "127.0.0.1", r));
  const page = await context.newPage();
  await page.goto(`http://127.0.0.1:${foreign.address().port}/`);
  const attempt = (p, url) => p.evaluate((u) => new Promise((resolve) => {
    const ws = new WebSocket(u);
    // The view asked for with spaces in the JSON (valid JSON, so no error).
    ws.onopen = () => { ws.send('{ "type" : "view" }'); };
    ws.onmessage = (m) => { const v = JSON.parse(m.data); resolve(v.world ? "open" : "error: " + v.error); ws.close(); };
    ws.onclose = (e) => resolve("closed " + e.code);
  }), url);
  const url = base.replace("http://", "ws://") + "/ws/" + created.token;
  assert.equal(await attempt(page, url), "closed 1006", "refused before the upgrade");
  foreign.close();
  // The studio's own page opens it.
  await page.goto(base + created.path);
  await page.waitForFunction(() => document.querySelector("#counters dd") !== null);
  assert.equal(await attempt(page, url), "open");
  await page.close();
  // A second server on a symlink to the database refuses to start, as on the database's own path.
  const link = path.join(work, "link.db");
  symlinkSync(db, link);
  let refused = "";
  try {
    execFileSync(HELPLAB, ["serve", "--addr", "127.0.0.1:0", "--db", link, "--study", studyFile], { encoding: "utf8", stdio: "pipe", timeout: 20_000 });
  } catch (e) { refused = String(e.stderr); }
  assert.match(refused, new RegExp(`in use by another studio server \\(helplab serve, process ${server.pid}, holds the lock`));
});

test("practice: a practice phase is said, logged and not counted; the person starts the study", async () => {
  const created = await api("POST", "/api/r/participants", { condition: "highway-practice" });
  extraSessions += 1;
  const s = { token: created.token, condition: "highway-practice", errors: [] };
  s.page = await context.newPage();
  const { page } = s;
  await page.goto(base + created.path);
  await page.waitForSelector("#practice #start-study");
  await setSpeed(page, 30);
  await drive(s, 3);
  await page.keyboard.press("ArrowLeft");
  let v = await settle(s, (v) => v.metrics.actions === 1, "the practice action");
  assert.equal(v.metrics.practice, true);
  await page.locator("#start-study").click();
  v = await settle(s, (v) => v.metrics.practice === false, "the start of the study");
  assert.deepEqual([v.metrics.steps, v.metrics.actions], [0, 0], "the practice is not counted");
  await page.waitForFunction(() => document.getElementById("practice") === null);
  await drive(s, 2);
  await page.keyboard.press("ArrowRight");
  v = await settle(s, (v) => v.metrics.actions === 1, "the counted action");
  assert.ok(v.metrics.practice_events >= 5, `${v.metrics.practice_events} practice events`);
  assert.equal(await counter(s, "practice_events", String(v.metrics.practice_events - 1)), String(v.metrics.practice_events - 1), "start_study is not a practice input");
  const [, ...events] = helplab("sessions", "export", String(created.session)).trim().split("\n").map((l) => JSON.parse(l));
  const marks = events.map((e) => e.practice);
  assert.equal(marks.indexOf(false), events.findIndex((e) => e.event.type === "start_study") + 1, "every event marked practice or not");
  await page.close();
});

test("a mistyped link gets a page that says what happened", async () => {
  const page = await context.newPage();
  const r = await page.goto(base + "/s/" + "0".repeat(32));
  assert.equal(r.status(), 404);
  assert.match(await page.locator("h2").textContent(), /This link does not lead to a session/);
  assert.equal(await page.locator('meta[name="viewport"]').count(), 1);
  await page.close();
});

test("researcher page: performance against interactions by kind, one band per condition", async () => {
  const page = await context.newPage();
  const errors = [];
  page.on("pageerror", (e) => errors.push(String(e)));
  await page.goto(base + "/researcher#" + researcher);
  await page.waitForFunction(() => document.querySelectorAll("#charts h3").length > 0, null, { timeout: 20_000 });
  assert.equal(await page.locator("header #study").textContent(), "study studio", "the study's name in the header");
  const titles = await page.locator("#charts h3").allTextContents();
  // What the studies above gave: a trace, rewards, actions, clusters and demonstrations.
  for (const t of ["apprenticeship: performance against traces", "instruction: performance against rewards",
    "instruction: performance against actions", "instruction: performance against clusters",
    "demonstration: performance against demos"]) assert.ok(titles.includes(t), `${t} in ${JSON.stringify(titles)}`);
  const listed = await api("GET", "/api/r/sessions");
  assert.equal((await page.locator("#sessions tbody tr").count()), listed.sessions.length, "a row per session");
  // The questionnaires, summarised per condition (the raw TLX: the mean of the six scales).
  const tlx = page.locator("#answers tbody tr", { hasText: "raw_tlx" });
  assert.match(await tlx.textContent(), /highway-associative.*workload.*raw_tlx.*1.*54\.17/);
  // The charts are the server's aggregate, and each band is the condition's participants.
  const charts = (await api("GET", "/api/r/aggregate")).charts;
  const rewards = charts.find((c) => c.kind === "rewards");
  assert.deepEqual(rewards.conditions.map((b) => [b.condition, b.sessions]), [["highway-motivational", 1]]);
  // The band is drawn: the chart's canvas holds pixels of the first condition's colour.
  const drawn = await page.locator("#charts canvas").nth(titles.indexOf("instruction: performance against rewards")).evaluate((el) => {
    const d = el.getContext("2d").getImageData(0, 0, el.width, el.height).data;
    let n = 0;
    for (let i = 0; i < d.length; i += 4) if (d[i] === 0x15 && d[i + 1] === 0x65 && d[i + 2] === 0xc0) n++;
    return n;
  });
  assert.ok(drawn > 20, `median line pixels: ${drawn}`);
  const csv = await (await fetch(base + "/api/r/aggregate.csv", { headers: { Authorization: "Bearer " + researcher } })).text();
  assert.ok(csv.split("\n")[0] === "study,kind,condition,x,sessions,median,p25,p75");
  assert.ok(csv.includes("demonstration,demos,\"mouse-task\","), csv.slice(0, 300));
  // Replay: the motivational session's own page, stepped through its stored events, read-only.
  const mot = listed.sessions.find((r) => r.condition === "highway-motivational");
  const [popup] = await Promise.all([
    context.waitForEvent("page"),
    page.locator("#sessions tbody tr", { hasText: mot.participant }).locator("a.replay").click(),
  ]);
  await popup.waitForFunction(() => /^event 0 of \d+: the session as it started/.test(document.getElementById("replay-event")?.textContent || ""), null, { timeout: 10_000 });
  await popup.locator("#replay-next").click();
  await popup.waitForFunction(() => /^event 1 of /.test(document.getElementById("replay-event").textContent));
  await popup.locator("#replay-last").click();
  await popup.waitForFunction((n) => document.getElementById("replay-event").textContent.startsWith(`event ${n} of ${n}`), mot.events);
  const shown = await popup.locator('#counters dd[data-key="steps"]').textContent();
  assert.equal(Number(shown), mot.metrics.steps, "the replay ends where the live session stood");
  await popup.keyboard.press(" ");
  await popup.keyboard.press("-");
  await popup.keyboard.press("3");
  await sleep(300);
  const after = (await api("GET", "/api/r/sessions")).sessions.find((r) => r.id === mot.id);
  assert.equal(after.events, mot.events, "a replay takes no input");
  await popup.screenshot({ path: path.join(shots, "replay.png") });
  await popup.close();
  // Replaying the Taxi session: the page shows the state at the chosen event at once, with no
  // animation of the agent's episode lagging behind it.
  const taxiRow = listed.sessions.find((r) => r.condition === "taxi-mbp");
  const replayPage = await context.newPage();
  await replayPage.goto(base + "/researcher/replay/" + taxiRow.id + "#" + researcher);
  await replayPage.waitForFunction(() => /^event 0 of/.test(document.getElementById("replay-event")?.textContent || ""), null, { timeout: 10_000 });
  assert.match(await replayPage.locator("#phase").textContent(), /Did the agent do well/, "the review at once");
  await replayPage.locator("#replay-last").click();
  await replayPage.waitForFunction((n) => document.getElementById("replay-event").textContent.startsWith(`event ${n} of ${n}`), taxiRow.events);
  assert.match(await replayPage.locator("#phase").textContent(), /Did the agent do well/, "the state after the last event, not an animation");
  await replayPage.close();
  // Without the token, an existing session's replay and a missing one's look the same.
  const [a, b] = await Promise.all([fetch(base + "/researcher/replay/" + taxiRow.id), fetch(base + "/researcher/replay/99999")]);
  assert.equal(a.status, b.status);
  assert.equal(await a.text(), await b.text());

  // A lost link: "new link" on the row reissues it, and the old one stops working.
  const dir = listed.sessions.find((r) => r.id === wsSession.session);
  const dirRow = page.locator("#sessions tbody tr", { hasText: dir.participant });
  page.once("dialog", (d) => d.accept());
  await dirRow.locator("button.reissue").click();
  await page.waitForFunction((p) => [...document.querySelectorAll("#sessions tbody tr")].some((tr) => tr.textContent.includes(p) && tr.querySelector("td.link a")), dir.participant);
  const link = await page.locator("#sessions tbody tr", { hasText: dir.participant }).locator("td.link a").textContent();
  assert.equal((await fetch(link)).status, 200, "the new link works");
  assert.equal((await fetch(base + wsSession.path)).status, 404, "the old link no longer works");
  const rows = (await api("GET", "/api/r/sessions")).sessions;
  assert.equal(rows.find((r) => r.id === dir.id).events, dir.events, "the session is the same");

  // A returning participant: "Next trial" on the Taxi session's row makes their second session.
  const taxi = listed.sessions.find((r) => r.condition === "taxi-mbp");
  const row = page.locator("#sessions tbody tr", { hasText: taxi.participant });
  await row.locator("button.next-trial").click();
  await page.waitForFunction(() => /trial 2 \(taxi-mbp\)/.test(document.getElementById("link").textContent), null, { timeout: 10_000 });
  const again = (await api("GET", "/api/r/sessions")).sessions.filter((r) => r.participant === taxi.participant);
  assert.deepEqual(again.map((r) => [r.trial, r.condition]), [[1, "taxi-mbp"], [2, "taxi-mbp"]]);
  extraSessions += 1;
  await page.screenshot({ path: path.join(shots, "researcher.png") });
  assert.deepEqual(errors, []);
  await page.close();
});

test("the database holds every input given, and replaying each session rebuilds it", async () => {
  const studies = Object.values(sessions);
  assert.equal(studies.filter((s) => s.sent).length, 7, "every study's test passed");
  // The live metrics, as the researcher sees them, before the server stops.
  const listed = await api("GET", "/api/r/sessions");
  const live = Object.fromEntries(listed.sessions.map((r) => [r.id, r.metrics]));
  const liveCsv = await (await fetch(base + "/api/r/aggregate.csv", { headers: { Authorization: "Bearer " + researcher } })).text();
  for (const s of studies) await s.page.close();
  await stopServer();

  const rows = JSON.parse(helplab("sessions", "list", "--json")).sessions;
  assert.equal(rows.length, studies.length + extraSessions, "the pages' sessions and the researcher's extra trial");
  const summary = [];
  for (const s of studies) {
    const row = rows.find((r) => r.id === s.id);
    assert.ok(row, `session ${s.id} is listed`);
    assert.equal(row.condition, s.condition);
    assert.equal(row.n_events, s.sent.length, `${s.condition}: every event the page sent is stored`);

    const lines = helplab("sessions", "export", String(s.id)).trim().split("\n").map((l) => JSON.parse(l));
    const [header, ...events] = lines;
    assert.equal(header.session, s.id);
    assert.equal(header.condition, s.condition);
    assert.equal(header.trial, 1, "each page's session is its participant's first");
    assert.deepEqual(events.map((e) => e.seq), events.map((_, i) => i));
    assert.deepEqual(events.map((e) => e.event), s.sent, `${s.condition}: the stored events are the ones given, in order`);
    // Only the motivational session's second reward in one pause was refused,
    const refused = events.filter((e) => !e.accepted).map((e) => e.seq);
    // and the terminal start picked in the teacher-chooses-start session.
    const expected = s.condition === "highway-motivational" ? [s.sent.findIndex((e) => e.type === "reward") + 1]
      : s.condition === "taxi-choose" ? [s.sent.findIndex((e) => e.type === "start_trace")] : [];
    assert.deepEqual(refused, expected, `${s.condition}: the refused inputs`);

    const replayed = JSON.parse(helplab("sessions", "replay", String(s.id)));
    assert.deepEqual(replayed.metrics, live[s.id], `${s.condition}: the replay matches the live session`);
    assert.deepEqual(replayed.metrics, s.view.metrics);
    assert.equal(replayed.metrics.events, s.sent.length);

    const counts = {};
    for (const e of events) counts[e.event.type] = (counts[e.event.type] || 0) + 1;
    summary.push(`${s.condition}: ${Object.entries(counts).map(([k, n]) => `${n} ${k}`).join(", ")}`);
  }
  // The researcher's aggregate, rebuilt from the stored logs alone, is the one the live server showed.
  assert.equal(helplab("sessions", "aggregate"), liveCsv);
  // questionnaires.csv: the summary per condition, and each session's raw TLX.
  const out = path.join(work, "aggregate");
  helplab("sessions", "aggregate", "--out", out);
  const qcsv = readFileSync(path.join(out, "questionnaires.csv"), "utf8");
  assert.ok(qcsv.startsWith("condition,session,questionnaire,item,answers,value,median,p25,p75\n"), qcsv);
  const assoc = sessions["highway-associative"];
  assert.ok(qcsv.includes(`"highway-associative",${assoc.id},"workload","raw_tlx",6,54.16666666666`), qcsv);
  const kept = process.env.E2E_SHOTS || process.env.E2E_KEEP;
  console.log("# stored and replayed:\n#   " + summary.join("\n#   ") +
    (kept ? "\n# screenshots: " + shots : "\n# (E2E_SHOTS=DIR keeps the screenshots)"));
});
