// The live view's page side: draws each frame the kernel sends on two canvases.
// Left: the scan in the robot frame (x forward to the right, y to the left upwards, rings every 0.5 m).
// Right: the world (its shapes, the odometry path and pose with the scan drawn from it, the ground truth).
// Below: the command against the limits, the events. Frames: {kind: "frame", ...} with buffers
// [scan_R (k x 2 float32), scan_W (k x 2), path rows (n x 7: t, x, y, theta, true x, y, theta)].

const SIZE = 250; // px, each canvas
const MAX_PATH = 20000; // rows kept

function floats(view) {
  return new Float32Array(view.buffer, view.byteOffset, view.byteLength / 4);
}

function transform(pose, points) {
  // p_W = R(theta) p_R + (x, y)
  const [x, y, th] = pose, c = Math.cos(th), s = Math.sin(th);
  return points.map(([px, py]) => [c * px - s * py + x, s * px + c * py + y]);
}

export default {
  render({ model, el }) {
    el.classList.add("turtlelab-live-view");
    el.innerHTML = `
      <div style="font: 12px sans-serif; display: inline-block">
        <div class="tl-title" style="margin-bottom: 4px"></div>
        <div style="display: flex; gap: 8px">
          <div><canvas class="tl-robot" width="${SIZE}" height="${SIZE}" style="border: 1px solid #ccc"></canvas>
               <div>robot frame: scan (red), rings every 0.5 m</div></div>
          <div><canvas class="tl-world" width="${SIZE}" height="${SIZE}" style="border: 1px solid #ccc"></canvas>
               <div>world: odometry (blue) and its scan, ground truth (grey)</div></div>
        </div>
        <canvas class="tl-bars" width="${2 * SIZE + 8}" height="64"></canvas>
        <div class="tl-events" style="max-height: 5.5em; overflow-y: auto; color: #b00"></div>
      </div>`;
    const title = el.querySelector(".tl-title");
    const robotCanvas = el.querySelector(".tl-robot");
    const worldCanvas = el.querySelector(".tl-world");
    const barsCanvas = el.querySelector(".tl-bars");
    const eventsBox = el.querySelector(".tl-events");
    const state = { frame: null, scanR: [], scanW: [], path: [], events: [], frames: 0, shownAt: [] };

    function worldBox() {
      const w = model.get("world");
      let [x0, y0, x1, y1] = w && w.bounds ? w.bounds : [-1, -1, 1, 1];
      for (const row of state.path.slice(-1)) {
        x0 = Math.min(x0, row[1] - 0.5); x1 = Math.max(x1, row[1] + 0.5);
        y0 = Math.min(y0, row[2] - 0.5); y1 = Math.max(y1, row[2] + 0.5);
      }
      const span = Math.max(x1 - x0, y1 - y0) + 0.2, cx = (x0 + x1) / 2, cy = (y0 + y1) / 2;
      return { scale: SIZE / span, cx, cy };
    }

    function drawRobotFrame() {
      const g = robotCanvas.getContext("2d"), rmax = model.get("range_max_m"), k = SIZE / (2 * rmax);
      const X = (x) => SIZE / 2 + k * x, Y = (y) => SIZE / 2 - k * y;
      g.clearRect(0, 0, SIZE, SIZE);
      g.strokeStyle = "#ddd";
      for (let r = 0.5; r <= rmax + 1e-9; r += 0.5) {
        g.beginPath(); g.arc(X(0), Y(0), k * r, 0, 2 * Math.PI); g.stroke();
      }
      polygon(g, model.get("footprint"), X, Y, "#1f77b4");
      g.fillStyle = "#d62728";
      for (const [x, y] of state.scanR) g.fillRect(X(x) - 1, Y(y) - 1, 2, 2);
    }

    function polygon(g, points, X, Y, color, fill) {
      if (!points.length) return;
      g.beginPath();
      points.forEach(([x, y], i) => (i ? g.lineTo(X(x), Y(y)) : g.moveTo(X(x), Y(y))));
      g.closePath();
      if (fill) { g.fillStyle = fill; g.fill(); }
      g.strokeStyle = color; g.stroke();
    }

    function drawWorld() {
      const g = worldCanvas.getContext("2d"), w = model.get("world") || {}, { scale, cx, cy } = worldBox();
      const X = (x) => SIZE / 2 + scale * (x - cx), Y = (y) => SIZE / 2 - scale * (y - cy);
      g.clearRect(0, 0, SIZE, SIZE);
      g.lineWidth = 2; g.strokeStyle = "#000";
      for (const [x0, y0, x1, y1] of w.segments || []) { g.beginPath(); g.moveTo(X(x0), Y(y0)); g.lineTo(X(x1), Y(y1)); g.stroke(); }
      g.fillStyle = "#666";
      for (const [x, y, r] of w.circles || []) { g.beginPath(); g.arc(X(x), Y(y), scale * r, 0, 2 * Math.PI); g.fill(); }
      g.lineWidth = 1;
      for (const bay of w.bays || []) polygon(g, bay, X, Y, "rgba(44,160,44,0.5)", "rgba(44,160,44,0.15)");
      g.fillStyle = "darkgreen";
      for (const [name, x, y] of w.goals || []) g.fillText(`x ${name}`, X(x) - 3, Y(y) + 3);
      for (const [col, color] of [[4, "#999"], [1, "#1f77b4"]]) {
        g.strokeStyle = color; g.beginPath();
        let on = false;
        for (const row of state.path) {
          if (!Number.isFinite(row[col])) { on = false; continue; }
          on ? g.lineTo(X(row[col]), Y(row[col + 1])) : g.moveTo(X(row[col]), Y(row[col + 1]));
          on = true;
        }
        g.stroke();
      }
      const f = state.frame, foot = model.get("footprint");
      if (f && f.truth) polygon(g, transform(f.truth, foot), X, Y, "#999");
      if (f && f.odometry[0] !== null) polygon(g, transform(f.odometry, foot), X, Y, "#1f77b4");
      g.fillStyle = "#d62728";
      for (const [x, y] of state.scanW) g.fillRect(X(x) - 1, Y(y) - 1, 2, 2);
    }

    function drawBars() {
      const g = barsCanvas.getContext("2d"), lim = model.get("limits"), f = state.frame;
      const [v, w] = f ? f.command : [0, 0], L = lim.half_track_m || 0.08;
      const rows = [
        ["v", v, lim.v_mps, "m/s"], ["ω", w, lim.w_radps, "rad/s"],
        ["left wheel", v - L * w, lim.wheel_mps, "m/s"], ["right wheel", v + L * w, lim.wheel_mps, "m/s"],
      ];
      g.clearRect(0, 0, barsCanvas.width, barsCanvas.height);
      g.font = "11px sans-serif";
      rows.forEach(([name, value, limit, unit], i) => {
        const y = 4 + 15 * i, x0 = 80, width = 230, mid = x0 + width / 2, fraction = Math.max(-1, Math.min(1, value / limit));
        g.fillStyle = "#000"; g.fillText(name, 4, y + 9);
        g.strokeStyle = "#aaa"; g.strokeRect(x0, y, width, 10);
        g.fillStyle = Math.abs(value) >= limit - 1e-9 ? "#d62728" : "#1f77b4";
        g.fillRect(Math.min(mid, mid + fraction * width / 2), y, Math.abs(fraction) * width / 2, 10);
        g.fillStyle = "#000"; g.fillText(`${value.toFixed(3)} ${unit} (limit ±${limit.toFixed(2)})`, x0 + width + 8, y + 9);
      });
    }

    function drawTitle() {
      const f = state.frame, now = performance.now();
      state.shownAt = state.shownAt.filter((t) => now - t < 2000);
      const fps = state.shownAt.length / 2;
      let text = `${model.get("title")}`;
      if (f && f.t_s !== null) text += `  t = ${f.t_s.toFixed(2)} s`;
      text += `  ${fps.toFixed(1)} frames/s`;
      if (f && f.problem) text += `  ⚠ ${f.problem}`;
      title.textContent = text;
    }

    function onFrame(content, buffers) {
      if (content.kind !== "frame") return;
      if (content.clear) state.path = [];
      const scanR = floats(buffers[0]), scanW = floats(buffers[1]), rows = floats(buffers[2]);
      state.scanR = []; state.scanW = [];
      for (let i = 0; i < content.points; i++) {
        state.scanR.push([scanR[2 * i], scanR[2 * i + 1]]);
        state.scanW.push([scanW[2 * i], scanW[2 * i + 1]]);
      }
      for (let i = 0; i < content.path_rows; i++) state.path.push(Array.from(rows.subarray(7 * i, 7 * i + 7)));
      if (state.path.length > MAX_PATH) state.path.splice(0, state.path.length - MAX_PATH);
      for (const e of content.events) {
        state.events.push(e);
        const line = document.createElement("div");
        line.textContent = `t = ${e.t_s === null ? "?" : e.t_s.toFixed(2)} s  ${e.text}`;
        eventsBox.appendChild(line);
        eventsBox.scrollTop = eventsBox.scrollHeight;
      }
      state.frame = content;
      state.frames += 1;
      state.shownAt.push(performance.now());
      el.dataset.frames = String(state.frames); // what a browser test reads
      if (!state.pending) {
        state.pending = true;
        requestAnimationFrame(() => { state.pending = false; draw(); });
      }
    }

    function draw() { drawRobotFrame(); drawWorld(); drawBars(); drawTitle(); }

    model.on("msg:custom", onFrame);
    draw();
    model.send({ kind: "attach" });
    return () => model.off("msg:custom", onFrame);
  },
};
