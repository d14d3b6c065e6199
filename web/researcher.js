// HELP studio, researcher page: sessions, new participants, and performance against interactions
// by kind across participants, per condition.
"use strict";
(() => {
  const token = location.hash.slice(1);
  const $ = (id) => document.getElementById(id);
  const api = (path, opts = {}) => fetch(path, { ...opts, headers: { Authorization: "Bearer " + token, ...(opts.headers || {}) } }).then((r) => r.json());
  // Participant links this page created or reissued, by session id: only their SHA-256 is stored,
  // so a link is shown while this page is open, and "new link" makes another (revoking the old).
  const links = {};
  const P = HELP.COLOURS.chart, COLORS = P.conditions;

  const fmtNumber = (x) => String(Math.round(100 * x) / 100);

  // One chart per case study and kind of interaction: per condition, the median across its
  // participants as a line and the quartiles as a band (the server's aggregate).
  function chart(c) {
    const box = document.createElement("div"); box.className = "chart";
    const h = document.createElement("h3");
    h.textContent = c.kind === "trial" ? c.study + ": interactions to the goal by trial" : c.study + ": performance against " + c.kind;
    const cv = document.createElement("canvas"); cv.width = 460; cv.height = 240;
    // The chart in words: per condition, its participants and the median at the first and last counts.
    const said = c.conditions.map((b) => {
      const idx = c.grid.map((_, k) => k).filter((k) => b.median[k] !== null);
      const at = (k) => fmtNumber(b.median[k]) + " at " + c.grid[k];
      return b.condition + " (n = " + b.sessions + "): " + (idx.length ? "median " + at(idx[0]) + (idx.length > 1 ? " to " + at(idx[idx.length - 1]) : "") : "no points");
    });
    cv.setAttribute("role", "img");
    cv.setAttribute("aria-label", h.textContent + ". x: " + c.x_label + "; y: " + c.performance + ". " + said.join("; ") + ".");
    const note = document.createElement("div"); note.className = "note"; note.textContent = "y: " + c.performance + "; line: median across participants, band: quartiles";
    box.append(h, cv, note); $("charts").append(box);
    const g = cv.getContext("2d"), L = 40, B = 34, R = 150, T = 10, W = cv.width, H = cv.height;
    const xmax = Math.max(1, ...c.grid);
    const ymax = c.y_max || 1;
    const X = (x) => L + (W - L - R) * x / xmax, Y = (y) => (H - B) - (H - B - T) * y / ymax;
    g.fillStyle = P.background; g.fillRect(0, 0, W, H);
    g.font = "11px sans-serif"; g.lineWidth = 1;
    // Grid and ticks: y in quarters, x at up to six round counts.
    for (const q of [0, 0.25, 0.5, 0.75, 1]) {
      const y = q * ymax, label = ymax === 1 ? String(y) : String(Math.round(y));
      g.strokeStyle = P.grid; g.beginPath(); g.moveTo(L, Y(y)); g.lineTo(W - R, Y(y)); g.stroke();
      g.fillStyle = P.tickText; g.textAlign = "right"; g.fillText(label, L - 5, Y(y) + 4);
    }
    const raw = xmax / 5, magnitude = Math.pow(10, Math.floor(Math.log10(raw)));
    const step = Math.max(1, Math.ceil(raw / magnitude) * magnitude);
    g.textAlign = "center";
    for (let x = 0; x <= xmax + 1e-9; x += step) {
      g.strokeStyle = P.axis; g.beginPath(); g.moveTo(X(x), H - B); g.lineTo(X(x), H - B + 4); g.stroke();
      g.fillText(String(Math.round(x)), X(x), H - B + 15);
    }
    g.strokeStyle = P.axis; g.beginPath(); g.moveTo(L, T); g.lineTo(L, H - B); g.lineTo(W - R, H - B); g.stroke();
    g.fillStyle = P.text; g.fillText(c.x_label, L + (W - L - R) / 2, H - 4); g.textAlign = "left";
    c.conditions.forEach((b, i) => {
      const colour = COLORS[i % COLORS.length];
      const idx = c.grid.map((_, k) => k).filter((k) => b.median[k] !== null);
      if (idx.length) {
        g.fillStyle = colour + "33"; g.beginPath();
        idx.forEach((k, j) => (j ? g.lineTo(X(c.grid[k]), Y(b.p75[k])) : g.moveTo(X(c.grid[k]), Y(b.p75[k]))));
        idx.slice().reverse().forEach((k) => g.lineTo(X(c.grid[k]), Y(b.p25[k])));
        g.closePath(); g.fill();
        g.strokeStyle = colour; g.lineWidth = 2; g.beginPath();
        idx.forEach((k, j) => (j ? g.lineTo(X(c.grid[k]), Y(b.median[k])) : g.moveTo(X(c.grid[k]), Y(b.median[k]))));
        g.stroke(); g.lineWidth = 1;
        // A dot per point, so a lone point (one session, one count) shows too.
        g.fillStyle = colour;
        idx.forEach((k) => { g.beginPath(); g.arc(X(c.grid[k]), Y(b.median[k]), 2.5, 0, 2 * Math.PI); g.fill(); });
      }
      g.fillStyle = colour; g.fillText(b.condition + " (n = " + b.sessions + ")", W - R + 6, 15 + 14 * i);
    });
  }

  async function refresh() {
    const r = await api("api/r/sessions");
    if (!r.ok) { $("message").textContent = r.error; return; }
    const sel = $("condition");
    if (sel.options.length === 1) (r.conditions || []).forEach((c) => { const o = document.createElement("option"); o.value = o.textContent = c; sel.append(o); });
    $("study").textContent = r.study ? "study " + r.study : "";
    $("join-link").href = $("join-link").textContent = (r.public_url || location.origin) + r.join_path;
    $("study-state").textContent = r.state;
    document.title = "HELP studio: researcher" + (r.study ? " (" + r.study + ")" : "");
    const body = $("sessions").tBodies[0]; body.innerHTML = "";
    for (const s of r.sessions) {
      const tr = document.createElement("tr");
      const m = s.metrics;
      const perf = m.fraction_optimal !== undefined ? Math.round(100 * m.fraction_optimal) + "% optimal" : (m.successes + " of " + m.reproductions + " reached");
      [s.id, s.participant, s.trial, s.condition, s.study, s.events, m.interactions, perf, s.consent ? "yes" : "no", s.ended_at_ms ? "yes" : "no",
        Object.entries(s.identifiers || {}).map(([k, v]) => k + "=" + v).join(" "),
        s.position ? s.order.join(" > ") + " (" + s.position + ")" : "", s.status].forEach((v) => { const td = document.createElement("td"); td.textContent = v; tr.append(td); });
      const cell = document.createElement("td");
      cell.className = "link";
      if (links[s.id]) { const a = document.createElement("a"); a.href = links[s.id]; a.textContent = links[s.id]; cell.append(a, " "); }
      if (!s.ended_at_ms) {
        const again = document.createElement("button");
        again.textContent = links[s.id] ? "reissue" : "new link"; again.className = "reissue";
        again.title = "A new link for this session; the old link stops working.";
        again.onclick = () => reissue(s);
        // The table is redrawn after it: the focus comes back to this session's button.
        again.dataset.focusKey = "reissue " + s.id;
        cell.append(again);
      } else if (!links[s.id]) cell.append("(ended)");
      tr.append(cell);
      const td = document.createElement("td"), next = document.createElement("button");
      next.textContent = "Next trial"; next.className = "next-trial"; next.onclick = () => create({ participant: s.participant });
      next.dataset.focusKey = "next-trial " + s.id;
      const watch = document.createElement("a");
      watch.textContent = "replay"; watch.className = "replay"; watch.href = "researcher/replay/" + s.id + "#" + token; watch.target = "_blank";
      const del = document.createElement("button");
      del.textContent = "delete"; del.className = "delete"; del.onclick = () => remove(s);
      td.append(next, " ", watch, " ", del); tr.append(td);
      body.append(tr);
    }
    const a = await api("api/r/aggregate");
    $("charts").innerHTML = "";
    if (!a.ok) { $("message").textContent = a.error; return; }
    if (!a.charts.length) $("charts").textContent = "No human interaction yet.";
    a.charts.forEach(chart);
    // The questionnaires' answers per condition: how many, and the median and quartiles of numbers
    // (each session's own raw TLX is in questionnaires.csv of `helplab sessions aggregate`).
    const rows = (a.questionnaires || []).filter((r) => r.session === null);
    const t = $("answers"); t.tBodies[0].innerHTML = "";
    t.style.display = rows.length ? "" : "none";
    const fmt = (x) => (x === null || x === undefined ? "" : String(Math.round(100 * x) / 100));
    for (const r of rows) {
      const tr = document.createElement("tr");
      [r.condition, r.questionnaire, r.item, r.answers, fmt(r.median), fmt(r.p25) + (r.p25 === null ? "" : " to ") + fmt(r.p75)].forEach((v) => {
        const td = document.createElement("td"); td.textContent = v; tr.append(td);
      });
      t.tBodies[0].append(tr);
    }
  }

  // Deletes a participant's data (every session, event and answer), after a confirmation.
  async function remove(s) {
    if (!confirm("Delete every session, input and answer of " + s.participant + "? This cannot be undone.")) return;
    const r = await api("api/r/sessions/" + s.id + "/delete", { method: "POST" });
    $("message").textContent = r.ok ? "Deleted " + s.participant + ": " + r.deleted.sessions + " sessions, " + r.deleted.events + " events." : r.error;
    refresh();
  }

  for (const state of ["open", "paused", "closed"]) {
    $("state-" + state).onclick = async () => {
      const r = await api("api/r/study/" + state, { method: "POST" });
      if (!r.ok) $("message").textContent = r.error;
      refresh();
    };
  }

  // A new link for a session (the old one stops working).
  async function reissue(s) {
    if (!confirm("Make a new link for " + s.participant + ", trial " + s.trial + "? The old link stops working.")) return;
    const r = await api("api/r/sessions/" + s.id + "/link", { method: "POST" });
    if (!r.ok) { $("message").textContent = r.error; return; }
    show(r);
  }

  // A new participant, or (given their pseudonym) a participant's next trial.
  async function create(request) {
    const r = await api("api/r/participants", { method: "POST", body: JSON.stringify(request) });
    if (!r.ok) { $("message").textContent = r.error; return; }
    show(r);
  }

  function show(r) {
    const url = location.origin + r.path;
    links[r.session] = url;
    $("link").innerHTML = "";
    const a = document.createElement("a"); a.href = url;
    a.textContent = r.participant + ", trial " + r.trial + " (" + r.condition + ")" + (r.reissued ? ", new link" : "") + ": " + url;
    $("link").append(a);
    refresh();
  }
  $("new").onclick = () => create({ condition: $("condition").value || null });
  $("refresh").onclick = refresh;
  $("csv").onclick = async () => {
    const r = await fetch("api/r/aggregate.csv", { headers: { Authorization: "Bearer " + token } });
    if (!r.ok) { $("message").textContent = "download refused (" + r.status + ")"; return; }
    const url = URL.createObjectURL(await r.blob());
    const link = document.createElement("a"); link.href = url; link.download = "aggregate.csv"; link.click();
    URL.revokeObjectURL(url);
  };
  refresh();
})();
