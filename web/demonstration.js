// HELP studio, demonstration page: records dragged demonstrations and plays reproductions.
"use strict";
(() => {
  const { connect, send, $, message, speed } = HELP;
  const canvas = $("canvas"), g = canvas.getContext("2d");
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
    g.clearRect(0, 0, 640, 480);
    const [file, bin] = shown();
    g.fillStyle = "#1565c0"; g.fillRect(file[0] - 15, file[1] - 20, 30, 40); g.fillStyle = "#fff"; g.fillText("File", file[0] - 11, file[1] + 4);
    g.fillStyle = "#6d4c41"; g.fillRect(bin[0] - 22, bin[1] - 22, 44, 44); g.fillStyle = "#fff"; g.fillText("Bin", bin[0] - 9, bin[1] + 4);
    if (view.metrics.phase === "reproducing") {
      const path = w.reproduction;
      g.strokeStyle = "#2e7d32"; g.lineWidth = 2; g.beginPath();
      for (let k = 0; k <= Math.min(index, path.length - 1); k++) { const p = path[k]; if (k === 0) g.moveTo(p[0], p[1]); else g.lineTo(p[0], p[1]); }
      g.stroke(); g.lineWidth = 1;
      const p = path[Math.min(index, path.length - 1)];
      if (p) { g.fillStyle = "#2e7d32"; g.beginPath(); g.arc(p[0], p[1], 7, 0, 7); g.fill(); }
      $("phase").textContent = "Reproduction: step " + Math.min(index, path.length - 1) + " of " + (path.length - 1) + ". Drag the File or the Bin to move it.";
    } else {
      g.strokeStyle = "#888"; g.beginPath(); trail.forEach((p, k) => k ? g.lineTo(p[0], p[1]) : g.moveTo(p[0], p[1])); g.stroke();
      const c = cursor || w.start;
      g.fillStyle = "#616161"; g.beginPath(); g.arc(c[0], c[1], 8, 0, 7); g.fill();
      $("phase").textContent = view.metrics.phase === "ended" ? "" :
        "Demonstration " + (view.metrics.demos + 1) + ": drag the grey dot to the File, then to the Bin." +
        (view.metrics.demos >= view.world.min_demos ? " Or press Learn." : "");
    }
  }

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

  canvas.addEventListener("mousedown", (e) => {
    if (!view) return;
    const p = pos(e), w = view.world;
    if (view.metrics.phase === "demonstrating" && near(p, w.start, 20)) {
      dragging = true; cursor = p; trail = [p];
      send({ type: "sample", x: p[0], y: p[1] });
      sampler = setInterval(() => { trail.push(cursor); send({ type: "sample", x: cursor[0], y: cursor[1] }); draw(); }, 1000 * w.sample_dt);
    } else if (view.metrics.phase === "reproducing") {
      const [file, bin] = shown();
      if (near(p, file, 25)) moving = "file"; else if (near(p, bin, 25)) moving = "bin";
      if (moving) { movedAt = index; objects = [file.slice(), bin.slice()]; }
    }
  });
  canvas.addEventListener("mousemove", (e) => {
    const p = pos(e);
    if (dragging) { cursor = p; draw(); }
    if (moving) { objects[moving === "file" ? 0 : 1] = p; draw(); }
  });
  window.addEventListener("mouseup", (e) => {
    if (dragging) {
      dragging = false; clearInterval(sampler);
      send({ type: "end_demo" });
    }
    if (moving) {
      const p = pos(e);
      const last = view.world.moves.length ? view.world.moves[view.world.moves.length - 1].step : 0;
      send({ type: "move_object", object: moving, x: p[0], y: p[1], step: Math.max(last, Math.min(movedAt, view.world.reproduction.length)), at: view.metrics.reproductions });
      moving = null;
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
