// HELP studio: what every participant page shares (the websocket, consent, counters, the curve).
// Served at /researcher/replay/ID#TOKEN, the same page replays a stored session for the
// researcher instead: views come from the server's replay of the log, and no input is taken.
"use strict";
const HELP = (() => {
  const token = location.pathname.split("/").pop();
  const replayPath = location.pathname.match(/^\/researcher\/replay\/(\d+)\/[a-z]+$/);
  const replay = replayPath ? { id: Number(replayPath[1]), researcher: location.hash.slice(1), at: 0, n: 0, timer: null } : null;
  let ws = null;
  let handler = () => {};
  let waiting = 0;
  const $ = (id) => document.getElementById(id);

  function render(v) {
    if (v.ok === false && v.error) message(v.error, true);
    if (v.notice) message(v.notice, true);
    if (v.world) { counters(v.metrics); drawCurve($("curve"), v.curve, v.study); handler(v); practice(v.metrics); questionnaires(v); ended(v); }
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
    const r = await fetch("/api/r/sessions/" + replay.id + "/view?at=" + at, { headers: { Authorization: "Bearer " + replay.researcher } });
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
    bar.innerHTML = '<strong id="replay-title"></strong> <button id="replay-first">|&#9664;</button> <button id="replay-back">&#9664;</button> ' +
      '<button id="replay-play">play</button> <button id="replay-next">&#9654;</button> <button id="replay-last">&#9654;|</button> ' +
      '<input id="replay-at" type="range" min="0" max="0" value="0" style="width: 20em"> <span id="replay-event"></span>';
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
    const url = (location.protocol === "https:" ? "wss://" : "ws://") + location.host + "/ws/" + token;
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

  // A clicked button gives the focus back at once, so that a later Enter or space goes to the
  // page's own key handling only, never also to the button clicked last (one key, one action).
  document.addEventListener("click", (e) => {
    const b = e.target instanceof Element ? e.target.closest("button") : null;
    if (b) b.blur();
  });

  function showConsent(text) {
    const o = $("overlay");
    if (!o) return;
    $("consent-text").textContent = text || "";
    o.style.display = "flex";
    $("consent-accept").onclick = async () => {
      const r = await fetch("/api/s/" + token + "/consent", { method: "POST" });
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
      document.querySelectorAll("main button, main input").forEach((b) => { if (!b.closest("#replay-bar") && !b.closest("#questionnaire")) b.disabled = true; });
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

  // The learning curve: performance (0-1) against the x of the study.
  function drawCurve(canvas, points, study) {
    if (!canvas || !points) return;
    const g = canvas.getContext("2d");
    const W = canvas.width, H = canvas.height, pad = 30;
    g.clearRect(0, 0, W, H);
    g.strokeStyle = "#888"; g.beginPath(); g.moveTo(pad, 5); g.lineTo(pad, H - pad); g.lineTo(W - 5, H - pad); g.stroke();
    const xKey = study === "apprenticeship" ? "agent_steps" : study === "instruction" ? "step" : "demos";
    const xLabel = study === "apprenticeship" ? "agent steps" : study === "instruction" ? "steps" : "demonstrations";
    g.fillStyle = "#333"; g.font = "11px sans-serif";
    g.fillText(xLabel, W / 2 - 20, H - 8); g.fillText("1", 15, 12); g.fillText("0", 15, H - pad);
    if (points.length === 0) return;
    const xs = points.map((p) => p[xKey]);
    const xmax = Math.max(1, ...xs);
    const X = (x) => pad + (W - pad - 10) * x / xmax, Y = (y) => (H - pad) - (H - pad - 8) * y;
    g.strokeStyle = "#1565c0"; g.lineWidth = 2; g.beginPath();
    points.forEach((p, i) => { const x = X(p[xKey]), y = Y(p.fraction_optimal); if (i === 0) g.moveTo(x, y); else g.lineTo(x, y); });
    g.stroke(); g.lineWidth = 1;
    g.fillStyle = "#1565c0";
    points.forEach((p) => { g.beginPath(); g.arc(X(p[xKey]), Y(p.fraction_optimal), 2.5, 0, 7); g.fill(); });
    g.fillStyle = "#333"; g.fillText(String(xmax), W - 40, H - pad + 12);
  }

  function speed() {
    const el = $("speed");
    return el ? Number(el.value) : 5;
  }

  return { connect, send, busy, message, speed, formKey, $, replaying: replay !== null };
})();
