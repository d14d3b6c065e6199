// HELP studio, apprenticeship page: plays the agent's Taxi episode, then lets the person give a trace.
"use strict";
(() => {
  const { connect, send, $, message, speed } = HELP;
  const STANDS = [[0, 0], [0, 4], [4, 0], [4, 3]];
  const NAMES = ["R", "G", "Y", "B"];
  // Walls east of (row, col).
  const WALLS = [[0, 1], [1, 1], [3, 0], [3, 2], [4, 0], [4, 2]];
  const ACTIONS = ["south", "north", "east", "west", "pickup", "dropoff"];
  let view = null, shownEpisode = -1, animating = false;

  function decode(s) {
    const dest = s % 4; s = Math.floor(s / 4);
    const pass = s % 5; s = Math.floor(s / 5);
    return { row: Math.floor(s / 5), col: s % 5, pass, dest };
  }

  function draw(state, caption) {
    const g = $("grid").getContext("2d"), C = 80;
    g.clearRect(0, 0, 400, 400);
    g.font = "20px sans-serif";
    STANDS.forEach(([r, c], i) => { g.fillStyle = "#e8eaf6"; g.fillRect(c * C, r * C, C, C); g.fillStyle = "#555"; g.fillText(NAMES[i], c * C + 5, r * C + 22); });
    g.strokeStyle = "#ddd";
    for (let i = 0; i <= 5; i++) { g.beginPath(); g.moveTo(i * C, 0); g.lineTo(i * C, 400); g.moveTo(0, i * C); g.lineTo(400, i * C); g.stroke(); }
    g.strokeStyle = "#222"; g.lineWidth = 6;
    WALLS.forEach(([r, c]) => { g.beginPath(); g.moveTo((c + 1) * C, r * C); g.lineTo((c + 1) * C, (r + 1) * C); g.stroke(); });
    g.strokeRect(0, 0, 400, 400); g.lineWidth = 1;
    const s = decode(state);
    const [dr, dc] = STANDS[s.dest];
    g.fillStyle = "#c62828"; g.fillText("D", dc * C + C - 22, dr * C + C - 8);
    g.fillStyle = s.pass === 4 ? "#2e7d32" : "#f9a825";
    g.fillRect(s.col * C + 18, s.row * C + 18, C - 36, C - 36);
    if (s.pass < 4) { const [pr, pc] = STANDS[s.pass]; g.fillStyle = "#2e7d32"; g.fillText("P", pc * C + C / 2 - 6, pr * C + C / 2 + 8); }
    else { g.fillStyle = "#fff"; g.fillText("P", s.col * C + C / 2 - 6, s.row * C + C / 2 + 8); }
    $("phase").textContent = caption;
  }

  function animate(v, done) {
    const steps = v.world.episode;
    let i = 0;
    animating = true;
    draw(v.world.episode_start, "The agent's episode " + v.world.episode_number);
    const tick = () => {
      if (i >= steps.length) { animating = false; done(); return; }
      const t = steps[i++];
      draw(t[3], "The agent's episode " + v.world.episode_number + ": " + ACTIONS[t[1]] + " (" + i + "/" + steps.length + ")");
      setTimeout(tick, 1000 / speed());
    };
    setTimeout(tick, 1000 / speed());
  }

  function show(v) {
    const phase = v.metrics.phase;
    if (phase === "tracing") draw(v.world.state, "Your trace: drive with the arrow keys, P and D (" + v.world.trace.steps.length + " steps)");
    else if (phase === "question") {
      draw(v.world.question, "The agent asks: it is not sure what to do from here. Show it (T: give a trace from this start) or decline (N).");
      if (v.metrics.interactions_left === 0) message("No traces left: decline, or end the session.");
    } else if (phase === "review") {
      draw(v.world.state, "Did the agent do well? Give a trace (T) or let it go on (N).");
      if (v.metrics.interactions_left === 0) message("No traces left: let the agent go on, or end the session.");
    } else draw(v.world.state, ""); // the banner says the session has ended
  }

  function onView(v) {
    view = v;
    // A replay shows the state at the chosen event at once: no animation to lag behind it.
    if (HELP.replaying) { shownEpisode = v.world.episode_number; show(v); return; }
    if (v.world.episode_number !== shownEpisode && v.metrics.phase !== "tracing" && v.world.episode.length > 0) {
      shownEpisode = v.world.episode_number;
      animate(v, () => show(view));
    } else if (!animating) show(v);
  }

  const KEYS = { ArrowDown: 0, ArrowUp: 1, ArrowRight: 2, ArrowLeft: 3, p: 4, P: 4, d: 5, D: 5 };
  document.addEventListener("keydown", (e) => {
    if (!view || animating) return;
    const phase = view.metrics.phase;
    if (phase === "tracing" && e.key in KEYS) send({ type: "move", action: KEYS[e.key] });
    else if (phase === "tracing" && e.key === "Enter") send({ type: "finish_trace" });
    else if (phase === "tracing" && e.key === "Escape") send({ type: "abandon_trace" });
    else if ((phase === "review" || phase === "question") && (e.key === "t" || e.key === "T")) send({ type: "start_trace" });
    else if ((phase === "review" || phase === "question") && (e.key === "n" || e.key === "N")) send({ type: "decline" });
    else return;
    // The key is handled here and nowhere else: Enter or space must not also click the button
    // that has the focus (the one clicked last).
    e.preventDefault();
    message("");
  });
  $("trace").onclick = () => !animating && send({ type: "start_trace" });
  $("decline").onclick = () => !animating && send({ type: "decline" });
  $("finish").onclick = () => send({ type: "finish_trace" });
  $("abandon").onclick = () => send({ type: "abandon_trace" });
  $("end").onclick = () => { if (confirm("End the session?")) send({ type: "end" }); };
  connect(onView);
})();
