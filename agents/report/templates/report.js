// armbox search report: Table 1, the weights of eq. (25) and the animated test trajectories.
// Vanilla JS, no network. The data is the JSON in #armbox-data (agents/report/payload.py);
// colours are the CSS variables of armbox_gym/render/style.py, used through report.css.
"use strict";
(function () {
  const data = JSON.parse(document.getElementById("armbox-data").textContent);
  const SVG_NS = "http://www.w3.org/2000/svg";
  const $ = (id) => document.getElementById(id);
  const COLUMNS = data.score_columns; // dof, coar, joint_displacement, manipulability, steps
  const WEIGHT_LABELS = {
    dof: "k<sub>DOF</sub>", coar: "k<sub>COAR</sub>", joint_displacement: "k<sub>R</sub>",
    manipulability: "k<sub>w</sub>", steps: "k<sub>S</sub>",
  };
  const FPS = 30; // trajectory steps per second at 1x

  const designs = data.designs;
  const successes = designs.filter((d) => d.outcome === "success");
  const trajectories = new Map(data.trajectories.map((t) => [t.seq, t]));
  const dofs = [...new Set(designs.map((d) => d.dof))].sort((a, b) => a - b);
  const state = {
    weights: { ...data.weights },
    sort: { key: "P", dir: 1 },
    dofs: new Set(dofs),
    successes: true,
    minorHits: false,
    selected: null,
    frame: 0,
    playing: false,
    speed: 1,
  };

  // ---- eq. (25), exactly as armbox_gym.core.metrics.performance_scores ---------------------
  // Each column is divided by its maximum over the successful designs (0 if that maximum is 0);
  // the terms are added in the same order as in Python, so the doubles come out identical.
  function performanceScores(rows, w) {
    if (rows.length === 0) return [];
    const top = {};
    for (const c of COLUMNS) top[c] = rows.reduce((m, r) => Math.max(m, r[c]), -Infinity);
    const norm = (r, c) => (top[c] > 0 ? r[c] / top[c] : 0);
    return rows.map((r) =>
      w.dof * norm(r, "dof") + w.coar * norm(r, "coar")
      + w.joint_displacement * norm(r, "joint_displacement")
      - w.manipulability * norm(r, "manipulability") + w.steps * norm(r, "steps"));
  }

  // The check of armbox_gym.core.metrics.score_weights: finite, >= 0, not all 0.
  function weightsProblem(w) {
    for (const c of COLUMNS) {
      if (!Number.isFinite(w[c])) return `weight ${c} must be a finite number`;
      if (w[c] < 0) return `weight ${c} must be >= 0`;
    }
    if (COLUMNS.every((c) => w[c] === 0)) return "at least one weight must be > 0";
    return "";
  }

  // P and the rank (1 = best, ties by test order) of every successful design.
  function rescore() {
    const problem = weightsProblem(state.weights);
    $("weights-message").textContent = problem;
    for (const d of designs) { d.P = null; d.rank = null; }
    if (problem) return;
    const p = performanceScores(successes, state.weights);
    successes.forEach((d, i) => { d.P = p[i]; });
    const ranked = [...successes].sort((a, b) => a.P - b.P || a.seq - b.seq);
    ranked.forEach((d, i) => { d.rank = i + 1; });
  }

  // ---- helpers ----------------------------------------------------------------------------
  const missing = (x) => x === null || x === undefined || Number.isNaN(x);
  const fmt = (x, digits) => (missing(x) ? "–" : x.toFixed(digits));
  const fmtLength = (x) => (x === undefined ? "" : String(+x.toFixed(2)));
  const ENTITIES = { "&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;" };
  const esc = (s) => String(s).replace(/[&<>"]/g, (ch) => ENTITIES[ch]);
  const outcomeName = (o) => o.replace("_", " ");
  function svg(tag, attrs, parent, text) {
    const el = document.createElementNS(SVG_NS, tag);
    for (const [k, v] of Object.entries(attrs)) el.setAttribute(k, v);
    if (text !== undefined) el.textContent = text;
    parent.appendChild(el);
    return el;
  }

  // ---- header -----------------------------------------------------------------------------
  function renderHeader() {
    const run = data.run, n = data.counts;
    $("title").textContent = `armbox search report · ${data.scene.name} · run ${run.id}`;
    const parts = [
      `${n.tested.toLocaleString("en")} designs tested`,
      `${n.successes.toLocaleString("en")} succeeded`,
      `${n.minor_hits.toLocaleString("en")} minor hits`,
    ];
    if (run.stop_reason) parts.push(`stopped: ${run.stop_reason}`);
    parts.push(run.finished ? "finished" : "not finished (armbox search --resume continues it)");
    if (data.scene.description) parts.push(data.scene.description);
    $("summary").textContent = parts.join(" · ");
    $("footer").textContent = `Generated ${data.generated} by armbox ${data.versions.armbox}. `
      + `Trajectories recorded for the best ${data.trajectories.length} designs by P `
      + "(armbox report --top K records more).";
  }

  // ---- weights ----------------------------------------------------------------------------
  function renderWeights() {
    const box = $("weights");
    box.innerHTML = COLUMNS.map((c) => `<div class="weight">
        <label for="k-${c}">${WEIGHT_LABELS[c]}</label>
        <input type="range" id="k-${c}" data-weight="${c}" min="0" max="5" step="0.05">
        <input type="number" id="k-${c}-value" data-weight="${c}" min="0" step="0.05"
               aria-label="${c} weight">
      </div>`).join("")
      + '<div><button type="button" id="weights-reset">reset (paper: all 1)</button></div>'
      + '<p id="weights-message"></p>';
    syncWeightInputs();
    box.addEventListener("input", (e) => {
      const c = e.target.dataset.weight;
      if (!c) return;
      const v = e.target.value === "" ? NaN : Number(e.target.value);
      state.weights[c] = v;
      const other = e.target.type === "range" ? $(`k-${c}-value`) : $(`k-${c}`);
      if (Number.isFinite(v)) other.value = String(v);
      e.target.classList.toggle("invalid", !(Number.isFinite(v) && v >= 0));
      update();
    });
    $("weights-reset").addEventListener("click", () => {
      for (const c of COLUMNS) state.weights[c] = 1;
      syncWeightInputs();
      update();
    });
  }

  function syncWeightInputs() {
    for (const c of COLUMNS) {
      $(`k-${c}`).value = String(state.weights[c]);
      $(`k-${c}-value`).value = String(state.weights[c]);
      $(`k-${c}-value`).classList.remove("invalid");
    }
  }

  function cliHint() {
    const db = data.run.store || "RESULTS.sqlite";
    const w = COLUMNS.map((c) => `${c}=${state.weights[c]}`).join(",");
    $("cli-hint").textContent = `armbox select ${db} --run ${data.run.id} --weights ${w}`;
  }

  // ---- Table 1 ----------------------------------------------------------------------------
  // One entry per column: its key (for sorting), header, tooltip, sort value and cell HTML.
  const column = (key, label, title, value, text, cls = "num") =>
    ({ key, label, title, value, text, cls });
  const measure = (key, label, title, digits) =>
    column(key, label, title, (d) => d[key], (d) => (digits ? fmt(d[key], digits) : d[key]));
  const columns = [
    column("rank", "#", "rank by P (successful designs)", (d) => d.rank, (d) => d.rank ?? "–"),
    column("seq", "seq", "position in the search's test order", (d) => d.seq, (d) => d.seq),
    ...Array.from({ length: data.n_links }, (_, i) => column(
      `L${i + 1}`, `L${i + 1}`, `length of link ${i + 1}, cm`,
      (d) => d.lengths[i], (d) => fmtLength(d.lengths[i]))),
    measure("steps", "S02", "control steps from t0 to t2", 0),
    measure("joint_displacement", "R02", "joint displacement t0..t2, rad (eq. 27)", 2),
    measure("manipulability", "ŵ12", "normalised mean manipulability t1..t2 (eq. 30)", 2),
    measure("dof", "DOF", "degrees of freedom (non-zero links)", 0),
    measure("coar", "COAR02", "mean consumption of available redundancy t0..t2 (eq. 26)", 2),
    measure("P", "P", "selection score, eq. (25); lower is better", 2),
    column("outcome", "outcome", "how the test trajectory ended", (d) => d.outcome,
      (d) => `<span class="dot o-${d.outcome}"></span>${outcomeName(d.outcome)}`, "outcome"),
    column("recorded", "▶", "trajectory recorded (click the row to play it)",
      (d) => (trajectories.has(d.seq) ? 0 : 1),
      (d) => (trajectories.has(d.seq) ? '<span class="rec">▶</span>' : "")),
  ];
  const byKey = new Map(columns.map((c) => [c.key, c]));

  function renderFilters() {
    const n = data.counts;
    $("filters").innerHTML = '<span class="small muted">DOF</span>'
      + dofs.map((d) => `<label><input type="checkbox" data-dof="${d}" checked> ${d}</label>`).join("")
      + '<span class="small muted sep">outcome</span>'
      + `<label><input type="checkbox" id="show-successes" checked> success (${n.successes})</label>`
      + `<label><input type="checkbox" id="show-minor-hits"> minor hit (${n.minor_hits})</label>`
      + '<span id="row-count" class="small muted"></span>';
    $("filters").addEventListener("change", (e) => {
      const box = e.target;
      if (box.dataset.dof) {
        const dof = Number(box.dataset.dof);
        if (box.checked) state.dofs.add(dof); else state.dofs.delete(dof);
      } else if (box.id === "show-successes") {
        state.successes = box.checked;
      } else if (box.id === "show-minor-hits") {
        state.minorHits = box.checked;
      }
      renderTable();
    });
    $("designs-head").innerHTML = columns.map((c) =>
      `<th data-key="${c.key}" title="${esc(c.title)}" class="${c.cls}">${esc(c.label)}</th>`).join("");
    $("designs-head").addEventListener("click", (e) => {
      const th = e.target.closest("th");
      if (!th) return;
      const key = th.dataset.key;
      state.sort = { key, dir: state.sort.key === key ? -state.sort.dir : 1 };
      renderTable();
    });
    $("designs-body").addEventListener("click", (e) => {
      const tr = e.target.closest("tr");
      if (tr) select(Number(tr.dataset.seq));
    });
  }

  // Sort by the chosen column (missing values last either way), ties by test order.
  function compareBy(col, dir) {
    return (a, b) => {
      const x = col.value(a), y = col.value(b);
      if (missing(x) || missing(y)) {
        return missing(x) === missing(y) ? a.seq - b.seq : (missing(x) ? 1 : -1);
      }
      if (x < y) return -dir;
      if (x > y) return dir;
      return a.seq - b.seq;
    };
  }

  function shown(d) {
    const wanted = d.outcome === "success" ? state.successes
      : d.outcome === "minor_hit" && state.minorHits;
    return wanted && state.dofs.has(d.dof);
  }

  function renderTable() {
    const order = compareBy(byKey.get(state.sort.key), state.sort.dir);
    const visible = designs.filter(shown).sort(order);
    $("designs-body").innerHTML = visible.map((d) => {
      const cells = columns.map((c) => `<td class="${c.cls}">${c.text(d)}</td>`).join("");
      const selected = d.seq === state.selected ? ' class="selected"' : "";
      return `<tr data-seq="${d.seq}" data-p="${d.P ?? ""}" data-rank="${d.rank ?? ""}" `
        + `data-coar="${d.coar ?? ""}" data-dof="${d.dof}" data-outcome="${d.outcome}"${selected}>`
        + `${cells}</tr>`;
    }).join("");
    for (const th of $("designs-head").children) {
      const sorted = th.dataset.key === state.sort.key;
      const dir = state.sort.dir > 0 ? "ascending" : "descending";
      th.setAttribute("aria-sort", sorted ? dir : "none");
    }
    $("row-count").textContent = `${visible.length} of ${designs.length} shown`;
    let note = "";
    if (successes.length === 0) note = "This run has no successful design: there is nothing to rank.";
    else if (state.minorHits) {
      note = "Minor hits completed the trajectory with a link touching the enclosure; eq. (25) "
        + "ranks the successful designs only, so they have no P.";
    }
    $("table-note").textContent = note;
  }

  function update() {
    rescore();
    cliHint();
    renderTable();
    if (state.selected !== null) renderCaption();
  }

  // ---- trajectory player --------------------------------------------------------------------
  // Scene points (x, y) in cm are drawn at (x, -y): the SVG's y points down (scene_svg.py).
  const sceneSvg = $("scene");
  const unit = Number(sceneSvg.dataset.unit) || 5; // cm: a pole's radius
  const armLayer = $("arm");
  let player = null; // the selected design's drawing and recording

  const pts = (frame) => {
    const out = [];
    for (let i = 0; i < frame.length; i += 2) out.push(`${frame[i]},${-frame[i + 1]}`);
    return out.join(" ");
  };
  const endEffector = (frame) => [frame[frame.length - 2], -frame[frame.length - 1]];
  const eePath = (frames, upto) => frames.slice(0, upto + 1).map((f) => endEffector(f).join(",")).join(" ");

  // t0, t1, t2 as {name, step}; milestones at the same step share one mark ("t1/t2").
  function milestones(t) {
    const m = [];
    for (const [name, step] of [["t0", t.t0], ["t1", t.t1], ["t2", t.t2]]) {
      if (missing(step)) continue;
      const same = m.find((x) => x.step === step);
      if (same) same.name += "/" + name; else m.push({ name, step });
    }
    return m;
  }

  // Where a milestone's label goes: up and right, or away from a pole it would cover.
  const poles = [...sceneSvg.querySelectorAll(".pole circle")]
    .map((c) => [Number(c.getAttribute("cx")), Number(c.getAttribute("cy"))]);
  function labelOffset(x, y) {
    const near = poles.find(([px, py]) => Math.hypot(px - x, py - y) < 3 * unit);
    if (!near) return [0.7 * unit, -0.7 * unit];
    return [x >= near[0] ? 0.7 * unit : -0.7 * unit, y >= near[1] ? 1.6 * unit : -0.9 * unit];
  }

  function select(seq) {
    state.selected = seq;
    renderTable();
    renderCaption();
    stop();
    armLayer.replaceChildren();
    $("coar-plot").replaceChildren();
    const t = trajectories.get(seq);
    player = null;
    $("player").toggleAttribute("hidden", !t);
    $("coar-plot").toggleAttribute("hidden", !t); // an <svg>: no .hidden property
    if (!t) return;
    const T = t.frames.length - 1, n = t.frames[0].length / 2;
    svg("polyline", { class: "start-pose", points: pts(t.frames[0]) }, armLayer);
    svg("polyline", { class: "ee-path", points: eePath(t.frames, T) }, armLayer);
    const done = svg("polyline", { class: "ee-done" }, armLayer);
    const marks = milestones(t).map((m) => {
      const g = svg("g", { class: "milestone" }, armLayer);
      const [x, y] = endEffector(t.frames[Math.min(m.step, T)]);
      const [dx, dy] = labelOffset(x, y);
      svg("circle", { cx: x, cy: y, r: 0.45 * unit }, g);
      const anchor = dx < 0 ? "end" : "start";
      svg("text", { x: x + dx, y: y + dy, "font-size": 1.5 * unit, "text-anchor": anchor }, g, m.name);
      return { ...m, el: g };
    });
    const links = svg("polyline", { class: "arm-links", points: pts(t.frames[0]) }, armLayer);
    const joints = [];
    for (let i = 1; i < n; i++) {
      // obstacle-avoidance points: the joints from the third on (paper section 2)
      const kind = i === n - 1 ? "joint ee" : i >= 2 ? "joint oa" : "joint";
      joints.push(svg("circle", { class: kind, r: (i === n - 1 ? 0.5 : 0.4) * unit }, armLayer));
    }
    player = { traj: t, T, links, joints, done, marks, plot: drawCoarPlot(t) };
    $("scrub").max = String(T);
    showFrame(0);
  }

  function renderCaption() {
    const d = designs.find((x) => x.seq === state.selected);
    if (!d) return;
    const t = trajectories.get(d.seq);
    let text = `seq ${d.seq} · ${d.lengths.map(fmtLength).join(", ")} cm · DOF ${d.dof} · `
      + `S02 ${d.steps} · COAR02 ${fmt(d.coar, 2)}`;
    if (d.P !== null) text += ` · P ${fmt(d.P, 2)} (#${d.rank})`;
    if (!t) {
      text += ` — no trajectory recorded: only the best ${data.trajectories.length} by P are `
        + "(armbox report --top K).";
    } else if (!t.matches) {
      text += ` — note: the re-run ended as ${t.outcome}, the store says ${d.outcome}.`;
    }
    if (t && t.takeaways) text += " · " + takeawaysText(t.takeaways);
    $("caption").textContent = text;
  }

  // What an engineer takes away (armbox export --format takeaways has the full table).
  function takeawaysText(k) {
    const list = (xs, digits) => xs.map((x) => fmt(x, digits)).join(", ");
    let text = `joint ranges ${list(k.joint_range_deg, 0)}° · peak speeds `
      + (k.peak_speed_deg_per_s ? `${list(k.peak_speed_deg_per_s, 0)}°/s`
        : `${list(k.peak_speed_deg_per_step, 1)}°/step`)
      + ` · least wall gap ${fmt(k.wall_clearance_cm, 1)} cm`;
    if (k.link_clearance_cm !== null) text += ` · least link gap ${fmt(k.link_clearance_cm, 1)} cm`;
    if (k.peak_torque_nm) text += ` · peak static torques ${list(k.peak_torque_nm, 2)} N·m`;
    return text;
  }

  function showFrame(f) {
    if (!player) return;
    const { traj, T, plot } = player;
    f = Math.max(0, Math.min(T, Math.round(f)));
    state.frame = f;
    const frame = traj.frames[f];
    player.links.setAttribute("points", pts(frame));
    player.joints.forEach((c, i) => {
      c.setAttribute("cx", frame[2 * (i + 1)]);
      c.setAttribute("cy", -frame[2 * (i + 1) + 1]);
    });
    player.done.setAttribute("points", eePath(traj.frames, f));
    for (const m of [...player.marks, ...plot.marks]) m.el.classList.toggle("passed", f >= m.step);
    plot.cursor.setAttribute("x1", plot.x(f));
    plot.cursor.setAttribute("x2", plot.x(f));
    const c = f > 0 ? traj.coar[f - 1] : null; // coar[s] belongs to step s, which ends in frame s+1
    if (!missing(c)) {
      plot.dot.setAttribute("cx", plot.x(f));
      plot.dot.setAttribute("cy", plot.y(c));
    }
    plot.dot.setAttribute("visibility", missing(c) ? "hidden" : "visible");
    $("scrub").value = String(f);
    const past = (t) => !missing(t) && f >= t;
    const phase = past(traj.t2) ? "task done" : past(traj.t1) ? "target workspace"
      : past(traj.t0) ? "in the enclosure" : "approaching";
    $("frame-label").textContent = `step ${f}/${T} · COAR ${fmt(c, 2)} · ${phase}`;
    $("frame-label").dataset.frame = String(f);
  }

  // 1, 2 or 5 times a power of ten, at least x.
  function niceStep(x) {
    const p = 10 ** Math.floor(Math.log10(x));
    return [1, 2, 5, 10].map((m) => m * p).find((s) => s >= x);
  }

  // COAR per step (eq. 22), as armbox_gym.render.coar.plot_coar draws it (paper Fig. 10b):
  // t0..t1 shaded grey, t1..t2 green, the mean COAR02 dotted, t0/t1/t2 dashed, crashes red.
  function drawCoarPlot(t) {
    const plot = $("coar-plot");
    const W = 640, H = 200, L = 40, R = 10, TOP = 16, B = 28;
    const end = t.coar.length, T = Math.max(end, 1);
    const finite = t.coar.filter((c) => !missing(c));
    const ymax = Math.max(1, 1.08 * finite.reduce((m, c) => Math.max(m, c), 0));
    const x = (s) => L + (W - L - R) * s / T;
    const y = (c) => H - B - (H - B - TOP) * c / ymax;
    const band = (from, to, cls) =>
      svg("rect", { class: cls, x: x(from), y: TOP, width: x(to) - x(from), height: H - B - TOP }, plot);
    const vline = (s, cls, parent = plot) =>
      svg("line", { class: cls, x1: x(s), x2: x(s), y1: TOP, y2: H - B }, parent);
    if (!missing(t.t0)) band(t.t0, t.t1 ?? end, "span-enclosure");
    if (!missing(t.t1)) band(t.t1, t.t2 ?? end, "span-target");
    svg("polyline", { class: "axis", points: `${L},${TOP} ${L},${H - B} ${W - R},${H - B}` }, plot);
    const tick = niceStep(ymax / 4);
    for (let v = 0; v <= ymax + 1e-9; v += tick) {
      svg("line", { class: "grid", x1: L, x2: W - R, y1: y(v), y2: y(v) }, plot);
      svg("text", { x: L - 4, y: y(v) + 4, "text-anchor": "end" }, plot, String(+v.toFixed(2)));
    }
    for (const s of [0, Math.round(T / 2), T]) {
      svg("text", { x: x(s), y: H - B + 14, "text-anchor": "middle" }, plot, String(s));
    }
    svg("text", { x: W - R, y: H - 2, "text-anchor": "end" }, plot, "step");
    svg("text", { x: L, y: 11 }, plot, "COAR per step (eq. 22)");
    const curve = t.coar.map((c, i) => (missing(c) ? null : `${x(i + 1)},${y(c)}`)).filter(Boolean);
    svg("polyline", { class: "curve", points: curve.join(" ") }, plot);
    if (!missing(t.coar02)) {
      svg("line", { class: "mean", x1: L, x2: W - R, y1: y(t.coar02), y2: y(t.coar02) }, plot);
      const label = `mean COAR02 = ${t.coar02.toFixed(2)}`;
      svg("text", { x: W - R - 2, y: y(t.coar02) - 4, "text-anchor": "end" }, plot, label);
    }
    for (const [s] of t.events) vline(s, "crash");
    const marks = milestones(t).map((m) => {
      const g = svg("g", { class: "milestone" }, plot);
      vline(m.step, "", g);
      const right = m.step > 0.9 * T;
      const at = { x: x(m.step) + (right ? -3 : 3), y: TOP + 10, "text-anchor": right ? "end" : "start" };
      svg("text", at, g, m.name);
      return { ...m, el: g };
    });
    const cursor = svg("line", { class: "cursor", y1: TOP, y2: H - B }, plot);
    const dot = svg("circle", { class: "now", r: 3.5 }, plot);
    return { x, y, cursor, dot, marks };
  }

  let last = null, carry = 0;
  function tick(now) {
    if (!state.playing || !player) return;
    if (last !== null) carry += ((now - last) / 1000) * FPS * state.speed;
    last = now;
    const steps = Math.floor(carry);
    carry -= steps;
    if (steps > 0) showFrame(state.frame + steps);
    if (state.frame >= player.T) { stop(); return; }
    requestAnimationFrame(tick);
  }
  function play() {
    if (!player) return;
    if (state.frame >= player.T) showFrame(0);
    state.playing = true;
    last = null;
    carry = 0;
    $("play").innerHTML = "&#10074;&#10074;";
    requestAnimationFrame(tick);
  }
  function stop() {
    state.playing = false;
    $("play").innerHTML = "&#9654;";
  }

  function bindPlayer() {
    $("play").addEventListener("click", () => (state.playing ? stop() : play()));
    $("scrub").addEventListener("input", (e) => { stop(); showFrame(Number(e.target.value)); });
    $("speed").addEventListener("change", (e) => { state.speed = Number(e.target.value); });
    document.addEventListener("keydown", (e) => {
      // Controls handle their own keys (a focused button clicks on space by itself).
      if (!player || e.target.matches("input, select, textarea, button")) return;
      if (e.key === " ") {
        e.preventDefault();
        if (state.playing) stop(); else play();
      } else if (e.key === "ArrowRight" || e.key === "ArrowLeft") {
        stop();
        showFrame(state.frame + (e.key === "ArrowRight" ? 1 : -1));
      }
    });
  }

  // ---- history, settings, versions ----------------------------------------------------------
  function renderHistory() {
    const gens = data.history, chart = $("history-chart"), outcomes = data.outcomes;
    const W = 640, H = 190, L = 44, B = 30, TOP = 22;
    chart.setAttribute("viewBox", `0 0 ${W} ${H}`);
    const most = Math.max(1, ...gens.map((g) => g.tested));
    const bw = (W - L - 10) / Math.max(gens.length, 1);
    gens.forEach((g, i) => {
      let y0 = H - B;
      for (const o of outcomes) {
        const n = g.outcomes[o] || 0;
        if (!n) continue;
        const h = (H - B - TOP) * n / most;
        const bar = { class: `o-${o}`, x: L + (i + 0.12) * bw, y: y0 - h, width: 0.76 * bw, height: h };
        svg("title", {}, svg("rect", bar, chart), `generation ${g.generation}: ${n} ${outcomeName(o)}`);
        y0 -= h;
      }
      const at = { x: L + (i + 0.5) * bw, y: H - B + 14, "text-anchor": "middle" };
      svg("text", at, chart, String(g.generation));
    });
    svg("text", { x: L - 4, y: TOP + 4, "text-anchor": "end" }, chart, String(most));
    svg("text", { x: L - 4, y: H - B, "text-anchor": "end" }, chart, "0");
    svg("text", { x: L + (W - L) / 2, y: H - 2, "text-anchor": "middle" }, chart, "generation");
    let lx = L;
    for (const o of outcomes) {
      svg("rect", { class: `o-${o}`, x: lx, y: 4, width: 10, height: 10 }, chart);
      svg("text", { x: lx + 14, y: 13 }, chart, outcomeName(o));
      lx += 24 + 7 * o.length;
    }
    const head = ["generation", "tested", ...outcomes.map(outcomeName)];
    const body = gens.map((g) => `<tr><td>${g.generation}</td><td>${g.tested}</td>`
      + outcomes.map((o) => `<td>${g.outcomes[o] || 0}</td>`).join("") + "</tr>");
    const headRow = head.map((h) => `<th>${h}</th>`).join("");
    $("history-table").innerHTML = `<thead><tr>${headRow}</tr></thead><tbody>${body.join("")}</tbody>`;
  }

  function renderAbout() {
    const run = data.run;
    const rows = [
      ["scene", data.scene.name], ["run", run.id], ["store", run.store ?? "in memory"],
      ["started", run.created ?? "–"], ["finished", run.finished_at ?? (run.finished ? "yes" : "no")],
      ["scene sha256", run.scene_hash ?? "–"], ["made by armbox", run.armbox_version ?? "–"],
      ...Object.entries(data.settings).map(([k, v]) => [k, JSON.stringify(v)]),
      ["trajectories recorded", `best ${data.trajectories.length} by P (top ${data.top})`],
    ];
    if (data.counts.skipped) {
      rows.push(["skipped for min_link_length", `${data.counts.skipped} designs (not evaluated)`]);
    }
    const table = (pairs) => pairs
      .map(([k, v]) => `<tr><th>${esc(k)}</th><td><code>${esc(v)}</code></td></tr>`).join("");
    $("settings-table").innerHTML = table(rows);
    $("versions-table").innerHTML = table(Object.entries(data.versions));
  }

  renderHeader();
  renderWeights();
  renderFilters();
  bindPlayer();
  renderHistory();
  renderAbout();
  update();
  const best = successes.find((d) => d.rank === 1);
  if (best && trajectories.has(best.seq)) select(best.seq);
  window.armboxReport = { performanceScores, data }; // for a console or a test
}());
