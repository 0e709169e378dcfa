// The teleop panel's page side: arrow keys and buttons held -> a heartbeat every beat_ms with the
// command; released, blurred, hidden or removed -> a stop at once. The kernel clamps and sends.

const KEYS = { ArrowUp: "up", ArrowDown: "down", ArrowLeft: "left", ArrowRight: "right" };

export default {
  render({ model, el }) {
    el.innerHTML = `
      <div class="tl-teleop" tabindex="0" data-lm-suppress-shortcuts="true"
           style="font: 12px sans-serif; outline: none; border: 1px solid #ccc; padding: 6px; width: 200px">
        <div style="display: grid; grid-template-columns: repeat(3, 40px); gap: 4px; justify-content: center">
          <span></span><button data-dir="up" title="forward (↑)">↑</button><span></span>
          <button data-dir="left" title="turn left (←)">←</button>
          <button class="tl-stop" title="stop (space)">■</button>
          <button data-dir="right" title="turn right (→)">→</button>
          <span></span><button data-dir="down" title="back (↓)">↓</button><span></span>
        </div>
        <label>v <input class="tl-v" type="range" style="width: 120px"> <span class="tl-v-text"></span></label><br>
        <label>ω <input class="tl-w" type="range" style="width: 120px"> <span class="tl-w-text"></span></label>
        <div class="tl-sent" style="margin-top: 4px; font-weight: bold"></div>
        <div class="tl-status"></div>
        <div class="tl-hint" style="color: #666">click here, then hold the arrow keys; let go or space: stop</div>
      </div>`;
    const box = el.querySelector(".tl-teleop");
    const vInput = el.querySelector(".tl-v"), wInput = el.querySelector(".tl-w");
    const held = new Set();
    let timer = null;

    function setUpSliders() {
      for (const [input, max, value] of [[vInput, "max_v_mps", "speed_v_mps"], [wInput, "max_w_radps", "speed_w_radps"]]) {
        input.min = 0; input.max = model.get(max); input.step = model.get(max) / 50; input.value = model.get(value);
      }
      el.querySelector(".tl-v-text").textContent = `${Number(model.get("speed_v_mps")).toFixed(3)} m/s`;
      el.querySelector(".tl-w-text").textContent = `${Number(model.get("speed_w_radps")).toFixed(2)} rad/s`;
    }

    function command() {
      const v = model.get("speed_v_mps"), w = model.get("speed_w_radps");
      const ahead = (held.has("up") ? 1 : 0) - (held.has("down") ? 1 : 0);
      const left = (held.has("left") ? 1 : 0) - (held.has("right") ? 1 : 0);
      return [ahead * v, left * w];
    }

    function beat() {
      const [v, w] = command();
      model.send({ kind: "drive", v_mps: v, w_radps: w, t_ms: Date.now() });
    }

    function changed() {
      if (held.size) {
        beat();
        if (timer === null) timer = setInterval(beat, model.get("beat_ms"));
      } else stop("released");
    }

    function stop(why) {
      held.clear();
      if (timer !== null) { clearInterval(timer); timer = null; }
      model.send({ kind: "stop", why });
    }

    function showSent() {
      const [v, w] = model.get("sent");
      el.querySelector(".tl-sent").textContent = `sent: v = ${v.toFixed(3)} m/s, ω = ${w.toFixed(2)} rad/s`;
      el.querySelector(".tl-status").textContent = model.get("status");
      el.dataset.sent = JSON.stringify(model.get("sent"));
    }

    function onKeyDown(event) {
      const dir = KEYS[event.key];
      if (dir || event.key === " ") { event.preventDefault(); event.stopPropagation(); }
      if (event.key === " ") return stop("space");
      if (!dir || event.repeat) return;
      held.add(dir);
      changed();
    }

    function onKeyUp(event) {
      const dir = KEYS[event.key];
      if (!dir) return;
      event.preventDefault(); event.stopPropagation();
      held.delete(dir);
      changed();
    }

    function onBlur(event) { if (held.size && !box.contains(event.relatedTarget)) stop("the panel lost focus"); }
    function onHidden() { if (document.hidden && held.size) stop("the page was hidden"); }

    box.addEventListener("keydown", onKeyDown);
    box.addEventListener("keyup", onKeyUp);
    box.addEventListener("focusout", onBlur);
    document.addEventListener("visibilitychange", onHidden);
    for (const button of el.querySelectorAll("button[data-dir]")) {
      const dir = button.dataset.dir;
      button.addEventListener("pointerdown", (event) => { event.preventDefault(); button.setPointerCapture(event.pointerId); box.focus(); held.add(dir); changed(); });
      for (const name of ["pointerup", "pointercancel", "lostpointercapture"]) {
        button.addEventListener(name, () => { if (held.delete(dir)) changed(); });
      }
    }
    el.querySelector(".tl-stop").addEventListener("click", () => stop("stop button"));
    vInput.addEventListener("input", () => { model.set("speed_v_mps", Number(vInput.value)); model.save_changes(); });
    wInput.addEventListener("input", () => { model.set("speed_w_radps", Number(wInput.value)); model.save_changes(); });
    model.on("change:sent", showSent);
    model.on("change:status", showSent);
    model.on("change:speed_v_mps", setUpSliders);
    model.on("change:speed_w_radps", setUpSliders);
    setUpSliders();
    showSent();

    return () => {
      // the view leaves the page (output cleared, cell deleted, notebook closed): stop first
      stop("panel removed");
      document.removeEventListener("visibilitychange", onHidden);
      model.off("change:sent", showSent);
      model.off("change:status", showSent);
    };
  },
};
