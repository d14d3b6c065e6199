// HELP studio, instruction page: the highway runs at the chosen speed; the person pauses it and instructs.
"use strict";
(() => {
  const { connect, send, busy, $, message, speed, formKey, buttonKey } = HELP;
  const ACTION_NAMES = ["left", "stay", "right"];
  let view = null, paused = true, sign = 0, timer = null;
  // Paused while a step was on its way to the server: its answer moves the world once more.
  let stepInFlight = false;

  function draw(v) {
    const road = v.world.road;
    if (!road) return;
    const canvas = $("road"), g = canvas.getContext("2d"), W = 60, H = 400 / road.length, P = HELP.COLOURS.highway;
    const COLORS = [P.offRoad, P.lane, P.car, P.agent, P.crash];
    g.fillStyle = P.gap; g.fillRect(0, 0, canvas.width, canvas.height);
    road.forEach((row, r) => row.forEach((cell, c) => { g.fillStyle = COLORS[cell]; g.fillRect(c * W, r * H, W - 1, H - 1); }));
    g.font = "14px sans-serif";
    const a = v.world.active_cluster;
    if (a !== null && a !== undefined) {
      const text = "cluster " + a;
      g.fillStyle = P.textBackground; g.fillRect(2, 2, g.measureText(text).width + 8, 19);
      g.fillStyle = P.text; g.fillText(text, 6, 16);
    }
    canvas.setAttribute("aria-label", describeRoad(road) + (a !== null && a !== undefined ? " The agent sees cluster " + a + "." : ""));
    const q = v.world.question;
    const state = v.metrics.phase === "ended" ? "" :
      q ? "THE AGENT ASKS: " + (q.kind === "action" ? "what should I do here? I would go " + ACTION_NAMES[q.action] + "." : "how was my last move?") + " Answer, or press d to decline." :
      paused ? "PAUSED: the driver would go " + ACTION_NAMES[v.world.proposed_action] + ". Instruct, or press space." :
      "Driving... press space to pause.";
    $("phase").textContent = state + (sign ? "  reward " + (sign > 0 ? "+" : "-") + "_" : "");
  }

  // The road in words (the canvas's text alternative): where your car is, and each car ahead by
  // lane and distance in rows. Columns 1-3 are lanes 1-3; 0 and 4 are off the road.
  function describeRoad(road) {
    const bottom = road.length - 1;
    const column = road[bottom].findIndex((c) => c === 3 || c === 4);
    const where = column === 0 ? "off the road on the left" : column === 4 ? "off the road on the right" : "in lane " + column;
    const first = road[bottom][column] === 4 ? "Crash: a car hit your car " + where : "Your car " + where;
    const cars = [];
    road.forEach((row, r) => row.forEach((c, lane) => {
      if (c !== 2) return;
      const ahead = bottom - r;
      cars.push(ahead === 0 ? "a car in lane " + lane + " level with yours" : "a car ahead in lane " + lane + " at " + ahead + (ahead === 1 ? " row" : " rows"));
    }));
    // Nearest first.
    cars.reverse();
    return first + "; " + (cars.length ? cars.join("; ") : "no car ahead") + ".";
  }

  function keysHelp(v) {
    const k = v.world.allowed, parts = [];
    if (k.reward) parts.push("a reward for the last move: <kbd>+</kbd> or <kbd>-</kbd> then a digit (Enter alone gives &plusmn;1)" + (k.cluster ? "" : "; a digit alone is a positive reward"));
    if (k.action) parts.push("the action to take now: <kbd>&larr;</kbd> left, <kbd>&darr;</kbd> stay, <kbd>&rarr;</kbd> right");
    if (k.cluster) parts.push("the kind of situation this is: a digit <kbd>0</kbd>-<kbd>" + (v.world.max_clusters - 1) + "</kbd>");
    $("keys").innerHTML = "Your car is yellow; oncoming cars are light blue; a crash is red. What the road shows is also said in words. Press <kbd>space</kbd> (or click the road) to pause, then give " + parts.join("; ") + ".";
  }

  function tick() {
    timer = setTimeout(tick, 1000 / speed());
    if (paused || busy() || !view || view.metrics.phase === "ended") return;
    send({ type: "advance", steps: 1, at: view.metrics.steps });
  }

  function onView(v) {
    if (!view) keysHelp(v);
    const moved = view && v.metrics.steps !== view.metrics.steps;
    view = v;
    draw(v);
    if (stepInFlight && paused && moved) message("The world took one more step as you paused (it was already on its way): the last move is the one shown now.");
    stepInFlight = false;
    if (v.world.question && !paused) { paused = true; message("The agent asks: answer, or press d to decline."); draw(v); }
    if (v.metrics.phase === "episode_over" && !paused) { paused = true; message("The episode ended: judge the last move, or press space for the next."); draw(v); }
  }

  function togglePause() {
    paused = !paused; sign = 0;
    stepInFlight = paused && busy();
    if (view) draw(view);
  }

  document.addEventListener("keydown", (e) => {
    // Keys typed into a form (the questionnaire) are the form's; after the end no key is an input.
    if (!view || formKey(e) || view.metrics.ended) return;
    const k = view.world.allowed;
    // Enter after + or - gives the reward wherever the focus is; otherwise Enter or space on a
    // focused button presses that button, and only that.
    if (k.reward && e.key === "Enter" && sign && paused) { if (send({ type: "reward", value: sign, at: view.metrics.steps })) message("Reward given."); sign = 0; e.preventDefault(); return; }
    if (buttonKey(e)) return;
    if (e.key === " ") { togglePause(); e.preventDefault(); return; }
    if (!paused) return;
    // Every input names the step the page shows: the server refuses it if the session is at
    // another (another tab of this session moved on), and this page then shows where it is.
    const at = view.metrics.steps;
    if (e.key === "d" && view.world.question) { if (send({ type: "decline", at })) message("Question declined."); paused = false; draw(view); return; }
    if (k.reward && (e.key === "+" || e.key === "-")) { sign = e.key === "+" ? 1 : -1; draw(view); return; }
    if (/^[0-9]$/.test(e.key)) {
      const d = Number(e.key);
      if (sign && k.reward) { if (send({ type: "reward", value: sign * d, at })) message("Reward " + sign * d + " given."); sign = 0; }
      else if (k.cluster) { if (send({ type: "cluster", cluster: d, at })) message("Cluster " + d + " named."); }
      else if (k.reward) { if (send({ type: "reward", value: d, at })) message("Reward " + d + " given."); }
      return;
    }
    const arrows = { ArrowLeft: 0, ArrowDown: 1, ArrowUp: 1, ArrowRight: 2 };
    if (k.action && e.key in arrows) { if (send({ type: "action", action: arrows[e.key], at })) message("Action " + ACTION_NAMES[arrows[e.key]] + " given."); e.preventDefault(); }
  });
  $("road").onclick = togglePause;
  $("pause").onclick = togglePause;
  $("end").onclick = () => { if (confirm("End the session?")) send({ type: "end" }); };
  connect(onView);
  tick();
})();
