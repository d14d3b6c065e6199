// HELP studio, demonstration page: records dragged demonstrations and plays reproductions. The
// keyboard gives the same demonstration (the focused canvas: space starts and ends it, the arrows
// move the cursor) and moves the File or the Bin during a reproduction (F or B, the arrows, space),
// through the same messages as the mouse: a sample every sample_dt while recording, then end_demo;
// move_object once an object is put down.
"use strict";
(() => {
  const { connect, send, $, message, speed } = HELP;
  const canvas = $("canvas"), g = canvas.getContext("2d"), P = HELP.COLOURS.mouse;
  let view = null, dragging = false, cursor = null, trail = [], sampler = null;
  let index = 0, anim = null, moving = null, movedAt = null, objects = null;

  // The mouse on the canvas's drawing area (inside its border, in canvas pixels), clamped to it.
  function pos(e) {
    const r = canvas.getBoundingClientRect();
    const x = (e.clientX - r.left - canvas.clientLeft) * canvas.width / (canvas.clientWidth || canvas.width);
    const y = (e.clientY - r.top - canvas.clientTop) * canvas.height / (canvas.clientHeight || canvas.height);
    return [Math.max(0, Math.min(canvas.width, x)), Math.max(0, Math.min(canvas.height, y))];
  }
  const near = (a, b, d) => Math.hypot(a[0] - b[0], a[1] - b[1]) < d;

  // Where the File and the Bin are drawn: being dragged, or as moved up to the step shown.
  function shown() {
    const w = view.world;
    if (objects) return objects;
    let file = w.file, bin = w.bin;
    if (view.metrics.phase === "reproducing") {
      for (const m of w.moves) if (m.step <= index) { if (m.object === "file") file = m.position; else bin = m.position; }
    }
    return [file, bin];
  }

  function draw() {
    if (!view) return;
    const w = view.world;
    g.fillStyle = P.background; g.fillRect(0, 0, 640, 480);
    const [file, bin] = shown();
    g.fillStyle = P.file; g.fillRect(file[0] - 15, file[1] - 20, 30, 40); g.fillStyle = P.fileText; g.fillText("File", file[0] - 11, file[1] + 4);
    g.fillStyle = P.bin; g.fillRect(bin[0] - 22, bin[1] - 22, 44, 44); g.fillStyle = P.binText; g.fillText("Bin", bin[0] - 9, bin[1] + 4);
    if (view.metrics.phase === "reproducing") {
      const path = w.reproduction;
      g.strokeStyle = P.reproduction; g.lineWidth = 2; g.beginPath();
      for (let k = 0; k <= Math.min(index, path.length - 1); k++) { const p = path[k]; if (k === 0) g.moveTo(p[0], p[1]); else g.lineTo(p[0], p[1]); }
      g.stroke(); g.lineWidth = 1;
      const p = path[Math.min(index, path.length - 1)];
      if (p) { g.fillStyle = P.reproduction; g.beginPath(); g.arc(p[0], p[1], 7, 0, 7); g.fill(); }
      $("phase").textContent = "Reproduction: step " + Math.min(index, path.length - 1) + " of " + (path.length - 1) + ". Drag the File or the Bin to move it.";
      canvas.setAttribute("aria-label", "Reproduction" + (p ? ": the robot's point (green) at " + where(p) : "") + "; " + objectsSaid(file, bin, p) +
        (moving ? " You are moving the " + (moving === "file" ? "File" : "Bin") + " (the arrow keys, then space to put it down)." : ""));
    } else {
      g.strokeStyle = P.trail; g.beginPath(); trail.forEach((p, k) => k ? g.lineTo(p[0], p[1]) : g.moveTo(p[0], p[1])); g.stroke();
      const c = cursor || w.start;
      g.fillStyle = P.cursor; g.beginPath(); g.arc(c[0], c[1], 8, 0, 7); g.fill();
      $("phase").textContent = view.metrics.phase === "ended" ? "" :
        "Demonstration " + (view.metrics.demos + 1) + ": drag the grey dot to the File, then to the Bin." +
        (view.metrics.demos >= view.world.min_demos ? " Or press Learn." : "");
      canvas.setAttribute("aria-label", (dragging ? "Recording: the" : "The") + " cursor (grey dot) at " + where(c) + "; " + objectsSaid(file, bin, c));
    }
  }

  // Positions in words, in the canvas's pixels (x to the right, y down), and each object's offset
  // from the point `from`.
  const where = (p) => Math.round(p[0]) + ", " + Math.round(p[1]);
  function offset(p, from) {
    const dx = Math.round(p[0] - from[0]), dy = Math.round(p[1] - from[1]);
    const parts = [];
    if (dx) parts.push(Math.abs(dx) + (dx > 0 ? " right" : " left"));
    if (dy) parts.push(Math.abs(dy) + (dy > 0 ? " down" : " up"));
    return parts.length ? parts.join(" and ") : "right there";
  }
  const objectsSaid = (file, bin, from) => "the File (blue) at " + where(file) + (from ? " (" + offset(file, from) + ")" : "") +
    "; the Bin (brown) at " + where(bin) + (from ? " (" + offset(bin, from) + ")" : "") + ".";

  function play() {
    clearTimeout(anim);
    const step = () => {
      if (!view || view.metrics.phase !== "reproducing") return;
      if (index < view.world.reproduction.length - 1) { index = Math.min(view.world.reproduction.length - 1, index + speed()); draw(); anim = setTimeout(step, 40); }
      else draw();
    };
    step();
  }

  function onView(v) {
    const was = view && view.metrics.phase;
    const newRun = !view || v.metrics.reproductions !== view.metrics.reproductions || was !== "reproducing";
    view = v;
    // An object being dragged stays under the mouse whatever arrives meanwhile.
    if (!moving) objects = null;
    // A replay shows the reproduction as it stood at the chosen event, whole: no animation.
    if (v.metrics.phase === "reproducing" && HELP.replaying) { index = v.world.reproduction.length - 1; draw(); }
    else if (v.metrics.phase === "reproducing") { if (newRun) { index = 0; if (v.ok !== false && !v.notice) message(""); } play(); }
    else { if (v.world.current_samples === 0 && !dragging) { trail = []; cursor = null; } draw(); }
  }

  // A demonstration: it starts at `p` (the start), a sample now and one every sample_dt of
  // wherever the cursor is, and ends with end_demo.
  function startDemo(p) {
    const w = view.world;
    dragging = true; cursor = p; trail = [p];
    send({ type: "sample", x: p[0], y: p[1] });
    sampler = setInterval(() => { trail.push(cursor); send({ type: "sample", x: cursor[0], y: cursor[1] }); draw(); }, 1000 * w.sample_dt);
    draw();
  }
  function endDemo() {
    dragging = false; clearInterval(sampler);
    send({ type: "end_demo" });
  }
  // Moving an object during a reproduction: taken (from the step shown), then put down at `p`.
  function take(which) {
    const [file, bin] = shown();
    moving = which; movedAt = index; objects = [file.slice(), bin.slice()];
  }
  function putDown(p) {
    const last = view.world.moves.length ? view.world.moves[view.world.moves.length - 1].step : 0;
    send({ type: "move_object", object: moving, x: p[0], y: p[1], step: Math.max(last, Math.min(movedAt, view.world.reproduction.length)), at: view.metrics.reproductions });
    moving = null;
  }

  canvas.addEventListener("mousedown", (e) => {
    if (!view) return;
    const p = pos(e), w = view.world;
    if (view.metrics.phase === "demonstrating" && near(p, w.start, 20) && !dragging) startDemo(p);
    else if (view.metrics.phase === "reproducing" && !moving) {
      const [file, bin] = shown();
      if (near(p, file, 25)) take("file"); else if (near(p, bin, 25)) take("bin");
    }
  });
  canvas.addEventListener("mousemove", (e) => {
    const p = pos(e);
    if (dragging) { cursor = p; draw(); }
    if (moving) { objects[moving === "file" ? 0 : 1] = p; draw(); }
  });
  window.addEventListener("mouseup", (e) => {
    if (dragging) endDemo();
    if (moving) putDown(pos(e));
  });
  // The keyboard, on the focused canvas: 10 px an arrow, 40 with Shift.
  const ARROWS = { ArrowLeft: [-1, 0], ArrowRight: [1, 0], ArrowUp: [0, -1], ArrowDown: [0, 1] };
  const clamp = (p) => [Math.max(0, Math.min(canvas.width, p[0])), Math.max(0, Math.min(canvas.height, p[1]))];
  canvas.addEventListener("keydown", (e) => {
    if (!view || HELP.replaying || view.metrics.ended) return;
    const phase = view.metrics.phase, toggle = e.key === " " || e.key === "Enter";
    const d = ARROWS[e.key], n = e.shiftKey ? 40 : 10;
    if (toggle || d) e.preventDefault();
    if (phase === "demonstrating") {
      if (toggle) { if (dragging) endDemo(); else startDemo(view.world.start.slice()); }
      else if (d && dragging) { cursor = clamp([cursor[0] + d[0] * n, cursor[1] + d[1] * n]); draw(); }
    } else if (phase === "reproducing") {
      if (!moving && (e.key === "f" || e.key === "F" || e.key === "b" || e.key === "B")) { take(e.key.toLowerCase() === "f" ? "file" : "bin"); draw(); }
      else if (moving && d) { const k = moving === "file" ? 0 : 1; objects[k] = clamp([objects[k][0] + d[0] * n, objects[k][1] + d[1] * n]); draw(); }
      else if (moving && toggle) { putDown(objects[moving === "file" ? 0 : 1]); draw(); }
    }
  });
  // Every input names what the page shows (the demonstrations recorded, or the reproductions
  // run): the server refuses it if the session has moved on in another tab.
  $("discard").onclick = () => { if (view) send({ type: "discard_demo", at: view.metrics.demos }); };
  $("learn").onclick = () => { if (!view) return; message("Learning..."); send({ type: "learn", at: view.metrics.demos }); };
  $("again").onclick = () => { if (view) send({ type: "reproduce", at: view.metrics.reproductions }); };
  $("more").onclick = () => { if (view) send({ type: "demonstrate", at: view.metrics.reproductions }); };
  $("end").onclick = () => { if (confirm("End the session?")) send({ type: "end" }); };
  connect(onView);
})();
