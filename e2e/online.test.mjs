// An online study end to end, in headless Chromium: a within-subject study reached through its
// study link with Prolific's parameters (consent, practice, part 1, questionnaire, part 2,
// questionnaire, completion code), a second arrival under the same identifier refused or
// resumed, a withdrawal that deletes the participant's data, the researcher page's study link and
// its pause, the tidy export read back, and a failed attention check ending the participation.
//
// Environment: HELPLAB (the binary), CHROMIUM (default /usr/bin/chromium).

import { test, before, after } from "node:test";
import assert from "node:assert/strict";
import { execFileSync } from "node:child_process";
import { mkdtempSync, readFileSync, rmSync, writeFileSync } from "node:fs";
import { tmpdir } from "node:os";
import path from "node:path";
import { chromium } from "playwright-core";
import { request, startServer } from "./harness.mjs";

const HELPLAB = process.env.HELPLAB;
const CHROMIUM = process.env.CHROMIUM || "/usr/bin/chromium";
const work = mkdtempSync(path.join(tmpdir(), "helplab-online-"));
const db = path.join(work, "online.db");
const studyFile = path.join(work, "online.toml");
let server, base, researcher, context, join;

writeFileSync(studyFile, `name = "online"
consent = "I agree that my inputs are recorded under a pseudonym."
[[conditions]]
name = "first"
study = "demonstration"
practice = true
[[conditions]]
name = "second"
study = "demonstration"
practice = true
[[questionnaires]]
name = "check"
items = [
  { id = "attention", likert = "To show that you read this, choose 2.", points = 5, required = 2 },
  { id = "comments", text = "Anything else?" },
]
[completion]
code = "E2E-DONE"
redirect = "https://app.prolific.com/submissions/complete?cc={code}"
withdrawn_code = "E2E-LEFT"
[design]
within = true
counterbalance = "latin-square"
`);

const helplab = (...args) => execFileSync(HELPLAB, [...args, "--db", db], { encoding: "utf8" });

before(async () => {
  ({ child: server, addr: base, token: researcher } = await startServer(HELPLAB, db, studyFile));
  join = (await request(base, researcher, "GET", "/api/r/sessions")).join_path;
  context = await chromium.launchPersistentContext(path.join(work, "profile"), {
    executablePath: CHROMIUM, headless: true, viewport: { width: 1400, height: 900 },
    args: ["--headless", "--no-sandbox", "--disable-gpu", "--no-first-run", "--disable-background-networking",
      "--disable-component-update", "--disable-sync"],
  });
});

after(async () => {
  await context?.close();
  server?.kill();
  rmSync(work, { recursive: true, force: true });
});

/** Agrees to the consent form if the page shows it (once per participant), then waits for the practice. */
async function consent(page) {
  await page.waitForSelector("#overlay, #start-study", { state: "visible" });
  if (await page.locator("#overlay").isVisible()) await page.locator("#consent-accept").click();
  await page.waitForSelector("#start-study", { state: "visible" });
}

/** Does one part on `page`: consent if asked, the practice, the end, the questionnaire (the
 * attention item answered `attention`, 2 being the answer it asks for). */
async function part(page, comment, attention = "2") {
  await consent(page);
  await page.locator("#start-study").click();
  await page.waitForFunction(() => document.getElementById("start-study") === null);
  page.once("dialog", (d) => d.accept());
  await page.locator("#end").click();
  await page.waitForSelector("#questionnaire fieldset");
  await page.locator(`#questionnaire input[name="check/attention"][value="${attention}"]`).check();
  await page.locator('#questionnaire fieldset[data-item="comments"] textarea').fill(comment);
  await page.locator("#questionnaire-submit").click();
  await page.waitForFunction(() => /Thank you for your answers/.test(document.getElementById("questionnaire").textContent));
}

const prolific = (pid) => `${base}${join}?PROLIFIC_PID=${pid}&STUDY_ID=study-e2e&SESSION_ID=session-${pid}`;

test("a within-subject study through the study link: consent, practice, two parts, questionnaires, the completion code", async () => {
  const page = await context.newPage();
  const errors = [];
  page.on("pageerror", (e) => errors.push(String(e)));
  await page.goto(prolific("pid-one"));
  assert.match(page.url(), /\/s\/[0-9a-f]{32}$/, "the study link leads to a session page");
  await part(page, "part one");
  await page.waitForSelector("#next-part");
  assert.equal(await page.locator("#participation h2").textContent(), "Part 1 of 2 is done");
  const first = page.url();
  await page.locator("#next-part").click();
  await page.waitForURL((u) => /\/s\/[0-9a-f]{32}$/.test(u.pathname) && u.href !== first);
  await part(page, "part two");
  await page.waitForSelector("#completion-code");
  assert.equal(await page.locator("#completion-code").textContent(), "E2E-DONE");
  assert.equal(await page.locator("#completion-link").getAttribute("href"), "https://app.prolific.com/submissions/complete?cc=E2E-DONE");
  assert.deepEqual(errors, []);
  const listed = JSON.parse(helplab("sessions", "list", "--json")).sessions;
  const mine = listed.filter((s) => s.identifiers?.PROLIFIC_PID === "pid-one");
  assert.deepEqual(mine.map((s) => [s.condition, s.position, s.status]), [["first", 1, "completed"], ["second", 2, "completed"]]);
  assert.deepEqual(mine[0].identifiers, { PROLIFIC_PID: "pid-one", STUDY_ID: "study-e2e", SESSION_ID: "session-pid-one" });
  // The same identifier again: refused, the study is done.
  const again = await context.newPage();
  await again.goto(prolific("pid-one"));
  assert.equal(await again.locator("#title").textContent(), "You have already taken part");
});

test("an unfinished participant arriving again resumes; a withdrawal deletes their data", async () => {
  const page = await context.newPage();
  await page.goto(prolific("pid-two"));
  await page.waitForSelector("#phase");
  assert.equal((await request(base, researcher, "GET", "/api/r/sessions")).sessions.filter((s) => s.identifiers?.PROLIFIC_PID === "pid-two")[0].condition,
    "second", "the second participant starts with the Latin square's second order");
  const again = await context.newPage();
  await again.goto(prolific("pid-two"));
  assert.equal(await again.locator("#title").textContent(), "You have already started this study");
  await again.locator("#continue").click();
  await consent(again);
  await again.waitForSelector("#withdraw");
  again.once("dialog", (d) => d.accept());
  await again.locator("#withdraw").click();
  await again.waitForSelector("#withdrawn");
  assert.match(await again.locator("main").innerText(), /Your data have been deleted[\s\S]*E2E-LEFT/);
  const listed = JSON.parse(helplab("sessions", "list", "--json"));
  assert.equal(listed.sessions.filter((s) => s.identifiers?.PROLIFIC_PID === "pid-two").length, 0);
  assert.deepEqual(listed.deletions.map((d) => [d.reason, d.sessions]), [["withdrawn", 1]]);
  const bytes = readFileSync(db);
  assert.equal(bytes.includes("pid-two"), false, "the identifier is not left in the database file");
});

test("the researcher page shows the study link, pauses it, shows order and part, and deletes a participant after a confirmation", async () => {
  const page = await context.newPage();
  await page.goto(base + "/researcher#" + researcher);
  await page.waitForFunction(() => document.getElementById("join-link").textContent.includes("/join/"));
  assert.equal(await page.locator("#join-link").textContent(), base + join);
  await page.locator("#state-paused").click();
  await page.waitForFunction(() => document.getElementById("study-state").textContent === "paused");
  const r = await fetch(prolific("pid-three"));
  assert.equal(r.status, 503);
  await page.locator("#state-open").click();
  await page.waitForFunction(() => document.getElementById("study-state").textContent === "open");
  assert.match(await page.locator("#sessions").innerText(), /first > second \(1\)/, "order and part are shown");
  // A participant deleted from the page, after its confirmation: their rows go, a record stays.
  assert.equal((await fetch(prolific("pid-four"), { redirect: "manual" })).status, 303);
  await page.locator("#refresh").click();
  const row = page.locator("#sessions tbody tr", { hasText: "PROLIFIC_PID=pid-four" });
  await row.waitFor();
  let asked = "";
  page.once("dialog", (d) => { asked = d.message(); d.accept(); });
  await row.locator("button.delete").click();
  await page.waitForFunction(() => /^Deleted P-/.test(document.getElementById("message").textContent));
  assert.match(asked, /cannot be undone/);
  await page.waitForFunction(() => !document.getElementById("sessions").innerText.includes("pid-four"));
  const listed = JSON.parse(helplab("sessions", "list", "--json"));
  assert.equal(listed.sessions.some((s) => s.identifiers?.PROLIFIC_PID === "pid-four"), false);
  assert.deepEqual(listed.deletions.map((d) => d.reason), ["withdrawn", "researcher"]);
});

test("the tidy export has a row per participant and condition", () => {
  const out = path.join(work, "export");
  helplab("sessions", "export-study", "--out", out);
  const lines = readFileSync(path.join(out, "participants.csv"), "utf8").trim().split("\n");
  const header = lines[0].split(",");
  const rows = lines.slice(1).map((l) => l.split(","));
  const col = (name) => header.indexOf(name);
  assert.deepEqual(rows.map((r) => [r[col("PROLIFIC_PID")], r[col("condition")], r[col("position")], r[col("check_attention")]]),
    [["pid-one", "first", "1", "2"], ["pid-one", "second", "2", "2"]]);
  const codebook = readFileSync(path.join(out, "codebook.csv"), "utf8");
  for (const h of header) assert.ok(codebook.includes("participants.csv," + h + ","), h);
});

test("under a path prefix (serve --base-path /help) the study link, the page's API calls and its websocket all work", async () => {
  const prefixedDb = path.join(work, "prefixed.db");
  const started = await startServer(HELPLAB, prefixedDb, studyFile, ["--base-path", "/help"]);
  try {
    const prefixed = started.addr + "/help";
    const joinPath = (await request(prefixed, started.token, "GET", "/api/r/sessions")).join_path;
    assert.match(joinPath, /^\/help\/join\//);
    const page = await context.newPage();
    const errors = [];
    page.on("pageerror", (e) => errors.push(String(e)));
    await page.goto(`${started.addr}${joinPath}?PROLIFIC_PID=pid-prefix&STUDY_ID=s&SESSION_ID=t`);
    assert.match(new URL(page.url()).pathname, /^\/help\/s\/[0-9a-f]{32}$/);
    // Consent (an API call), the practice and the end (websocket messages), the questionnaire.
    await part(page, "under a prefix");
    await page.waitForSelector("#next-part");
    assert.deepEqual(errors, []);
    const listed = JSON.parse(execFileSync(HELPLAB, ["sessions", "list", "--json", "--db", prefixedDb], { encoding: "utf8" })).sessions;
    assert.deepEqual(listed.filter((s) => s.identifiers?.PROLIFIC_PID === "pid-prefix").map((s) => s.position), [1]);
    // The questionnaire's answers reached the server through the prefixed API.
    const events = execFileSync(HELPLAB, ["sessions", "export", String(listed[0].id), "--db", prefixedDb], { encoding: "utf8" });
    assert.match(events, /under a prefix/);
    // Nothing of the studio at the root.
    assert.equal((await fetch(started.addr + "/static/common.js")).status, 404);
  } finally {
    started.child.kill();
  }
});

test("a failed attention check ends the participation with its own completion code, and is recorded", async () => {
  // The same study, with a code for a failed check and the participation ending at one.
  const strictFile = path.join(work, "strict.toml");
  writeFileSync(strictFile, readFileSync(studyFile, "utf8").replace('withdrawn_code = "E2E-LEFT"',
    'withdrawn_code = "E2E-LEFT"\nfailed_check_code = "E2E-FAILED"\nend_on_failed_check = true'));
  const strictDb = path.join(work, "strict.db");
  const started = await startServer(HELPLAB, strictDb, strictFile);
  try {
    const joinPath = (await request(started.addr, started.token, "GET", "/api/r/sessions")).join_path;
    const page = await context.newPage();
    const errors = [];
    page.on("pageerror", (e) => errors.push(String(e)));
    await page.goto(`${started.addr}${joinPath}?PROLIFIC_PID=pid-careless&STUDY_ID=s&SESSION_ID=t`);
    await part(page, "not reading", "4");
    await page.waitForSelector("#completion-code");
    assert.equal(await page.locator("#completion-code").textContent(), "E2E-FAILED");
    assert.equal(await page.locator("#completion-link").getAttribute("href"),
      "https://app.prolific.com/submissions/complete?cc=E2E-FAILED");
    assert.equal(await page.locator("#next-part").count(), 0, "no second part after a failed check");
    assert.deepEqual(errors, []);
    const listed = JSON.parse(execFileSync(HELPLAB, ["sessions", "list", "--json", "--db", strictDb], { encoding: "utf8" })).sessions;
    assert.deepEqual(listed.map((s) => [s.identifiers?.PROLIFIC_PID, s.condition, s.status]),
      [["pid-careless", listed[0].condition, "failed-check"]]);
    // The wrong answer is kept as given, for the researcher to see.
    const out = path.join(work, "strict-export");
    execFileSync(HELPLAB, ["sessions", "export-study", "--out", out, "--db", strictDb]);
    const [header, row] = readFileSync(path.join(out, "participants.csv"), "utf8").trim().split("\n").map((l) => l.split(","));
    assert.equal(row[header.indexOf("check_attention")], "4");
  } finally {
    started.child.kill();
  }
});
