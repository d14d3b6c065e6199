// HELP studio: what every participant page shares (the websocket, consent, counters, the curve).
// Served at /researcher/replay/ID#TOKEN, the same page replays a stored session for the
// researcher instead: views come from the server's replay of the log, and no input is taken.
"use strict";
const HELP = (() => {
  const token = location.pathname.split("/").pop();
  const replayPath = location.pathname.match(/\/researcher\/replay\/(\d+)\/[a-z]+$/);
  const replay = replayPath ? { id: Number(replayPath[1]), researcher: location.hash.slice(1), at: 0, n: 0, timer: null } : null;
  let ws = null;
  let handler = () => {};
  let waiting = 0;
  const $ = (id) => document.getElementById(id);

  // The colours the pages draw with, one place for every canvas (the end-to-end test reads them
  // here and checks WCAG's contrast: 3:1 for a graphic, 4.5:1 for text, against what each is
  // drawn on).
  const COLOURS = Object.freeze({
    taxi: Object.freeze({ cell: "#fafafa", stand: "#e8eaf6", standText: "#555555", grid: "#8a8a8a", wall: "#222222",
      taxi: "#a15c00", taxiFull: "#2e7d32", passenger: "#1b5e20", onTaxi: "#ffffff", destination: "#b71c1c" }),
    // The road's cells by code: 0 off-road, 1 lane, 2 an oncoming car, 3 your car, 4 a crash.
    highway: Object.freeze({ offRoad: "#8d6e63", lane: "#212121", car: "#64b5f6", agent: "#ffd54f", crash: "#ff6e6e",
      gap: "#fafafa", text: "#ffffff", textBackground: "#000000" }),
    mouse: Object.freeze({ background: "#fafafa", file: "#1565c0", fileText: "#ffffff", bin: "#6d4c41", binText: "#ffffff",
      cursor: "#616161", trail: "#888888", reproduction: "#2e7d32" }),
    curve: Object.freeze({ background: "#fafafa", axis: "#888888", text: "#333333", line: "#1565c0" }),
    chart: Object.freeze({ background: "#fafafa", grid: "#e3e3e3", axis: "#888888", tickText: "#555555", text: "#333333",
      conditions: Object.freeze(["#1565c0", "#c62828", "#2e7d32", "#8a6d00", "#6a1b9a", "#00796b", "#5d4037"]) }),
  });

  function render(v) {
    if (v.ok === false && v.error) message(v.error, true);
    if (v.notice) message(v.notice, true);
    if (v.world) { counters(v.metrics); drawCurve($("curve"), v.curve, v.study); handler(v); practice(v.metrics); questionnaires(v); ended(v); participation(v); }
  }

  // An online study: the withdraw button (always), the next part once a part has ended, and the
  // completion code (with the platform's address) once the participant is done.
  function participation(v) {
    if (replay) return;
    if (!$("withdraw")) {
      const w = document.createElement("button");
      w.id = "withdraw"; w.textContent = "Withdraw from the study";
      w.onclick = withdraw;
      document.querySelector("header").append(w);
    }
    const p = v.participation;
    if (!p || (!p.next && !p.completion)) return;
    let box = $("participation");
    if (!box) {
      box = document.createElement("section"); box.id = "participation"; box.style.flexBasis = "100%";
      box.setAttribute("role", "status");
      document.querySelector("main").append(box);
    }
    const key = JSON.stringify(p);
    if (box.dataset.key === key) return;
    box.dataset.key = key; box.innerHTML = "";
    const h = document.createElement("h2");
    if (p.completion) {
      h.textContent = "You have finished the study";
      box.append(h, completionText(p.completion));
    } else {
      h.textContent = "Part " + p.position + " of " + p.of + " is done";
      const next = document.createElement("button");
      next.id = "next-part"; next.textContent = "Go on to part " + (p.position + 1) + " of " + p.of;
      next.onclick = async () => {
        next.disabled = true;
        const r = await fetch("api/s/" + token + "/next", { method: "POST" }).then((x) => x.json());
        if (r.ok) location.assign(r.path); else { next.disabled = false; message(r.error, true); }
      };
      const note = document.createElement("p"); note.textContent = "Answer the questions above first, then go on.";
      box.append(h, note, next);
    }
  }

  // The completion code as a paragraph, with the platform's address if the study gives one.
  function completionText(c) {
    const para = document.createElement("p"); para.id = "completion";
    if (c.code) para.append("Your completion code: ", Object.assign(document.createElement("strong"), { id: "completion-code", textContent: c.code }), ". ");
    if (c.redirect) para.append(Object.assign(document.createElement("a"), { id: "completion-link", href: c.redirect, textContent: "Return to the study platform with this code" }));
    if (!c.code && !c.redirect) para.textContent = "Thank you: there is nothing more to do.";
    return para;
  }

  async function withdraw() {
    if (!confirm("Withdraw from the study? Everything you have done and answered is deleted, and you cannot come back to it.")) return;
    const r = await fetch("api/s/" + token + "/withdraw", { method: "POST" }).then((x) => x.json());
    if (!r.ok) { message(r.error, true); return; }
    if (ws) ws.close();
    const main = document.querySelector("main"); main.innerHTML = "";
    const s = document.createElement("section"), h = document.createElement("h2");
    h.id = "withdrawn"; h.textContent = "You have withdrawn from the study";
    const p = document.createElement("p"); p.textContent = "Your data have been deleted.";
    s.append(h, p, completionText(r.completion)); main.append(s);
    $("withdraw").remove();
  }

  // A practice phase: said, and ended by the person when ready (it is logged, not counted).
  function practice(m) {
    let bar = $("practice");
    if (!m.practice) { if (bar) bar.remove(); return; }
    if (bar) return;
    bar = document.createElement("section");
    bar.id = "practice"; bar.style.flexBasis = "100%";
    bar.innerHTML = '<strong>Practice</strong>: try the controls; nothing here counts. ';
    const start = document.createElement("button");
    start.id = "start-study"; start.textContent = "I am ready: start the study";
    start.onclick = () => { if (send({ type: "start_study" })) start.disabled = true; };
    if (replay) start.disabled = true;
    bar.append(start);
    document.querySelector("main").prepend(bar);
  }

  // Replay: the bar, and the view after the first `at` events.
  async function load(at) {
    const r = await fetch("api/r/sessions/" + replay.id + "/view?at=" + at, { headers: { Authorization: "Bearer " + replay.researcher } });
    const v = await r.json();
    if (!r.ok) { message(v.error || "replay refused", true); return; }
    replay.at = v.replay.at; replay.n = v.replay.n_events;
    $("replay-at").max = String(replay.n); $("replay-at").value = String(replay.at);
    const last = v.replay.last;
    $("replay-event").textContent = "event " + replay.at + " of " + replay.n +
      (last ? ": " + JSON.stringify(last.event) + (last.accepted ? "" : " (refused: " + last.error + ")") : ": the session as it started");
    render(v);
  }

  function replayBar() {
    const bar = document.createElement("section");
    bar.id = "replay-bar"; bar.style.flexBasis = "100%";
    bar.innerHTML = '<strong id="replay-title"></strong> <button id="replay-first" aria-label="first event">|&#9664;</button> <button id="replay-back" aria-label="previous event">&#9664;</button> ' +
      '<button id="replay-play">play</button> <button id="replay-next" aria-label="next event">&#9654;</button> <button id="replay-last" aria-label="last event">&#9654;|</button> ' +
      '<input id="replay-at" type="range" min="0" max="0" value="0" style="width: 20em" aria-label="the event shown"> <span id="replay-event"></span>';
    // The note for participants on a phone is not the researcher's.
    document.querySelectorAll(".needs-computer").forEach((n) => n.remove());
    // The participant's own controls stay visible but do nothing here.
    document.querySelectorAll("main button").forEach((b) => { b.disabled = true; });
    document.querySelector("main").prepend(bar);
    $("replay-title").textContent = "Replay of session " + replay.id + " (read-only): the state after the event shown";
    const go = (at) => load(Math.max(0, Math.min(replay.n, at)));
    $("replay-first").onclick = () => go(0);
    $("replay-back").onclick = () => go(replay.at - 1);
    $("replay-next").onclick = () => go(replay.at + 1);
    $("replay-last").onclick = () => go(replay.n);
    $("replay-at").oninput = (e) => go(Number(e.target.value));
    $("replay-play").onclick = () => {
      if (replay.timer) { clearInterval(replay.timer); replay.timer = null; $("replay-play").textContent = "play"; return; }
      $("replay-play").textContent = "pause";
      replay.timer = setInterval(() => { if (replay.at >= replay.n) $("replay-play").click(); else go(replay.at + 1); }, 1000 / speed());
    };
  }

  function message(text, isError) {
    const el = $("message");
    if (!el) return;
    el.textContent = text || "";
    el.className = "message" + (isError ? " error" : "");
  }

  function connect(onView) {
    handler = onView;
    if (replay) { replayBar(); load(0); return; }
    // Relative to the page's <base>, so the studio works under a path prefix (serve --base-path).
    const address = new URL("ws/" + token, document.baseURI);
    address.protocol = address.protocol === "https:" ? "wss:" : "ws:";
    const url = address.href;
    ws = new WebSocket(url);
    ws.onopen = () => { waiting++; ws.send('{"type":"view"}'); };
    ws.onmessage = (m) => {
      waiting = Math.max(0, waiting - 1);
      let v;
      try { v = JSON.parse(m.data); } catch (e) { return; }
      // Nothing of the study starts behind the consent form: the page draws (and animates)
      // only once the person has agreed.
      if (v.consent_required) { showConsent(v.consent_text); return; }
      render(v);
    };
    ws.onclose = () => message("Disconnected: reload the page to resume where you stopped.", true);
  }

  function send(event) {
    if (replay) { message("Replay: inputs are not taken here."); return false; }
    if (!ws || ws.readyState !== 1) {
      // Nothing is sent: say so again (a key pressed must not silently do nothing).
      if (ws && ws.readyState > 1) message("Disconnected: reload the page to resume where you stopped.", true);
      return false;
    }
    // The person acts again: an error about an earlier input no longer applies.
    const el = $("message");
    if (el && event.type !== "advance" && el.classList.contains("error")) message("");
    waiting++;
    ws.send(JSON.stringify(event));
    return true;
  }

  function busy() { return waiting > 0; }

  // The keyboard's focus. A button clicked with the mouse gives the focus back at once, so that a
  // later Enter or space goes to the page's own key handling only, never also to the button
  // clicked last (one key, one action). A control used with the keyboard keeps the focus, and
  // the pages leave Enter and space on a focused button to the button (`buttonKey`). When the
  // control with the focus is disabled, hidden or redrawn, the focus goes to its replacement (the
  // same id, or the same data-focus-key), else to the next usable control of its group (its
  // parent element; never one marked data-focus-skip, such as "End the session"), else to the
  // page's home (the questionnaire once it is shown, or the element marked data-focus-home, the
  // task's canvas): never to the page's body.
  let lastControl = null;
  const usable = (el) => el instanceof HTMLElement && el.isConnected && !el.disabled && el.getClientRects().length > 0 && el.closest("[inert]") === null;
  const CONTROLS = "button, input, select, textarea, a[href], [tabindex]";
  document.addEventListener("click", (e) => {
    const b = e.target instanceof Element ? e.target.closest("button") : null;
    // A click of the keyboard (Enter or space on the button) has no mouse button count.
    if (b && e.detail > 0) { b.blur(); lastControl = null; }
  });
  document.addEventListener("focusin", (e) => { if (e.target instanceof HTMLElement && e.target !== document.body) lastControl = e.target; });
  // The person moved the focus away themselves (a click elsewhere): nothing to give back. Told
  // apart once the page's own code has run (the focus may leave a control that is being removed).
  document.addEventListener("focusout", (e) => {
    const el = e.target;
    if (el !== lastControl) return;
    setTimeout(() => { if (lastControl === el && usable(el) && document.activeElement !== el && document.hasFocus()) lastControl = null; }, 0);
  });
  function nextInGroup(el) {
    const group = el.closest("[data-focus-group]") || el.parentElement;
    if (!group) return null;
    const all = [...group.querySelectorAll(CONTROLS)].filter((c) => c === el || (usable(c) && !c.hasAttribute("data-focus-skip") && c.tabIndex >= 0));
    const at = all.indexOf(el);
    return all.slice(at + 1).concat(all.slice(0, Math.max(0, at)).reverse()).find((c) => c !== el) || null;
  }
  function refocus() {
    const el = lastControl, active = document.activeElement;
    // Still usable: if the focus is elsewhere, the person moved it there.
    if (!el || usable(el)) return;
    if (active && active !== document.body && active !== el) { lastControl = null; return; }
    let next = null;
    if (!el.isConnected) {
      const key = el.dataset.focusKey;
      next = (el.id && document.getElementById(el.id)) || (key && document.querySelector('[data-focus-key="' + CSS.escape(key) + '"]')) || null;
      if (!usable(next)) next = null;
    } else next = nextInGroup(el);
    if (!next) next = [...document.querySelectorAll("#questionnaire input, #questionnaire textarea, [data-focus-home]")].find(usable) || null;
    lastControl = null;
    if (next) next.focus({ preventScroll: true });
  }
  new MutationObserver(refocus).observe(document.documentElement, { subtree: true, childList: true, attributes: true, attributeFilter: ["disabled", "style", "class", "hidden"] });
  // Enter or space on a focused button (or link) is the button's: the page's keys leave it be.
  const buttonKey = (e) => (e.key === "Enter" || e.key === " ") && e.target instanceof Element && e.target.closest("button, a[href]") !== null;

  function showConsent(text) {
    const o = $("overlay");
    if (!o) return;
    $("consent-text").textContent = text || "";
    o.style.display = "flex";
    $("consent-accept").focus();
    $("consent-accept").onclick = async () => {
      const r = await fetch("api/s/" + token + "/consent", { method: "POST" });
      if (r.ok) { o.style.display = "none"; waiting++; ws.send('{"type":"view"}'); }
    };
  }

  const LABELS = {
    phase: "phase", episodes: "episodes", agent_steps: "agent steps", steps: "steps", traces: "traces",
    valid_traces: "valid traces", interrupted: "demonstrations cut off", collisions: "collisions", interactions: "interactions used",
    interactions_left: "interactions left", demos: "demonstrations", reproductions: "reproductions",
    moves: "objects moved", successes: "successful reproductions", rewards: "rewards", actions: "actions",
    clusters: "clusters", fraction_optimal: "policy optimal in", practice_events: "practice inputs (not counted)",
  };

  // What a counter means, where its name alone does not say.
  const HINTS = {
    valid_traces: "A trace is valid when it does better than the agent would have from the same start " +
      "(its discounted return beats the value of the agent's policy by more than epsilon): only valid traces count as teaching.",
    interrupted: "Demonstrations cut off by a reload or a lost connection: thrown away, never joined onto the next one.",
  };

  function counters(m) {
    const el = $("counters");
    if (!el || !m) return;
    el.innerHTML = "";
    for (const key of Object.keys(LABELS)) {
      if (!(key in m)) continue;
      let v = m[key];
      if (key === "practice_events") {
        // Only where there is a practice: its inputs so far, or (after it) those before
        // start_study, which is not one of them.
        if (!m.practice && !m.practice_events) continue;
        v = m.practice ? m.events : Math.max(0, m.practice_events - 1);
      }
      if (v === null) v = "no limit";
      if (key === "fraction_optimal") v = Math.round(100 * v) + "% of starts";
      const dt = document.createElement("dt"); dt.textContent = LABELS[key];
      if (HINTS[key]) { dt.title = HINTS[key]; dt.textContent += " (?)"; }
      const dd = document.createElement("dd"); dd.textContent = v; dd.dataset.key = key;
      el.append(dt, dd);
    }
  }

  // After the end, the study's questionnaires (if it has any): Likert items as radio buttons,
  // scales (NASA-TLX) as sliders, free text; each answer goes to the session's log as an event.
  // One answer per item: the form shows what is stored (also after a reload), sends only what
  // the person gave and the server does not hold yet, and a change of a stored answer as an
  // explicit revision. A slider nobody moved is unanswered (never a 50 nobody chose): the form
  // names the unanswered items and sends without them only when asked twice.
  const Q = { stored: {}, confirm: false, sent: false, items: [] };
  const short = (item) => {
    const p = item.prompt.split(":")[0];
    return p.length > 48 ? p.slice(0, 45) + "..." : p;
  };
  const shown = (value) => (typeof value === "string" ? "\u201c" + (value.length > 40 ? value.slice(0, 37) + "..." : value) + "\u201d" : String(value));

  // The value a field holds now, or null if the person gave none.
  function fieldValue(field) {
    const kind = field.dataset.kind;
    if (kind === "likert") { const c = field.querySelector("input:checked"); return c ? Number(c.value) : null; }
    if (kind === "scale") { const i = field.querySelector("input"); return i.dataset.touched ? Number(i.value) : null; }
    const t = field.querySelector("textarea").value.trim();
    return t ? t : null;
  }

  function scaleShown(input) {
    input.closest("fieldset").querySelector("output").textContent = input.dataset.touched ? "your answer: " + input.value : "not answered yet (move the slider)";
  }

  // Shows a stored answer in its field.
  function setField(field, value) {
    const kind = field.dataset.kind;
    if (kind === "likert") { for (const r of field.querySelectorAll("input")) r.checked = Number(r.value) === value; }
    else if (kind === "scale") { const i = field.querySelector("input"); i.value = String(value); i.dataset.touched = "1"; scaleShown(i); }
    else field.querySelector("textarea").value = value;
  }

  function buildForm(list) {
    const box = document.createElement("section");
    box.id = "questionnaire"; box.style.flexBasis = "100%";
    const form = document.createElement("form");
    for (const q of list) {
      const h = document.createElement("h2"); h.textContent = "Questionnaire: " + q.name; form.append(h);
      for (const item of q.items) {
        const key = q.name + "/" + item.id;
        Q.items.push({ key, item });
        const field = document.createElement("fieldset");
        field.dataset.questionnaire = q.name; field.dataset.item = item.id; field.dataset.kind = item.kind; field.dataset.key = key;
        const legend = document.createElement("legend"); legend.textContent = item.prompt; field.append(legend);
        const edited = () => { field.dataset.edited = "1"; field.classList.remove("unanswered"); };
        if (item.kind === "likert") {
          for (let k = 1; k <= item.points; k++) {
            const label = document.createElement("label"), input = document.createElement("input");
            input.type = "radio"; input.name = key; input.value = String(k);
            input.onchange = edited;
            label.append(input, " " + k + " "); field.append(label);
          }
          field.append(" (1: disagree, " + item.points + ": agree)");
        } else if (item.kind === "scale") {
          const input = document.createElement("input");
          input.type = "range"; input.min = item.min; input.max = item.max; input.step = item.step; input.value = String((item.min + item.max) / 2);
          input.setAttribute("aria-label", item.prompt + " (" + item.min + ": " + item.low + ", " + item.max + ": " + item.high + ")");
          const line = document.createElement("div");
          line.append(item.low + " ", input, " " + item.high);
          const out = document.createElement("output"); out.className = "answer";
          const value = document.createElement("div"); value.append(out);
          input.oninput = input.onchange = () => { input.dataset.touched = "1"; edited(); scaleShown(input); };
          field.append(line, value);
          scaleShown(input);
        } else {
          const input = document.createElement("textarea"); input.rows = 2; input.cols = 50; input.maxLength = 2000;
          input.setAttribute("aria-label", item.prompt);
          input.oninput = edited;
          field.append(input);
        }
        form.append(field);
      }
    }
    const status = document.createElement("div"); status.id = "questionnaire-status"; status.setAttribute("role", "status");
    const submit = document.createElement("button"); submit.type = "submit"; submit.id = "questionnaire-submit"; submit.textContent = "Send my answers";
    form.append(status, submit);
    form.onsubmit = (e) => { e.preventDefault(); submitForm(form); };
    box.append(form);
    return box;
  }

  function submitForm(form) {
    const missing = [], out = [];
    for (const field of form.querySelectorAll("fieldset")) {
      const { questionnaire, item, key } = field.dataset;
      const value = fieldValue(field), old = Q.stored[key];
      if (value === null) { if (old === undefined) missing.push(field); continue; }
      if (old === undefined) out.push({ type: "answer", questionnaire, item, value });
      else if (old !== value) out.push({ type: "answer", questionnaire, item, value, revise: true });
    }
    for (const f of form.querySelectorAll("fieldset")) f.classList.toggle("unanswered", missing.includes(f));
    const status = $("questionnaire-status"), submit = $("questionnaire-submit");
    if (missing.length && !Q.confirm) {
      Q.confirm = true;
      status.className = "message error";
      status.textContent = missing.length + " of " + Q.items.length + " questions are not answered: " +
        missing.map((f) => short(Q.items.find((i) => i.key === f.dataset.key).item)).join("; ") +
        ". Answer them, or press the button again to send without them (they are stored as not answered).";
      submit.textContent = "Send, leaving " + missing.length + " unanswered";
      missing[0].scrollIntoView({ block: "center" });
      return;
    }
    Q.confirm = false; Q.sent = true;
    submit.textContent = "Send my answers";
    if (out.length === 0) { questionnaireStatus(); return; }
    for (const e of out) if (!send(e)) return;
    status.className = "message"; status.textContent = "Sending " + out.length + (out.length === 1 ? " answer..." : " answers...");
  }

  // What the server holds: said under the form, with what is still unanswered.
  function questionnaireStatus(error) {
    const status = $("questionnaire-status");
    if (!status) return;
    const stored = Q.items.filter((i) => Q.stored[i.key] !== undefined);
    const open = Q.items.filter((i) => Q.stored[i.key] === undefined);
    status.className = error ? "message error" : "message";
    const parts = [];
    if (error) parts.push(error);
    if (stored.length === 0) parts.push("Nothing is stored yet.");
    else parts.push("Stored (" + stored.length + " of " + Q.items.length + "): " + stored.map((i) => short(i.item) + ": " + shown(Q.stored[i.key])).join("; ") + ".");
    if (open.length && Q.sent) parts.push("Not answered: " + open.map((i) => short(i.item)).join("; ") + ".");
    if (!open.length) parts.push("Thank you for your answers.");
    status.textContent = parts.join(" ");
  }

  function questionnaires(v) {
    if (replay || !v.questionnaires) return;
    Q.stored = v.stored_answers || {};
    let box = $("questionnaire");
    const fresh = !box;
    if (fresh) {
      box = buildForm(v.questionnaires);
      document.querySelector("main").append(box);
    }
    // A field the person has not changed shows what is stored; one they changed keeps their
    // value until it is stored (or sent as a revision).
    for (const field of box.querySelectorAll("fieldset")) {
      const key = field.dataset.key, stored = Q.stored[key];
      if (stored !== undefined && (!field.dataset.edited || fieldValue(field) === stored)) { setField(field, stored); delete field.dataset.edited; }
    }
    questionnaireStatus(v.ok === false && v.error ? v.error : null);
    if (fresh && Q.items.some((i) => Q.stored[i.key] === undefined)) box.scrollIntoView({ block: "start" });
  }

  // After the end: the end is said once (the banner: where questions are still open, that they
  // are below, and the page scrolls to them), and the controls are disabled.
  function ended(v) {
    const el = $("ended"), m = v.metrics;
    if (!el || !m) return;
    el.style.display = m.ended ? "block" : "none";
    if (m.ended) {
      const open = !replay && v.questionnaires && !Q.sent && Q.items.some((i) => Q.stored[i.key] === undefined);
      el.textContent = open ? "The session has ended. Please answer the questions below." : "The session has ended. Thank you!";
      if (!replay && !Q.endSaid) { Q.endSaid = true; message(""); }
      document.querySelectorAll("main button, main input").forEach((b) => { if (!b.closest("#replay-bar") && !b.closest("#questionnaire") && !b.closest("#participation")) b.disabled = true; });
    }
  }

  // A key pressed in a form field (the questionnaire, a text box) belongs to the field: the
  // page's own keys (space to pause, arrows to act, letters) must not take it.
  function formKey(e) {
    const t = e.target;
    if (!(t instanceof Element)) return false;
    return t.closest("#questionnaire") !== null || t.tagName === "TEXTAREA" || t.tagName === "SELECT" ||
      (t.tagName === "INPUT" && !["range", "radio", "checkbox", "button"].includes(t.type));
  }

  // The learning curve: performance (0-1) against the x of the study, and the same in words
  // (the canvas's text alternative).
  function drawCurve(canvas, points, study) {
    if (!canvas || !points) return;
    const g = canvas.getContext("2d"), P = COLOURS.curve;
    const W = canvas.width, H = canvas.height, pad = 30;
    g.fillStyle = P.background; g.fillRect(0, 0, W, H);
    g.strokeStyle = P.axis; g.beginPath(); g.moveTo(pad, 5); g.lineTo(pad, H - pad); g.lineTo(W - 5, H - pad); g.stroke();
    const xKey = study === "apprenticeship" ? "agent_steps" : study === "instruction" ? "step" : "demos";
    const xLabel = study === "apprenticeship" ? "agent steps" : study === "instruction" ? "steps" : "demonstrations";
    g.fillStyle = P.text; g.font = "11px sans-serif";
    g.fillText(xLabel, W / 2 - 20, H - 8); g.fillText("1", 15, 12); g.fillText("0", 15, H - pad);
    // A point in words: a reproduction's success (the mouse task), else the policy's optimality.
    const said = (p) => (study === "demonstration" ? (p.fraction_optimal >= 1 ? "reached the Bin" : "missed the Bin")
      : "the policy optimal in " + Math.round(100 * p.fraction_optimal) + "% of starts") + " after " + p[xKey] + " " + xLabel;
    const n = points.length;
    canvas.setAttribute("role", "img");
    canvas.setAttribute("aria-label", (study === "demonstration" ? "Reproductions: " : "Learning curve: ") + n + (n === 1 ? " point" : " points") +
      (n === 0 ? " yet" : ", the last " + said(points[n - 1]) + (n > 1 ? "; the first " + said(points[0]) : "")));
    if (points.length === 0) return;
    const xs = points.map((p) => p[xKey]);
    const xmax = Math.max(1, ...xs);
    const X = (x) => pad + (W - pad - 10) * x / xmax, Y = (y) => (H - pad) - (H - pad - 8) * y;
    g.strokeStyle = P.line; g.lineWidth = 2; g.beginPath();
    points.forEach((p, i) => { const x = X(p[xKey]), y = Y(p.fraction_optimal); if (i === 0) g.moveTo(x, y); else g.lineTo(x, y); });
    g.stroke(); g.lineWidth = 1;
    g.fillStyle = P.line;
    points.forEach((p) => { g.beginPath(); g.arc(X(p[xKey]), Y(p.fraction_optimal), 2.5, 0, 7); g.fill(); });
    g.fillStyle = P.text; g.fillText(String(xmax), W - 40, H - pad + 12);
  }

  function speed() {
    const el = $("speed");
    return el ? Number(el.value) : 5;
  }

  return { connect, send, busy, message, speed, formKey, buttonKey, $, COLOURS, replaying: replay !== null };
})();
