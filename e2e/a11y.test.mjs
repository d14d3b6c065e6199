// Accessibility of the studio's pages, end to end in headless Chromium: axe-core on every page in
// its main states (no violation rated critical or serious), headings in order, a name for every
// control, keyboard focus that stays on a control after a button is pressed, text alternatives
// for the canvases and a keyboard way to demonstrate, the contrast of the colours the drawing code
// uses, and no sideways scrolling on a phone's width. A server of its own (its own database), so
// that the counts of studio.test.mjs are not touched.
//
// Run by e2e/run.sh beside studio.test.mjs; by hand:
//   HELPLAB=target/release/helplab node --test e2e/a11y.test.mjs

import { test, before, after } from "node:test";
import assert from "node:assert/strict";
import { mkdtempSync, rmSync, writeFileSync } from "node:fs";
import { tmpdir } from "node:os";
import path from "node:path";
import { fileURLToPath } from "node:url";
import { chromium } from "playwright-core";
import { reviewing, request, setSpeed, sleep, startServer as startHelplab } from "./harness.mjs";

const here = path.dirname(fileURLToPath(import.meta.url));
const HELPLAB = path.resolve(process.env.HELPLAB || path.join(here, "..", "target", "release", "helplab"));
const CHROMIUM = process.env.CHROMIUM || "/usr/bin/chromium";
const AXE = path.join(here, "node_modules", "axe-core", "axe.min.js");
const work = mkdtempSync(path.join(tmpdir(), "help-a11y-"));
const studyFile = path.join(work, "study.toml");
writeFileSync(studyFile, `name = "a11y"
[[conditions]]
name = "taxi-mbp"
study = "apprenticeship"
learner = "mbp-doormax"
[[conditions]]
name = "taxi-choose"
study = "apprenticeship"
learner = "mbp-doormax"
initiative = "teacher-chooses-start"
[[conditions]]
name = "highway-directive"
study = "instruction"
learner = "rmax"
instructor = "directive"
[[conditions]]
name = "mouse-task"
study = "demonstration"
[[questionnaires]]
name = "workload"
nasa_tlx = true
[[questionnaires]]
name = "experience"
items = [{ id = "clear", likert = "The task was clear.", points = 7 }, { id = "comments", text = "Anything else?" }]
`);
let server = null, base = "", researcher = "", context = null;

const startServer = () => startHelplab(HELPLAB, path.join(work, "a11y.db"), studyFile);

const api = (method, url, body, auth = true) => request(base, researcher, method, url, body, auth);

/** A new participant of `condition`, their page open (at `viewport` if given). */
async function open(condition, viewport) {
  const created = await api("POST", "/api/r/participants", { condition });
  const page = await context.newPage();
  if (viewport) await page.setViewportSize(viewport);
  const errors = [];
  page.on("pageerror", (e) => errors.push(String(e)));
  await page.goto(base + created.path);
  await page.waitForFunction(() => document.querySelector("#counters dd") !== null);
  return { ...created, page, errors };
}

const view = (s) => api("GET", `/api/s/${s.token}/view`, undefined, false);
const sent = (page) => page.evaluate(() => window.__sent.map((t) => JSON.parse(t)).filter((e) => e.type !== "view"));
/** Waits until the server has answered everything the page sent and `pred` holds of the view. */
async function settle(s, pred, what) {
  const deadline = Date.now() + 30_000;
  for (;;) {
    const v = await view(s);
    if (v.seq === (await sent(s.page)).length && pred(v)) return v;
    if (Date.now() > deadline) throw new Error(`timed out waiting for ${what}: ${JSON.stringify(v.metrics)}`);
    await sleep(50);
  }
}
const caption = (page, re) => page.waitForFunction((r) => new RegExp(r).test(document.getElementById("phase").textContent), re.source, { timeout: 30_000 });

/** axe-core's violations rated critical or serious on the page as it is now (of `rules` if
 * given, else of all its rules), one line each. */
async function axeViolations(page, rules) {
  if (!(await page.evaluate(() => typeof window.axe === "object"))) await page.addScriptTag({ path: AXE });
  const result = await page.evaluate((only) => window.axe.run(document, only ? { runOnly: only, resultTypes: ["violations"] } : { resultTypes: ["violations"] }), rules || null);
  return result.violations.filter((v) => v.impact === "critical" || v.impact === "serious")
    .map((v) => `${v.id} (${v.impact}): ${v.nodes.map((n) => n.target.join(" ")).join(", ")}`);
}

/** What is wrong with the page's headings: not exactly one h1, or a level skipped going down. */
const headingProblems = (page) => page.evaluate(() => {
  const levels = [...document.querySelectorAll("h1, h2, h3, h4, h5, h6")]
    .filter((h) => h.getClientRects().length > 0 || h.closest("#overlay"))
    .map((h) => Number(h.tagName[1]));
  const problems = [];
  const h1 = levels.filter((l) => l === 1).length;
  if (h1 !== 1) problems.push(`${h1} h1 elements`);
  if (levels[0] !== 1) problems.push(`the first heading is h${levels[0]}`);
  levels.forEach((l, i) => { if (i > 0 && l > levels[i - 1] + 1) problems.push(`h${l} after h${levels[i - 1]}`); });
  return problems;
});

/** The element that has the keyboard focus: its tag, id, classes, and whether it could take it. */
const focused = (page) => page.evaluate(() => {
  const e = document.activeElement;
  if (!e || e === document.body || e === document.documentElement) return { tag: "body" };
  return { tag: e.tagName.toLowerCase(), id: e.id, className: e.className, disabled: !!e.disabled, shown: e.getClientRects().length > 0, tabbable: e.tabIndex >= 0 };
});
const assertOnControl = (f, what) => {
  assert.notEqual(f.tag, "body", `${what}: the focus fell to the page's body`);
  assert.ok(f.tabbable && f.shown && !f.disabled, `${what}: the focus is on a control one can use: ${JSON.stringify(f)}`);
};

before(async () => {
  ({ child: server, addr: base, token: researcher } = await startServer());
  // bypassCSP: axe-core is added as a script of the test's own, which the studio's
  // Content-Security-Policy (its own scripts only) would refuse.
  context = await chromium.launchPersistentContext(path.join(work, "profile"), {
    bypassCSP: true,
    executablePath: CHROMIUM, headless: true, viewport: { width: 1400, height: 900 },
    args: ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
      "--disable-background-networking", "--disable-component-update", "--disable-sync"],
  });
  await context.addInitScript(() => {
    window.__sent = [];
    const send = WebSocket.prototype.send;
    WebSocket.prototype.send = function (data) { window.__sent.push(String(data)); window.__ws = this; return send.call(this, data); };
  });
});

after(async () => {
  if (context) await context.close().catch(() => {});
  if (server && server.exitCode === null) {
    const exited = new Promise((r) => server.once("exit", r));
    server.kill("SIGINT");
    await Promise.race([exited, sleep(10_000)]);
  }
  if (!process.env.E2E_KEEP) rmSync(work, { recursive: true, force: true });
});

// ---- The pages in their main states, for axe, the headings and the phone's width. ----

/** Each studio page in a main state, opened at `viewport`: [name, async () => page]. */
function pageStates(viewport) {
  const plain = (url) => async () => { const p = await context.newPage(); await p.setViewportSize(viewport); await p.goto(base + url); return p; };
  return [
    ["the index page", plain("/")],
    ["the message page (a mistyped link)", plain("/s/" + "0".repeat(32))],
    ["the apprenticeship page, reviewing the agent's episode", async () => {
      const s = await open("taxi-mbp", viewport); await setSpeed(s.page, 30); await reviewing(s.page); return s.page;
    }],
    ["the apprenticeship page, the agent asking where the person may pick the start", async () => {
      const s = await open("taxi-choose", viewport); await setSpeed(s.page, 30);
      await caption(s.page, /The agent asks about a start/); return s.page;
    }],
    ["the apprenticeship page, giving a trace", async () => {
      const s = await open("taxi-mbp", viewport); await setSpeed(s.page, 30); await reviewing(s.page);
      await s.page.keyboard.press("t"); await caption(s.page, /^Your trace/); return s.page;
    }],
    ["the demonstration page, demonstrating", async () => (await open("mouse-task", viewport)).page],
    ["the instruction page, paused", async () => (await open("highway-directive", viewport)).page],
    ["the questionnaire after the end of a session", async () => {
      const s = await open("highway-directive", viewport);
      s.page.once("dialog", (d) => d.accept());
      await s.page.locator("#end").click();
      await s.page.waitForSelector("#questionnaire fieldset");
      return s.page;
    }],
    ["the researcher's replay of a session", async () => {
      const s = await open("highway-directive", viewport);
      await s.page.close();
      const p = await context.newPage(); await p.setViewportSize(viewport);
      await p.goto(base + "/researcher/replay/" + s.session + "#" + researcher);
      await p.waitForFunction(() => /^event 0 of/.test(document.getElementById("replay-event")?.textContent || ""), null, { timeout: 10_000 });
      return p;
    }],
    ["the researcher page, with sessions and charts", async () => {
      // A session with an interaction, so that the page has a chart.
      const s = await open("highway-directive", viewport);
      await s.page.keyboard.press("ArrowLeft");
      await settle(s, (v) => v.metrics.actions === 1, "an action");
      await s.page.close();
      const p = await context.newPage(); await p.setViewportSize(viewport);
      await p.goto(base + "/researcher#" + researcher);
      await p.waitForFunction(() => document.querySelectorAll("#charts canvas").length > 0 && document.querySelectorAll("#sessions tbody tr").length > 0, null, { timeout: 20_000 });
      return p;
    }],
  ];
}

for (const [name, openPage] of pageStates({ width: 1400, height: 900 })) {
  test(`axe: ${name} has no violation rated critical or serious, one h1 and its headings in order`, async () => {
    const page = await openPage();
    const violations = await axeViolations(page);
    const headings = await headingProblems(page);
    await page.close();
    assert.deepEqual(violations, [], `${name}: axe-core's critical and serious violations`);
    assert.deepEqual(headings, [], `${name}: the headings`);
  });
}

test("a phone's width (390 x 844): no page scrolls sideways, axe finds nothing critical or serious, and each participant page says its study needs a computer", async () => {
  const wide = [], unsaid = [], flagged = [];
  for (const [name, openPage] of pageStates({ width: 390, height: 844 })) {
    const page = await openPage();
    const width = await page.evaluate(() => document.documentElement.scrollWidth);
    if (width > 390) wide.push(`${name}: ${width} px`);
    for (const v of await axeViolations(page)) flagged.push(`${name}: ${v}`);
    // A participant page says that its study needs a keyboard or a mouse, and so a computer.
    if (/apprenticeship|demonstration|instruction/.test(name) && !(await page.locator(".needs-computer").isVisible())) unsaid.push(name);
    await page.close();
  }
  assert.deepEqual(wide, [], "pages wider than the 390 px viewport (scrollWidth)");
  assert.deepEqual(unsaid, [], "participant pages that do not say their study needs a larger screen and a keyboard");
  assert.deepEqual(flagged, [], "axe-core's critical and serious violations at a phone's width");
  // On a computer's screen the note is not shown.
  const s = await open("taxi-mbp");
  assert.equal(await s.page.locator(".needs-computer").isVisible(), false);
  await s.page.close();
});

// ---- Labels. ----

test("every control has a name: the passenger and destination lists, the NASA-TLX sliders, the comment box, the replay slider", async () => {
  const choose = await open("taxi-choose");
  await setSpeed(choose.page, 30);
  await caption(choose.page, /The agent asks about a start/);
  assert.equal(await choose.page.getByRole("combobox", { name: "passenger at", exact: true }).getAttribute("id"), "pick-pass");
  assert.equal(await choose.page.getByRole("combobox", { name: "destination", exact: true }).getAttribute("id"), "pick-dest");
  await choose.page.close();

  const s = await open("highway-directive");
  s.page.once("dialog", (d) => d.accept());
  await s.page.locator("#end").click();
  await s.page.waitForSelector("#questionnaire fieldset");
  for (const prompt of ["Mental demand", "Physical demand", "Temporal demand", "Performance", "Effort", "Frustration"]) {
    const slider = s.page.getByRole("slider", { name: new RegExp("^" + prompt) });
    assert.equal(await slider.count(), 1, `one slider named ${prompt}`);
    assert.equal(await slider.evaluate((el) => el.closest("fieldset").dataset.kind), "scale");
  }
  assert.equal(await s.page.getByRole("textbox", { name: "Anything else?" }).evaluate((el) => el.tagName), "TEXTAREA");
  // Nothing on the form or anywhere on the page without a name (axe's rules for names).
  const unnamed = await axeViolations(s.page, ["label", "select-name", "aria-input-field-name", "button-name", "input-button-name"]);
  assert.deepEqual(unnamed, [], "controls without a name on the questionnaire");
  await s.page.close();

  const replay = await context.newPage();
  await replay.goto(base + "/researcher/replay/" + s.session + "#" + researcher);
  await replay.waitForFunction(() => /^event 0 of/.test(document.getElementById("replay-event")?.textContent || ""), null, { timeout: 10_000 });
  assert.equal(await replay.getByRole("slider", { name: /event shown/ }).getAttribute("id"), "replay-at");
  await replay.close();
});

// ---- Focus. ----

test("a button pressed with the keyboard keeps the focus, or hands it to the next control, never to the page's body; one key, one action", async () => {
  // Apprenticeship: Enter on "Give a trace" starts a trace; the button is then disabled, and the
  // focus goes on to "Hand over the trace". Enter there hands it over, once.
  const a = await open("taxi-mbp");
  await setSpeed(a.page, 30);
  await reviewing(a.page);
  await a.page.locator("#trace").focus();
  await a.page.keyboard.press("Enter");
  await settle(a, (v) => v.metrics.phase === "tracing", "the trace");
  await caption(a.page, /^Your trace/);
  let f = await focused(a.page);
  assert.equal(f.id, "finish", `after Enter on "Give a trace" the focus is on the next control: ${JSON.stringify(f)}`);
  await a.page.keyboard.press("ArrowUp");
  await settle(a, (v) => v.world.trace && v.world.trace.steps.length === 1, "the move");
  await a.page.keyboard.press("Enter");
  await settle(a, (v) => v.metrics.traces === 1 && v.metrics.phase !== "tracing", "the trace handed over");
  assert.deepEqual((await sent(a.page)).map((e) => e.type), ["start_trace", "move", "finish_trace"], "one key, one action");
  await sleep(300);
  assertOnControl(await focused(a.page), "after Enter on \"Hand over the trace\"");
  // Space on "Let it go on": the agent plays its next episode (the buttons are disabled meanwhile).
  await reviewing(a.page);
  await a.page.locator("#decline").focus();
  await a.page.keyboard.press(" ");
  await settle(a, (v) => v.metrics.declined === 1, "the decline");
  await sleep(300);
  assertOnControl(await focused(a.page), "after space on \"Let it go on\"");
  assert.deepEqual((await sent(a.page)).map((e) => e.type), ["start_trace", "move", "finish_trace", "decline"], "one key, one action");
  await a.page.close();

  // Instruction: space on "Pause / go on" runs the highway (once: not also the page's space key),
  // and the focus stays on the button.
  const i = await open("highway-directive");
  await i.page.locator("#pause").focus();
  await i.page.keyboard.press(" ");
  await caption(i.page, /^Driving/);
  await sleep(300);
  assert.match(await i.page.locator("#phase").textContent(), /^Driving/, "one press, one toggle");
  assert.equal((await focused(i.page)).id, "pause");
  await i.page.keyboard.press("Enter");
  await caption(i.page, /^PAUSED/);
  assert.equal((await focused(i.page)).id, "pause");
  await i.page.close();

  // Demonstration: Enter on "Discard this demonstration".
  const d = await open("mouse-task");
  await d.page.locator("#discard").focus();
  await d.page.keyboard.press("Enter");
  await settle(d, () => true, "the discard");
  assert.deepEqual((await sent(d.page)).map((e) => e.type), ["discard_demo"]);
  assert.equal((await focused(d.page)).id, "discard");
  await d.page.close();

  // The replay's bar: Enter on "next event".
  const r = await context.newPage();
  await r.goto(base + "/researcher/replay/" + d.session + "#" + researcher);
  await r.waitForFunction(() => /^event 0 of/.test(document.getElementById("replay-event")?.textContent || ""), null, { timeout: 10_000 });
  await r.locator("#replay-next").focus();
  await r.keyboard.press("Enter");
  await r.waitForFunction(() => /^event 1 of/.test(document.getElementById("replay-event").textContent));
  assert.equal((await focused(r)).id, "replay-next");
  await r.close();

  // The researcher page: "Next trial" re-renders the table; the focus is on the same row's button.
  const p = await context.newPage();
  await p.goto(base + "/researcher#" + researcher);
  await p.waitForFunction(() => document.querySelectorAll("#sessions tbody tr button.next-trial").length > 0, null, { timeout: 20_000 });
  const rows = await p.locator("#sessions tbody tr").count();
  const row = p.locator("#sessions tbody tr").first();
  const participant = await row.locator("td").nth(1).textContent();
  await row.locator("button.next-trial").focus();
  await p.keyboard.press("Enter");
  await p.waitForFunction((n) => document.querySelectorAll("#sessions tbody tr").length === n + 1 && /trial 2/.test(document.getElementById("link").textContent), rows, { timeout: 10_000 });
  await sleep(300);
  f = await focused(p);
  assert.match(f.className, /next-trial/, `the focus after the table was redrawn: ${JSON.stringify(f)}`);
  assert.equal(await p.evaluate(() => document.activeElement.closest("tr").querySelectorAll("td")[1].textContent), participant, "the same participant's row");
  await p.close();
});

// ---- Text alternatives, and the keyboard's demonstration. ----

/** What the road shows, said in words, from the view's cells (0 off-road, 1 lane, 2 car, 3 your car, 4 crash). */
function roadWords(road) {
  const bottom = road.length - 1;
  const at = road[bottom].findIndex((c) => c === 3 || c === 4);
  return { column: at, crash: road[bottom][at] === 4, cars: road.flatMap((row, r) => row.map((c, col) => [c, r, col])).filter(([c]) => c === 2).map(([, r, col]) => ({ lane: col, ahead: bottom - r })) };
}

test("the canvases have a text alternative kept up to date: the road, the grid, the learning curve, the mouse task", async () => {
  const i = await open("highway-directive");
  await setSpeed(i.page, 30);
  for (let k = 0; k < 2; k++) {
    const v = await view(i);
    const road = i.page.locator("#road");
    assert.equal(await road.getAttribute("role"), "img");
    const label = await road.getAttribute("aria-label");
    const w = roadWords(v.world.road);
    const where = w.column === 0 ? /off the road on the left/ : w.column === 4 ? /off the road on the right/ : new RegExp(`in lane ${w.column}`);
    assert.match(label, where, `the road's label says where your car is: ${label}`);
    for (const c of w.cars) {
      const said = c.ahead === 0 ? `a car in lane ${c.lane} level with yours` : `a car ahead in lane ${c.lane} at ${c.ahead} ${c.ahead === 1 ? "row" : "rows"}`;
      assert.ok(label.includes(said), `the road's label says "${said}": ${label}`);
    }
    if (w.crash) assert.match(label, /crash/i);
    if (w.cars.length === 0) assert.match(label, /no car/);
    // On: a few steps, paused again; the label follows.
    await i.page.keyboard.press(" ");
    await i.page.waitForFunction((n) => Number(document.querySelector('#counters dd[data-key="steps"]').textContent) >= n, v.metrics.steps + 3, { timeout: 30_000 });
    await i.page.keyboard.press(" ");
    await caption(i.page, /^PAUSED/);
    await settle(i, () => true, "the paused highway");
  }
  const curve = i.page.locator("#curve");
  assert.equal(await curve.getAttribute("role"), "img");
  assert.match(await curve.getAttribute("aria-label"), /^Learning curve: /);
  await i.page.close();

  const a = await open("taxi-mbp");
  await setSpeed(a.page, 30);
  await reviewing(a.page);
  assert.equal(await a.page.locator("#grid").getAttribute("role"), "img");
  assert.match(await a.page.locator("#grid").getAttribute("aria-label"), /^taxi at row \d, column \d; passenger/);
  assert.match(await a.page.locator("#curve").getAttribute("aria-label"), /^Learning curve: \d+ points?/);
  await a.page.close();

  const d = await open("mouse-task");
  const w = (await view(d)).world;
  const canvas = d.page.locator("#canvas");
  assert.equal(await canvas.getAttribute("role"), "img");
  const label = await canvas.getAttribute("aria-label");
  assert.match(label, new RegExp(`cursor .*at ${Math.round(w.start[0])}, ${Math.round(w.start[1])}`), label);
  assert.match(label, new RegExp(`File .*at ${Math.round(w.file[0])}, ${Math.round(w.file[1])}`), label);
  assert.match(label, new RegExp(`Bin .*at ${Math.round(w.bin[0])}, ${Math.round(w.bin[1])}`), label);
  await d.page.close();
});

/** Moves a point from `from` to within 10 px of `to` with the arrow keys (10 px a press, 40 with
 * Shift), a press every 40 ms; returns where it ends. */
async function arrowsTo(page, from, to, w) {
  let at = from.slice();
  for (let guard = 0; guard < 200; guard++) {
    const dx = to[0] - at[0], dy = to[1] - at[1];
    if (Math.abs(dx) < 10 && Math.abs(dy) < 10) break;
    const horizontal = Math.abs(dx) >= Math.abs(dy);
    const far = Math.abs(horizontal ? dx : dy) >= 40;
    const key = horizontal ? (dx > 0 ? "ArrowRight" : "ArrowLeft") : (dy > 0 ? "ArrowDown" : "ArrowUp");
    await page.keyboard.press((far ? "Shift+" : "") + key);
    const step = far ? 40 : 10;
    if (horizontal) at[0] += Math.sign(dx) * step; else at[1] += Math.sign(dy) * step;
    at = [Math.max(0, Math.min(w.width, at[0])), Math.max(0, Math.min(w.height, at[1]))];
    await sleep(40);
  }
  return at;
}

/** One demonstration with the keyboard on the focused task: space, to the File, to the Bin, space. */
async function keyboardDemo(page, w) {
  await page.keyboard.press(" ");
  const at = await arrowsTo(page, w.start, w.file, w);
  await sleep(100);
  await arrowsTo(page, at, w.bin, w);
  await sleep(100);
  await page.keyboard.press(" ");
}

test("the demonstration by keyboard: focus the task, space starts, the arrows move the cursor, space ends; the same messages as a drag", async () => {
  const d = await open("mouse-task");
  const { page } = d;
  assert.match((await page.locator("main .help").allTextContents()).join(" "), /arrow keys[^]*space|space[^]*arrow keys/i, "the help says how");
  const w = (await view(d)).world;
  const canvas = page.locator("#canvas");
  assert.equal(await canvas.evaluate((el) => el.tabIndex), 0, "the task takes the focus with Tab");
  await canvas.focus();
  await keyboardDemo(page, w);
  const v = await settle(d, (v) => v.metrics.demos === 1, "the keyboard's demonstration");
  const types = (await sent(page)).map((e) => e.type);
  assert.deepEqual([...new Set(types)], ["sample", "end_demo"], "samples then end_demo, as a drag sends");
  assert.equal(types.filter((t) => t === "end_demo").length, 1);
  const samples = (await sent(page)).filter((e) => e.type === "sample");
  assert.equal(v.metrics.samples, samples.length);
  assert.ok(samples.length >= 10, `${samples.length} samples`);
  const dist = (p, q) => Math.hypot(p[0] - q[0], p[1] - q[1]);
  assert.ok(dist([samples[0].x, samples[0].y], w.start) < 1, "it starts at the start");
  assert.ok(samples.some((s) => dist([s.x, s.y], w.file) < 15), "it passes the File");
  assert.ok(dist([samples.at(-1).x, samples.at(-1).y], w.bin) < 15, "it ends at the Bin");
  assert.equal((await focused(page)).id, "canvas", "the focus stays on the task");
  assert.deepEqual(d.errors, []);
  await page.close();
});

// ---- Contrast. ----

/** WCAG 2's contrast ratio of two colours given as #rrggbb. */
function contrast(a, b) {
  const luminance = (hex) => {
    const m = hex.match(/^#([0-9a-f]{2})([0-9a-f]{2})([0-9a-f]{2})$/i);
    assert.ok(m, `a colour as #rrggbb: ${hex}`);
    const [r, g, bl] = m.slice(1).map((h) => {
      const c = parseInt(h, 16) / 255;
      return c <= 0.04045 ? c / 12.92 : ((c + 0.055) / 1.055) ** 2.4;
    });
    return 0.2126 * r + 0.7152 * g + 0.0722 * bl;
  };
  const [hi, lo] = [luminance(a), luminance(b)].sort((x, y) => y - x);
  return (hi + 0.05) / (lo + 0.05);
}

test("contrast: the colours the pages draw with reach 3:1 for graphics and 4.5:1 for text against what they are drawn on", async () => {
  assert.equal(contrast("#000000", "#ffffff").toFixed(2), "21.00", "the formula");
  assert.equal(contrast("#777777", "#ffffff").toFixed(2), "4.48");
  const a = await open("taxi-mbp");
  await setSpeed(a.page, 30);
  await reviewing(a.page);
  const C = await a.page.evaluate(() => HELP.COLOURS);
  assert.ok(C && C.taxi && C.highway && C.mouse && C.curve && C.chart, "the pages export their colours (HELP.COLOURS)");
  const GRAPHIC = 3, TEXT = 4.5;
  const t = C.taxi, h = C.highway, m = C.mouse, c = C.curve, ch = C.chart;
  const pairs = [
    ["taxi: the empty taxi on a plain cell", t.taxi, t.cell, GRAPHIC], ["taxi: the empty taxi on a stand", t.taxi, t.stand, GRAPHIC],
    ["taxi: the taxi with the passenger on a plain cell", t.taxiFull, t.cell, GRAPHIC], ["taxi: the taxi with the passenger on a stand", t.taxiFull, t.stand, GRAPHIC],
    ["taxi: the walls", t.wall, t.cell, GRAPHIC], ["taxi: the grid's lines", t.grid, t.cell, GRAPHIC],
    ["taxi: the passenger's P on a stand", t.passenger, t.stand, TEXT], ["taxi: the P on the taxi", t.onTaxi, t.taxi, TEXT],
    ["taxi: the P in the taxi", t.onTaxi, t.taxiFull, TEXT], ["taxi: the destination's D on a stand", t.destination, t.stand, TEXT],
    ["taxi: a stand's letter", t.standText, t.stand, TEXT],
    ["highway: your car on a lane", h.agent, h.lane, GRAPHIC], ["highway: your car off the road", h.agent, h.offRoad, GRAPHIC],
    ["highway: an oncoming car on a lane", h.car, h.lane, GRAPHIC], ["highway: a crash on a lane", h.crash, h.lane, GRAPHIC],
    ["highway: the lanes against the off-road", h.lane, h.offRoad, GRAPHIC], ["highway: the cluster's label", h.text, h.textBackground, TEXT],
    ["mouse task: the File", m.file, m.background, GRAPHIC], ["mouse task: the Bin", m.bin, m.background, GRAPHIC],
    ["mouse task: the cursor", m.cursor, m.background, GRAPHIC], ["mouse task: the demonstration's trail", m.trail, m.background, GRAPHIC],
    ["mouse task: the reproduction", m.reproduction, m.background, GRAPHIC],
    ["mouse task: the File's word", m.fileText, m.file, TEXT], ["mouse task: the Bin's word", m.binText, m.bin, TEXT],
    ["curve: the line", c.line, c.background, GRAPHIC], ["curve: the axes", c.axis, c.background, GRAPHIC], ["curve: its text", c.text, c.background, TEXT],
    ["charts: the axes", ch.axis, ch.background, GRAPHIC], ["charts: the ticks' text", ch.tickText, ch.background, TEXT], ["charts: the axis's label", ch.text, ch.background, TEXT],
    ...ch.conditions.map((colour, k) => [`charts: condition ${k + 1}'s line and its name`, colour, ch.background, TEXT]),
  ];
  const below = pairs.filter(([, fg, bg, min]) => !(contrast(fg, bg) >= min)).map(([what, fg, bg, min]) => `${what}: ${fg} on ${bg} is ${contrast(fg, bg).toFixed(2)}:1, under ${min}:1`);
  assert.deepEqual(below, [], "colours under the WCAG thresholds");
  // The drawing uses these colours: the taxi's cell centre and the grid's background.
  const v = await view(a);
  const px = (page, id, x, y) => page.locator("#" + id).evaluate((el, [x, y]) => "#" + Array.from(el.getContext("2d").getImageData(x, y, 1, 1).data.slice(0, 3)).map((n) => n.toString(16).padStart(2, "0")).join(""), [x, y]);
  const s = v.world.state, dest = s % 4, pass = Math.floor(s / 4) % 5, cell = Math.floor(s / 20), row = Math.floor(cell / 5), col = cell % 5;
  assert.equal(await px(a.page, "grid", col * 80 + 25, row * 80 + 25), pass === 4 ? t.taxiFull : t.taxi, "the taxi is drawn in the taxi's colour");
  assert.ok(dest >= 0);
  await a.page.close();
  const i = await open("highway-directive");
  const road = (await view(i)).world.road, bottom = road.length - 1, agent = road[bottom].findIndex((x) => x === 3);
  const H = 400 / road.length;
  assert.equal(await px(i.page, "road", agent * 60 + 30, Math.round(bottom * H + H / 2)), h.agent, "your car is drawn in the car's colour");
  const lane = road[0].findIndex((x, k) => x === 1 && k > 0);
  assert.equal(await px(i.page, "road", lane * 60 + 30, Math.round(H / 2)), h.lane, "a lane is drawn in the lane's colour");
  await i.page.close();
});

test("the reproduction by keyboard: three keyboard demonstrations, Learn with Enter, then B, the arrows and space move the Bin (one move_object, as a drag sends)", async () => {
  const d = await open("mouse-task");
  const { page } = d;
  for (let demo = 1; demo <= 3; demo++) {
    const w = (await view(d)).world;
    await page.locator("#canvas").focus();
    await keyboardDemo(page, w);
    await settle(d, (v) => v.metrics.demos === demo, `keyboard demonstration ${demo}`);
  }
  await setSpeed(page, 1);
  await page.locator("#learn").focus();
  await page.keyboard.press("Enter");
  let v = await settle(d, (v) => v.metrics.phase === "reproducing", "the reproduction");
  const bin = v.world.bin, to = [bin[0] < 320 ? bin[0] + 120 : bin[0] - 120, bin[1]];
  await page.locator("#canvas").focus();
  await page.keyboard.press("b");
  assert.match(await page.locator("#canvas").getAttribute("aria-label"), /You are moving the Bin/);
  const end = await arrowsTo(page, bin, to, v.world);
  await page.keyboard.press(" ");
  v = await settle(d, (v) => v.metrics.moves === 1, "the moved Bin");
  const moves = (await sent(page)).filter((e) => e.type === "move_object");
  assert.equal(moves.length, 1);
  assert.equal(moves[0].object, "bin");
  const dist = (p, q) => Math.hypot(p[0] - q[0], p[1] - q[1]);
  assert.ok(dist([moves[0].x, moves[0].y], end) < 1e-6, `put down where the arrows took it: ${moves[0].x}, ${moves[0].y} for ${end}`);
  assert.ok(dist(v.world.moves[0].position, end) < 1e-6, "and stored there");
  assert.deepEqual((await sent(page)).map((e) => e.type).filter((t) => t !== "sample"), ["end_demo", "end_demo", "end_demo", "learn", "move_object"]);
  assert.deepEqual(d.errors, []);
  await page.close();
});
