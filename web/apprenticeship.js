// HELP studio, apprenticeship page: plays the agent's Taxi episode, lets the person step through
// it (the review screen), then give a trace; answering the agent's question, the person may pick
// the trace's start where the condition allows it.
//
// What the screen shows is the page's own decision, never a side effect of a view arriving: an
// episode is animated once (one animation at a time; a new episode cancels the old animation),
// and in the review the screen stays on the step the person chose (left/right keys or the
// slider) whatever the server answers, until the person acts. An episode is known by the phase
// of the session (practice or study), its number, start and length, so the study's first
// episode after the practice is played even when it has the practice's episode number.
"use strict";
(() => {
  const { connect, send, $, message, speed, formKey, buttonKey } = HELP;
  const COLOURS = HELP.COLOURS.taxi;
  const STANDS = [[0, 0], [0, 4], [4, 0], [4, 3]];
  const NAMES = ["R", "G", "Y", "B"];
  // Walls east of (row, col).
  const WALLS = [[0, 1], [1, 1], [3, 0], [3, 2], [4, 0], [4, 2]];
  const ACTIONS = ["south", "north", "east", "west", "pickup", "dropoff"];
  let view = null;
  // The episode on screen: its key, and the step shown (0: its start, n: its end).
  let shownKey = null, cursor = 0;
  // The running animation (one at most).
  let timer = null, animating = false;
  // Answering a question where the person may choose the start: which start is chosen
  // ("suggested", "asked" or "picked") and the picked one's parts.
  let choice = "suggested", picked = { row: 0, col: 0, pass: 0, dest: 1 }, askedKey = null;

  function decode(s) {
    const dest = s % 4; s = Math.floor(s / 4);
    const pass = s % 5; s = Math.floor(s / 5);
    return { row: Math.floor(s / 5), col: s % 5, pass, dest };
  }
  const encode = (p) => ((p.row * 5 + p.col) * 5 + p.pass) * 4 + p.dest;
  const describe = (state) => {
    const s = decode(state);
    return "taxi at row " + (s.row + 1) + ", column " + (s.col + 1) + "; passenger " +
      (s.pass === 4 ? "in the taxi" : "at " + NAMES[s.pass]) + "; destination " + NAMES[s.dest];
  };

  function draw(state, caption) {
    const canvas = $("grid"), g = canvas.getContext("2d"), C = 80, P = COLOURS;
    g.fillStyle = P.cell; g.fillRect(0, 0, 400, 400);
    g.font = "20px sans-serif";
    STANDS.forEach(([r, c], i) => { g.fillStyle = P.stand; g.fillRect(c * C, r * C, C, C); g.fillStyle = P.standText; g.fillText(NAMES[i], c * C + 5, r * C + 22); });
    g.strokeStyle = P.grid;
    for (let i = 0; i <= 5; i++) { g.beginPath(); g.moveTo(i * C, 0); g.lineTo(i * C, 400); g.moveTo(0, i * C); g.lineTo(400, i * C); g.stroke(); }
    g.strokeStyle = P.wall; g.lineWidth = 6;
    WALLS.forEach(([r, c]) => { g.beginPath(); g.moveTo((c + 1) * C, r * C); g.lineTo((c + 1) * C, (r + 1) * C); g.stroke(); });
    g.strokeRect(0, 0, 400, 400); g.lineWidth = 1;
    const s = decode(state);
    const [dr, dc] = STANDS[s.dest];
    g.fillStyle = P.destination; g.fillText("D", dc * C + C - 22, dr * C + C - 8);
    g.fillStyle = s.pass === 4 ? P.taxiFull : P.taxi;
    g.fillRect(s.col * C + 18, s.row * C + 18, C - 36, C - 36);
    // The passenger's P: on its stand, or (on the taxi, waiting there or carried) in the taxi's light letter.
    const [pr, pc] = s.pass < 4 ? STANDS[s.pass] : [s.row, s.col];
    g.fillStyle = pr === s.row && pc === s.col ? P.onTaxi : P.passenger;
    g.fillText("P", pc * C + C / 2 - 6, pr * C + C / 2 + 8);
    // What is on screen, for the person's assistive tools and for the end-to-end test.
    canvas.dataset.state = String(state);
    canvas.setAttribute("aria-label", describe(state));
    $("phase").textContent = caption;
  }

  const episodeKey = (v) => [v.metrics.practice ? "practice" : "study", v.world.episode_number, v.world.episode_start, v.world.episode.length].join(" ");
  // The state after `i` steps of the episode on view.
  const stateAt = (v, i) => (i <= 0 ? v.world.episode_start : v.world.episode[i - 1][3]);

  function stopAnimation() {
    if (timer !== null) clearTimeout(timer);
    timer = null; animating = false;
  }

  // Plays the episode on view from its start, then shows the review at its end.
  function animate(v) {
    stopAnimation();
    const n = v.world.episode.length;
    animating = true; cursor = 0;
    controls(v);
    draw(v.world.episode_start, "The agent's episode " + v.world.episode_number);
    stepper();
    const tick = () => {
      if (cursor >= n) { stopAnimation(); remember(); show(view); return; }
      const t = v.world.episode[cursor++];
      draw(t[3], "The agent's episode " + v.world.episode_number + ": " + ACTIONS[t[1]] + " (" + cursor + "/" + n + ")");
      stepper();
      timer = setTimeout(tick, 1000 / speed());
    };
    timer = setTimeout(tick, 1000 / speed());
  }

  // The review's stepper: "step i of n" and the slider, in the review only.
  function stepper() {
    const box = $("stepper");
    const n = view ? view.world.episode.length : 0;
    const on = view && view.metrics.phase === "review" && !HELP.replaying;
    box.style.display = on ? "block" : "none";
    if (!on) return;
    const slider = $("step");
    slider.max = String(n); slider.value = String(cursor);
    $("step-label").textContent = "step " + cursor + " of " + n;
  }

  function showReview(v) {
    const n = v.world.episode.length;
    const i = Math.max(0, Math.min(n, cursor));
    const what = i === 0 ? "the episode's start" : ACTIONS[v.world.episode[i - 1][1]] + (v.world.episode[i - 1][4] ? ", the episode ended" : "");
    draw(stateAt(v, i), "Step " + i + " of " + n + " (" + what + "). Did the agent do well? Give a trace (T): it starts from the episode's start, as Algorithm 1 says. Or let it go on (N). \u2190 \u2192 step through the episode.");
    stepper();
    if (v.metrics.interactions_left === 0) message("No traces left: let the agent go on, or end the session.");
  }

  // The start the person's trace answering the question would begin in.
  function chosenStart(v) {
    if (!v.world.may_choose_start) return v.world.question;
    if (choice === "suggested" && v.world.suggestion) return v.world.suggestion.start;
    if (choice === "picked") return encode(picked);
    return v.world.question;
  }

  function chooser(v) {
    const box = $("choose");
    const on = v.metrics.phase === "question" && v.world.may_choose_start && !HELP.replaying;
    box.style.display = on ? "block" : "none";
    if (!on) return;
    const g = v.world.suggestion;
    $("asked-start").textContent = describe(v.world.question);
    $("suggested-start").textContent = g ? describe(g.start) + " (its plan from there meets " + g.unknown_pairs +
      " moves it cannot predict; " + g.unknown_pairs_from_asked + " from the start it asks about)" : "none";
    $("picked-start").textContent = describe(encode(picked));
    for (const r of document.querySelectorAll('input[name="start-choice"]')) r.checked = r.value === choice;
    $("pick-pass").value = String(picked.pass); $("pick-dest").value = String(picked.dest);
  }

  function showQuestion(v) {
    // Each new question opens on the start the agent suggests.
    const key = v.world.episode_number + " " + v.world.question;
    if (key !== askedKey) { askedKey = key; choice = "suggested"; }
    chooser(v);
    if (!v.world.may_choose_start) {
      draw(v.world.question, "The agent asks: it is not sure what to do from here. Show it (T: give a trace from this start) or decline (N).");
    } else {
      const start = chosenStart(v);
      const which = { suggested: "the start it suggests", asked: "the start it asks about", picked: "the start you picked" }[choice];
      const g = v.world.suggestion;
      const suggests = !g ? "" : g.start === v.world.question ? ", and suggests a trace from that start itself" : ", and suggests another";
      draw(start, "The agent asks about a start it is not sure of" + suggests + ". Shown: " + which + ". Give a trace from it (T), choose another start below, or decline (N).");
    }
    if (v.metrics.interactions_left === 0) message("No traces left: decline, or end the session.");
  }

  // What the help and the buttons say, by who takes the initiative (the condition's protocol).
  const HELP_TEXT = {
    teacher: "Watch the agent's episode, and step through it with <kbd>&larr;</kbd><kbd>&rarr;</kbd> or the slider to see where it went wrong. " +
      "If you can do better, give a trace (T): it starts from the episode's start. Or let the agent go on (N).",
    agent: "The agent plays on its own and asks when it is not sure what to do from a start: give a trace from that start (T), or decline (N), and it plays on. " +
      "When it asks, you can step through the episodes it played on its own since your last answer (the buttons and the slider under the grid, or <kbd>&larr;</kbd><kbd>&rarr;</kbd>).",
    "teacher-chooses-start": "The agent plays on its own and asks when it is not sure what to do from a start. You may give your trace (T) from the start it asks about, " +
      "the one it suggests, or any start you pick; or decline (N), and it plays on. When it asks, you can step through the episodes it played on its own " +
      "since your last answer (the buttons and the slider under the grid, or <kbd>&larr;</kbd><kbd>&rarr;</kbd>).",
  };
  let helpFor = null;
  function controls(v) {
    const initiative = v.world.initiative || "teacher", phase = v.metrics.phase;
    if (helpFor !== initiative) { helpFor = initiative; $("help-condition").innerHTML = HELP_TEXT[initiative]; }
    $("decline").textContent = initiative === "teacher" ? "Let it go on (N)" : "Decline: no trace from this start (N)";
    if (HELP.replaying) return;
    // A button that does nothing in this phase is disabled.
    const deciding = phase === "review" || phase === "question";
    $("trace").disabled = !deciding || animating;
    $("decline").disabled = !deciding || animating;
    $("finish").disabled = phase !== "tracing";
    $("abandon").disabled = phase !== "tracing";
  }

  // The agent's own episodes since the person's last input (with the agent's initiative): a
  // summary the person steps through while it asks. `played.at` is the episode shown (-1: the
  // question), `played.cursor` its step.
  const played = { key: null, at: -1, cursor: 0 };
  function playedPanel(v) {
    const box = $("played"), list = v.world.played || [];
    const on = v.metrics.phase === "question" && (v.world.initiative || "teacher") !== "teacher" && list.length > 0;
    box.style.display = on ? "block" : "none";
    if (!on) return false;
    const key = v.world.episode_number + " " + v.world.question + " " + list.length;
    if (key !== played.key) { played.key = key; played.at = -1; played.cursor = 0; }
    const steps = list.reduce((n, e) => n + e.steps.length, 0);
    const first = v.world.episode_number - list.length + 1;
    const count = v.world.played_count || list.length;
    $("played-title").textContent = "Since your last input the agent played " + (count === 1 ? "1 episode" : count + " episodes") +
      " on its own (" + (count > list.length ? "the last " + list.length + " here, " : "") + steps + " steps; episode" +
      (list.length === 1 ? " " + first : "s " + first + " to " + v.world.episode_number) + ").";
    $("played-prev").disabled = played.at === 0;
    $("played-next").disabled = played.at === list.length - 1;
    $("played-question").disabled = played.at === -1;
    const slider = $("played-step");
    slider.disabled = played.at === -1;
    if (played.at === -1) { slider.max = "0"; slider.value = "0"; $("played-label").textContent = "(showing the start it asks about)"; return false; }
    const e = list[played.at], n = e.steps.length;
    played.cursor = Math.max(0, Math.min(n, played.cursor));
    slider.max = String(n); slider.value = String(played.cursor);
    $("played-label").textContent = "episode " + (first + played.at) + ", step " + played.cursor + " of " + n;
    const i = played.cursor;
    const state = i === 0 ? e.start : e.steps[i - 1][3];
    const what = i === 0 ? "its start" : ACTIONS[e.steps[i - 1][1]] + (e.steps[i - 1][4] ? ", the episode ended" : "");
    draw(state, "The agent's own episode " + (first + played.at) + ": step " + i + " of " + n + " (" + what + "). " +
      "It now asks about another start (back to the question): give a trace (T) or decline (N).");
    return true;
  }
  function playedGo(at, cursor) {
    if (!view || view.metrics.phase !== "question") return;
    const list = view.world.played || [];
    played.at = Math.max(-1, Math.min(list.length - 1, at));
    played.cursor = cursor;
    show(view);
  }

  function show(v) {
    const phase = v.metrics.phase;
    controls(v);
    stepper(); chooser(v);
    if (phase === "question" && playedPanel(v)) return;
    if (phase !== "question") playedPanel(v);
    if (phase === "tracing") {
      const t = v.world.trace;
      const from = v.world.question === null ? "from the episode's start (Algorithm 1)" : "from " + describe(t.start);
      draw(v.world.state, "Your trace " + from + ": drive with the arrow keys, P and D (" + t.steps.length + " steps)");
    } else if (phase === "question") showQuestion(v);
    else if (phase === "review") showReview(v);
    // The end (the banner says it): the screen keeps what the person was looking at (a trace, a
    // step of the review), not the end of the last episode; a page opened after the end draws
    // the session's state.
    else if ($("grid").dataset.state === undefined) draw(v.world.state, "");
    else $("phase").textContent = "";
  }

  // The episode this tab has shown, and the step chosen in its review, kept across a reload
  // (the disconnection notice asks for one): a reloaded review reopens there, with no replay.
  const memoryKey = "help-review:" + location.pathname;
  function remember() {
    try { sessionStorage.setItem(memoryKey, JSON.stringify({ key: shownKey, cursor })); } catch (e) { /* storage off: nothing kept */ }
  }
  function recalled() {
    try { return JSON.parse(sessionStorage.getItem(memoryKey) || "null"); } catch (e) { return null; }
  }

  function onView(v) {
    view = v;
    // A replay shows the state at the chosen event at once: no animation to lag behind it.
    if (HELP.replaying) { shownKey = episodeKey(v); cursor = v.world.episode.length; show(v); return; }
    const key = episodeKey(v);
    if (shownKey === null) {
      const r = recalled();
      if (r && r.key === key) { shownKey = key; cursor = r.cursor; }
    }
    if (key !== shownKey && v.metrics.phase !== "tracing" && v.world.episode.length > 0) {
      shownKey = key;
      animate(v);
    } else if (!animating) show(v);
  }

  // The person steps through the review (an animation still playing stops where it is).
  function stepTo(i) {
    if (!view || view.metrics.phase !== "review") return;
    stopAnimation();
    cursor = Math.max(0, Math.min(view.world.episode.length, i));
    remember();
    show(view);
  }

  // A decision names the episode on screen: the server refuses it if the session has moved on
  // (in another tab of the same session), and the page then plays the episode the session is at.
  function startTrace() {
    if (!view || animating) return;
    const phase = view.metrics.phase, episode = view.world.episode_number;
    if (phase === "question" && view.world.may_choose_start) send({ type: "start_trace", start: chosenStart(view), episode });
    else if (phase === "review" || phase === "question") send({ type: "start_trace", episode });
  }
  function decline() {
    if (!view || animating) return;
    const phase = view.metrics.phase;
    if (phase === "review" || phase === "question") send({ type: "decline", episode: view.world.episode_number });
  }

  const KEYS = { ArrowDown: 0, ArrowUp: 1, ArrowRight: 2, ArrowLeft: 3, p: 4, P: 4, d: 5, D: 5 };
  document.addEventListener("keydown", (e) => {
    // Keys typed into a form (the questionnaire) are the form's; after the end no key is an input.
    // Enter or space on a focused button presses that button, and only that.
    if (!view || formKey(e) || buttonKey(e) || view.metrics.ended) return;
    const phase = view.metrics.phase;
    if (phase === "review" && (e.key === "ArrowLeft" || e.key === "ArrowRight" || e.key === "Home" || e.key === "End")) {
      // Stepping is the page's own: nothing is sent, no message changes.
      const n = view.world.episode.length;
      stepTo({ ArrowLeft: cursor - 1, ArrowRight: cursor + 1, Home: 0, End: n }[e.key]);
      e.preventDefault();
      return;
    }
    const list = view.world.played || [];
    if (phase === "question" && list.length && (view.world.initiative || "teacher") !== "teacher" &&
        (e.key === "ArrowLeft" || e.key === "ArrowRight")) {
      // Stepping through the agent's own episodes: across their ends, and back to the question.
      let { at, cursor } = played;
      if (e.key === "ArrowRight") {
        if (at === -1) { at = 0; cursor = 0; }
        else if (cursor < list[at].steps.length) cursor++;
        else if (at < list.length - 1) { at++; cursor = 0; }
      } else if (at >= 0) {
        if (cursor > 0) cursor--;
        else if (at > 0) { at--; cursor = list[at].steps.length; }
        else at = -1;
      }
      playedGo(at, cursor);
      e.preventDefault();
      return;
    }
    if (animating) return;
    let act = null;
    // Every input names the episode on screen (refused if the session has moved on in another tab).
    const episode = view.world.episode_number;
    if (phase === "tracing" && e.key in KEYS) act = () => send({ type: "move", action: KEYS[e.key], episode });
    else if (phase === "tracing" && e.key === "Enter") act = () => send({ type: "finish_trace", episode });
    else if (phase === "tracing" && e.key === "Escape") act = () => send({ type: "abandon_trace", episode });
    else if ((phase === "review" || phase === "question") && (e.key === "t" || e.key === "T")) act = startTrace;
    else if ((phase === "review" || phase === "question") && (e.key === "n" || e.key === "N")) act = decline;
    else return;
    // The key is handled here and nowhere else: a letter or an arrow must not also act on the
    // control that has the focus (an arrow would move the focused slider). An old
    // message goes first, so that what the action says (e.g. that the page is disconnected) stays.
    e.preventDefault();
    message("");
    act();
  });
  $("step").oninput = (e) => stepTo(Number(e.target.value));
  $("played-prev").onclick = () => playedGo(played.at === -1 ? 0 : played.at - 1, 0);
  $("played-next").onclick = () => playedGo(played.at + 1, 0);
  $("played-question").onclick = () => playedGo(-1, 0);
  $("played-step").oninput = (e) => playedGo(played.at, Number(e.target.value));
  $("trace").onclick = startTrace;
  $("decline").onclick = decline;
  $("finish").onclick = () => { if (view) send({ type: "finish_trace", episode: view.world.episode_number }); };
  $("abandon").onclick = () => { if (view) send({ type: "abandon_trace", episode: view.world.episode_number }); };
  $("end").onclick = () => { if (confirm("End the session?")) send({ type: "end" }); };
  // Choosing the start: a radio button, or a click on the grid (the taxi's cell) and the two lists.
  for (const r of document.querySelectorAll('input[name="start-choice"]')) r.onchange = () => { choice = r.value; if (view) show(view); };
  $("pick-pass").onchange = (e) => { picked.pass = Number(e.target.value); choice = "picked"; if (view) show(view); };
  $("pick-dest").onchange = (e) => { picked.dest = Number(e.target.value); choice = "picked"; if (view) show(view); };
  $("grid").addEventListener("click", (e) => {
    if (!view || view.metrics.phase !== "question" || !view.world.may_choose_start || HELP.replaying) return;
    const r = $("grid").getBoundingClientRect();
    const col = Math.floor((e.clientX - r.left) * 5 / r.width), row = Math.floor((e.clientY - r.top) * 5 / r.height);
    if (row < 0 || row > 4 || col < 0 || col > 4) return;
    picked.row = row; picked.col = col; choice = "picked";
    show(view);
  });
  connect(onView);
})();
