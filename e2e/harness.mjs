// What both end-to-end test files share: starting `helplab serve` on a free loopback port, the
// researcher API, and the page helpers they drive the same way.

import assert from "node:assert/strict";
import { spawn } from "node:child_process";
import { createInterface } from "node:readline";

export const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

/** Starts `helplab serve` (the binary `helplab`) on a free loopback port with `database` and
 * `study`, and reads its address and researcher token: `{ child, addr, token }`. */
export function startServer(helplab, database, study, extra = []) {
  const child = spawn(helplab, ["serve", "--addr", "127.0.0.1:0", "--db", database, "--study", study, ...extra], { stdio: ["ignore", "pipe", "pipe"] });
  let stderr = "";
  child.stderr.on("data", (d) => { stderr += d; });
  return new Promise((resolve, reject) => {
    const timer = setTimeout(() => reject(new Error("helplab serve printed no token in 30 s: " + stderr)), 30_000);
    child.on("exit", (code) => reject(new Error(`helplab serve exited (${code}): ${stderr}`)));
    let addr = "";
    createInterface({ input: child.stdout }).on("line", (line) => {
      const a = line.match(/^helplab studio listening on (http:\/\/[^/]+)\//);
      if (a) addr = a[1];
      const t = line.match(/^researcher token: ([0-9a-f]{32})$/);
      if (t && addr) { clearTimeout(timer); resolve({ child, addr, token: t[1] }); }
    });
  });
}

/** A JSON request to the server at `base`, with the researcher's `token` when `auth`; asserts
 * HTTP 200 and returns the answer. */
export async function request(base, token, method, url, body, auth = true) {
  const r = await fetch(base + url, {
    method, body: body === undefined ? undefined : JSON.stringify(body),
    headers: auth ? { Authorization: "Bearer " + token } : {},
  });
  const json = await r.json();
  assert.equal(r.status, 200, `${method} ${url}: ${JSON.stringify(json)}`);
  return json;
}

/** Sets the page's animation speed slider, as a person dragging it would. */
export const setSpeed = (page, value) => page.locator("#speed").evaluate((el, v) => {
  el.value = String(v);
  el.dispatchEvent(new Event("input", { bubbles: true }));
}, value);

/** Waits until the apprenticeship page shows the review of an episode. */
export const reviewing = (page) => page.waitForFunction(() => /^Step \d+ of \d+/.test(document.getElementById("phase").textContent), null, { timeout: 30_000 });
