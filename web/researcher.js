// HELP studio, researcher page: sessions, new participants, performance against interactions by kind.
"use strict";
(() => {
  const token = location.hash.slice(1);
  const $ = (id) => document.getElementById(id);
  const api = (path, opts = {}) => fetch(path, { ...opts, headers: { Authorization: "Bearer " + token, ...(opts.headers || {}) } }).then((r) => r.json());
  const COLORS = ["#1565c0", "#c62828", "#2e7d32", "#f9a825", "#6a1b9a", "#00838f", "#5d4037"];

  function chart(title, series) {
    const c = document.createElement("canvas"); c.width = 420; c.height = 220;
    const h = document.createElement("h4"); h.textContent = title;
    $("charts").append(h, c);
    const g = c.getContext("2d"), pad = 30, W = c.width, H = c.height;
    const all = series.flatMap((s) => s.points);
    const xmax = Math.max(1, ...all.map((p) => p.interactions));
    const X = (x) => pad + (W - pad - 110) * x / xmax, Y = (y) => (H - pad) - (H - pad - 8) * y;
    g.strokeStyle = "#888"; g.beginPath(); g.moveTo(pad, 5); g.lineTo(pad, H - pad); g.lineTo(W - 105, H - pad); g.stroke();
    g.font = "11px sans-serif"; g.fillStyle = "#333"; g.fillText("human interactions (max " + xmax + ")", pad + 40, H - 8); g.fillText("1", 15, 12); g.fillText("0", 15, H - pad);
    series.forEach((s, i) => {
      g.strokeStyle = g.fillStyle = COLORS[i % COLORS.length];
      g.beginPath(); s.points.forEach((p, k) => (k ? g.lineTo(X(p.interactions), Y(p.fraction_optimal)) : g.moveTo(X(p.interactions), Y(p.fraction_optimal)))); g.stroke();
      g.fillText(s.label, W - 100, 15 + 14 * i);
    });
  }

  async function refresh() {
    const r = await api("/api/r/sessions");
    if (!r.ok) { $("message").textContent = r.error; return; }
    const sel = $("condition");
    if (sel.options.length === 1) (r.conditions || []).forEach((c) => { const o = document.createElement("option"); o.value = o.textContent = c; sel.append(o); });
    $("study").textContent = r.study || "";
    const body = $("sessions").tBodies[0]; body.innerHTML = "";
    for (const s of r.sessions) {
      const tr = document.createElement("tr");
      const m = s.metrics;
      const perf = m.fraction_optimal !== undefined ? Math.round(100 * m.fraction_optimal) + "% optimal" : (m.successes + " of " + m.reproductions + " reached");
      [s.id, s.participant, s.condition, s.study, s.events, m.interactions, perf, s.consent ? "yes" : "no", s.ended_at_ms ? "yes" : "no"].forEach((v) => { const td = document.createElement("td"); td.textContent = v; tr.append(td); });
      body.append(tr);
    }
    $("charts").innerHTML = "";
    const byStudy = {};
    for (const s of r.sessions) (byStudy[s.study] = byStudy[s.study] || []).push({ label: s.condition + " " + s.participant, points: s.curve });
    for (const [study, series] of Object.entries(byStudy)) chart(study, series);
  }

  $("new").onclick = async () => {
    const condition = $("condition").value || null;
    const r = await api("/api/r/participants", { method: "POST", body: JSON.stringify({ condition }) });
    if (!r.ok) { $("message").textContent = r.error; return; }
    const url = location.origin + r.path;
    $("link").innerHTML = "";
    const a = document.createElement("a"); a.href = url; a.textContent = r.participant + " (" + r.condition + "): " + url;
    $("link").append(a);
    refresh();
  };
  $("refresh").onclick = refresh;
  refresh();
})();
