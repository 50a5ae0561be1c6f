// armbox search report: Table 1, the weights of eq. (25) and the animated test trajectories.
// Vanilla JS, no network. The data is the JSON in #armbox-data (agents/report/payload.py).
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

  // ---- eq. (25), exactly as armbox_gym.core.metrics.performance_scores -----------------------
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
      if (!Number.isFinite(w[c])) return `weight ${c} must be a number`;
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
    [...successes].sort((a, b) => a.P - b.P || a.seq - b.seq).forEach((d, i) => { d.rank = i + 1; });
  }

  // ---- formatting -------------------------------------------------------------------------
  const fmt = (x, digits) => (x === null || x === undefined || Number.isNaN(x) ? "–" : x.toFixed(digits));
  const fmtLength = (x) => (x === undefined ? "" : String(+x.toFixed(2)));
  const esc = (s) => String(s).replace(/[&<>"]/g, (ch) => ({ "&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;" })[ch]);
  const designText = (d) => d.lengths.map(fmtLength).join(", ");
  function svg(tag, attrs, parent) {
    const el = document.createElementNS(SVG_NS, tag);
    for (const [k, v] of Object.entries(attrs || {})) el.setAttribute(k, v);
    if (parent) parent.appendChild(el);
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
      + `(armbox report --top K records more).`;
  }

  // ---- weights ----------------------------------------------------------------------------
  function renderWeights() {
    const box = $("weights");
    for (const c of COLUMNS) {
      const row = document.createElement("div");
      row.className = "weight";
      row.innerHTML = `<label for="k-${c}">${WEIGHT_LABELS[c]}</label>`
        + `<input type="range" id="k-${c}" data-weight="${c}" min="0" max="5" step="0.05">`
        + `<input type="number" id="k-${c}-value" data-weight="${c}" min="0" step="0.05" aria-label="${c} weight">`;
      box.appendChild(row);
    }
    const tools = document.createElement("div");
    tools.innerHTML = '<button type="button" id="weights-reset">reset (paper: all 1)</button>';
    box.appendChild(tools);
    const msg = document.createElement("p");
    msg.id = "weights-message";
    box.appendChild(msg);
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
  const nLinks = data.n_links;
  const columns = [
    { key: "rank", label: "#", title: "rank by P (successful designs)", value: (d) => d.rank, text: (d) => (d.rank ?? "–") },
    { key: "seq", label: "seq", title: "position in the search's test order", value: (d) => d.seq, text: (d) => d.seq },
    ...Array.from({ length: nLinks }, (_, i) => ({
      key: `L${i + 1}`, label: `L${i + 1}`, title: `length of link ${i + 1}, cm`,
      value: (d) => d.lengths[i], text: (d) => fmtLength(d.lengths[i]),
    })),
    { key: "steps", label: "S02", title: "control steps from t0 to t2", value: (d) => d.steps, text: (d) => d.steps },
    { key: "joint_displacement", label: "R02", title: "joint displacement t0..t2, rad (eq. 27)", value: (d) => d.joint_displacement, text: (d) => fmt(d.joint_displacement, 2) },
    { key: "manipulability", label: "ŵ12", title: "normalised mean manipulability t1..t2 (eq. 30)", value: (d) => d.manipulability, text: (d) => fmt(d.manipulability, 2) },
    { key: "dof", label: "DOF", title: "degrees of freedom (non-zero links)", value: (d) => d.dof, text: (d) => d.dof },
    { key: "coar", label: "COAR02", title: "mean consumption of available redundancy t0..t2 (eq. 26)", value: (d) => d.coar, text: (d) => fmt(d.coar, 2) },
    { key: "P", label: "P", title: "selection score, eq. (25); lower is better", value: (d) => d.P, text: (d) => fmt(d.P, 2) },
    { key: "outcome", label: "outcome", title: "how the test trajectory ended", value: (d) => d.outcome, text: (d) => `<span class="dot" style="background:${data.palette.outcomes[d.outcome]}"></span>${d.outcome.replace("_", " ")}`, cls: "outcome" },
    { key: "recorded", label: "▶", title: "trajectory recorded (click the row to play it)", value: (d) => (trajectories.has(d.seq) ? 0 : 1), text: (d) => (trajectories.has(d.seq) ? '<span class="rec">▶</span>' : "") },
  ];
  const byKey = new Map(columns.map((c) => [c.key, c]));

  function renderFilters() {
    const box = $("filters");
    box.innerHTML = '<span class="small muted">DOF</span>'
      + dofs.map((n) => `<label><input type="checkbox" data-dof="${n}" checked> ${n}</label>`).join("")
      + '<span class="small muted sep">outcome</span>'
      + `<label><input type="checkbox" id="show-successes" checked> success (${data.counts.successes})</label>`
      + `<label><input type="checkbox" id="show-minor-hits"> minor hit (${data.counts.minor_hits})</label>`
      + '<span id="row-count" class="small muted"></span>';
    box.addEventListener("change", (e) => {
      if (e.target.dataset.dof) {
        const n = Number(e.target.dataset.dof);
        if (e.target.checked) state.dofs.add(n); else state.dofs.delete(n);
      } else if (e.target.id === "show-successes") {
        state.successes = e.target.checked;
      } else if (e.target.id === "show-minor-hits") {
        state.minorHits = e.target.checked;
      }
      renderTable();
    });
    $("designs-head").innerHTML = columns.map((c) =>
      `<th data-key="${c.key}" title="${esc(c.title)}" class="${c.cls || ""}">${esc(c.label)}</th>`).join("");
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
      const xn = x === null || x === undefined, yn = y === null || y === undefined;
      if (xn || yn) return xn === yn ? a.seq - b.seq : (xn ? 1 : -1);
      if (x < y) return -dir;
      if (x > y) return dir;
      return a.seq - b.seq;
    };
  }

  function renderTable() {
    const visible = designs.filter((d) => state.dofs.has(d.dof)
      && ((state.successes && d.outcome === "success") || (state.minorHits && d.outcome === "minor_hit")));
    const col = byKey.get(state.sort.key);
    visible.sort(compareBy(col, state.sort.dir));
    $("designs-body").innerHTML = visible.map((d) => {
      const cells = columns.map((c) => `<td class="${c.cls || "num"}">${c.text(d)}</td>`).join("");
      const sel = d.seq === state.selected ? ' class="selected"' : "";
      return `<tr data-seq="${d.seq}" data-p="${d.P ?? ""}" data-rank="${d.rank ?? ""}" `
        + `data-coar="${d.coar ?? ""}" data-dof="${d.dof}" data-outcome="${d.outcome}"${sel}>${cells}</tr>`;
    }).join("");
    for (const th of $("designs-head").children) {
      th.setAttribute("aria-sort", th.dataset.key === state.sort.key
        ? (state.sort.dir > 0 ? "ascending" : "descending") : "none");
    }
    $("row-count").textContent = `${visible.length} of ${designs.length} shown`;
    $("table-note").textContent = successes.length === 0
      ? "This run has no successful design: there is nothing to rank."
      : state.minorHits
        ? "Minor hits completed the trajectory with a link touching the enclosure; eq. (25) ranks the successful designs only, so they have no P."
        : "";
  }

  function update() {
    rescore();
    cliHint();
    renderTable();
    if (state.selected !== null) renderCaption();
  }

  // ---- trajectory player --------------------------------------------------------------------
  const sceneSvg = $("scene");
  const unit = Number(sceneSvg.dataset.unit) || 5; // cm: a pole's radius
  const armLayer = $("arm");
  let player = null; // the selected design's drawing: {traj, links, joints, done, milestones}

  const pts = (frame) => {
    const out = [];
    for (let i = 0; i < frame.length; i += 2) out.push(`${frame[i]},${-frame[i + 1]}`);
    return out.join(" ");
  };
  const eePath = (frames, upto) => frames.slice(0, upto + 1).map((f) => `${f[f.length - 2]},${-f[f.length - 1]}`).join(" ");

  function milestones(t) {
    const m = [];
    for (const [name, step] of [["t0", t.t0], ["t1", t.t1], ["t2", t.t2]]) {
      if (step === null || step === undefined) continue;
      const same = m.find((x) => x.step === step);
      if (same) same.name += "/" + name; else m.push({ name, step });
    }
    return m;
  }

  // Where a milestone's label goes: up and right, or away from a pole it would cover.
  const poles = [...sceneSvg.querySelectorAll(".pole circle")].map((c) => [Number(c.getAttribute("cx")), Number(c.getAttribute("cy"))]);
  function labelOffset(x, y) {
    const near = poles.filter(([px, py]) => Math.hypot(px - x, py - y) < 3 * unit);
    if (near.length === 0) return [0.7 * unit, -0.7 * unit];
    const [px, py] = near[0];
    return [x >= px ? 0.7 * unit : -0.7 * unit, y >= py ? 1.6 * unit : -0.9 * unit];
  }

  function select(seq) {
    state.selected = seq;
    renderTable();
    renderCaption();
    const t = trajectories.get(seq);
    stop();
    armLayer.replaceChildren();
    $("coar-plot").replaceChildren();
    player = null;
    $("player").toggleAttribute("hidden", !t);
    $("coar-plot").toggleAttribute("hidden", !t); // an <svg>: no .hidden property
    if (!t) return;
    const p = data.palette, T = t.frames.length - 1, n = t.frames[0].length / 2;
    const thin = { "vector-effect": "non-scaling-stroke", fill: "none" };
    svg("polyline", { ...thin, points: pts(t.frames[0]), stroke: p.arm, "stroke-opacity": 0.25, "stroke-width": 2, "stroke-dasharray": "4 3", class: "start-pose" }, armLayer);
    svg("polyline", { ...thin, points: eePath(t.frames, T), stroke: p.path, "stroke-opacity": 0.3, "stroke-width": 1.2 }, armLayer);
    const done = svg("polyline", { ...thin, stroke: p.path, "stroke-width": 2 }, armLayer);
    const marks = milestones(t).map((m) => {
      const f = t.frames[Math.min(m.step, T)], g = svg("g", { class: "milestone" }, armLayer);
      const x = f[f.length - 2], y = -f[f.length - 1];
      svg("circle", { cx: x, cy: y, r: 0.45 * unit, fill: p.path, stroke: p.white, "stroke-width": 1, "vector-effect": "non-scaling-stroke" }, g);
      const [dx, dy] = labelOffset(x, y);
      const label = svg("text", { x: x + dx, y: y + dy, "font-size": 1.5 * unit, fill: p.path, "font-weight": "bold", class: "halo", "text-anchor": dx < 0 ? "end" : "start" }, g);
      label.textContent = m.name;
      return { ...m, el: g };
    });
    const links = svg("polyline", { points: pts(t.frames[0]), fill: "none", stroke: p.arm, "stroke-width": 5, "stroke-linecap": "round", "stroke-linejoin": "round", "vector-effect": "non-scaling-stroke", class: "arm-links" }, armLayer);
    const joints = [];
    for (let i = 1; i < n; i++) {
      const oa = i >= 2 && i < n - 1; // obstacle-avoidance points: the joints from the third on
      joints.push(svg("circle", { r: (i === n - 1 ? 0.5 : 0.4) * unit, fill: oa ? p.oa_point : (i === n - 1 ? p.wall : p.white), stroke: p.wall, "stroke-width": 1, "vector-effect": "non-scaling-stroke" }, armLayer));
    }
    player = { traj: t, T, links, joints, done, marks, plot: drawCoarPlot(t) };
    $("scrub").max = String(T);
    showFrame(0);
  }

  function renderCaption() {
    const d = designs.find((x) => x.seq === state.selected);
    if (!d) return;
    const t = trajectories.get(d.seq);
    let text = `seq ${d.seq} · ${designText(d)} cm · DOF ${d.dof} · S02 ${d.steps} · COAR02 ${fmt(d.coar, 2)}`;
    if (d.P !== null) text += ` · P ${fmt(d.P, 2)} (#${d.rank})`;
    if (!t) text += ` — no trajectory recorded: only the best ${data.trajectories.length} by P are (armbox report --top K).`;
    else if (!t.matches) text += ` — note: re-run ended as ${t.outcome}, the store says ${d.outcome}.`;
    $("caption").textContent = text;
  }

  function showFrame(f) {
    if (!player) return;
    const { traj, T } = player;
    f = Math.max(0, Math.min(T, Math.round(f)));
    state.frame = f;
    const frame = traj.frames[f];
    player.links.setAttribute("points", pts(frame));
    player.joints.forEach((c, i) => {
      c.setAttribute("cx", frame[2 * (i + 1)]);
      c.setAttribute("cy", -frame[2 * (i + 1) + 1]);
    });
    player.done.setAttribute("points", eePath(traj.frames, f));
    for (const m of player.marks) m.el.classList.toggle("passed", f >= m.step);
    for (const m of player.plot.marks) m.el.classList.toggle("passed", f >= m.step);
    const x = player.plot.x(f);
    player.plot.cursor.setAttribute("x1", x);
    player.plot.cursor.setAttribute("x2", x);
    const c = f > 0 ? traj.coar[f - 1] : null;
    if (c !== null && c !== undefined) {
      player.plot.dot.setAttribute("cx", x);
      player.plot.dot.setAttribute("cy", player.plot.y(c));
    }
    player.plot.dot.setAttribute("visibility", c === null || c === undefined ? "hidden" : "visible");
    $("scrub").value = String(f);
    const phase = traj.t2 !== null && f >= traj.t2 ? "task done"
      : traj.t1 !== null && f >= traj.t1 ? "target workspace"
        : traj.t0 !== null && f >= traj.t0 ? "in the enclosure" : "approaching";
    $("frame-label").textContent = `step ${f}/${T} · COAR ${fmt(c, 2)} · ${phase}`;
    $("frame-label").dataset.frame = String(f);
  }

  // 1, 2 or 5 times a power of ten, at least x.
  function niceStep(x) {
    const p = 10 ** Math.floor(Math.log10(x));
    return [1, 2, 5, 10].map((m) => m * p).find((s) => s >= x);
  }

  // COAR per step (eq. 22), as armbox_gym.render.coar.plot_coar draws it (paper Fig. 10b).
  function drawCoarPlot(t) {
    const plot = $("coar-plot"), p = data.palette;
    const W = 640, H = 200, L = 40, R = 10, TOP = 16, B = 28;
    const T = Math.max(t.coar.length, 1);
    const finite = t.coar.filter((c) => c !== null);
    const ymax = Math.max(1, 1.08 * Math.max(0, ...finite));
    const x = (s) => L + (W - L - R) * s / T;
    const y = (c) => H - B - (H - B - TOP) * c / ymax;
    const end = t.coar.length;
    if (t.t0 !== null) svg("rect", { x: x(t.t0), y: TOP, width: x(t.t1 ?? end) - x(t.t0), height: H - B - TOP, fill: p.span, "fill-opacity": 0.15 }, plot);
    if (t.t1 !== null) svg("rect", { x: x(t.t1), y: TOP, width: x(t.t2 ?? end) - x(t.t1), height: H - B - TOP, fill: p.target, "fill-opacity": 0.12 }, plot);
    svg("line", { x1: L, y1: H - B, x2: W - R, y2: H - B, stroke: "#999" }, plot);
    svg("line", { x1: L, y1: TOP, x2: L, y2: H - B, stroke: "#999" }, plot);
    const tick = niceStep(ymax / 4);
    for (let v = 0; v <= ymax + 1e-9; v += tick) {
      svg("line", { x1: L, x2: W - R, y1: y(v), y2: y(v), stroke: "#000", "stroke-opacity": 0.07 }, plot);
      svg("text", { x: L - 4, y: y(v) + 4, "text-anchor": "end" }, plot).textContent = String(+v.toFixed(2));
    }
    for (const s of [0, Math.round(T / 2), T]) {
      svg("text", { x: x(s), y: H - B + 14, "text-anchor": "middle" }, plot).textContent = String(s);
    }
    svg("text", { x: W - R, y: H - 2, "text-anchor": "end" }, plot).textContent = "step";
    svg("text", { x: L, y: 11 }, plot).textContent = "COAR per step (eq. 22)";
    const line = t.coar.map((c, i) => (c === null ? null : `${x(i + 1)},${y(c)}`)).filter(Boolean).join(" ");
    svg("polyline", { points: line, fill: "none", stroke: p.arm, "stroke-width": 1.5 }, plot);
    if (t.coar02 !== null) {
      svg("line", { x1: L, x2: W - R, y1: y(t.coar02), y2: y(t.coar02), stroke: p.mean_line, "stroke-dasharray": "2 3" }, plot);
      svg("text", { x: W - R - 2, y: y(t.coar02) - 4, "text-anchor": "end" }, plot).textContent = `mean COAR02 = ${t.coar02.toFixed(2)}`;
    }
    for (const [s] of t.events) svg("line", { x1: x(s), x2: x(s), y1: TOP, y2: H - B, stroke: p.outcomes.crash, "stroke-width": 1.5 }, plot);
    const marks = milestones(t).map((m) => {
      const g = svg("g", { class: "milestone" }, plot);
      svg("line", { x1: x(m.step), x2: x(m.step), y1: TOP, y2: H - B, stroke: p.path, "stroke-dasharray": "4 3" }, g);
      const right = m.step > 0.9 * T;
      svg("text", { x: x(m.step) + (right ? -3 : 3), y: TOP + 10, "text-anchor": right ? "end" : "start" }, g).textContent = m.name;
      return { ...m, el: g };
    });
    const cursor = svg("line", { y1: TOP, y2: H - B, stroke: p.wall, "stroke-width": 1 }, plot);
    const dot = svg("circle", { r: 3.5, fill: p.arm, stroke: p.white }, plot);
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
    last = null; carry = 0;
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
      if (e.key === " ") { e.preventDefault(); state.playing ? stop() : play(); }
      else if (e.key === "ArrowRight") { stop(); showFrame(state.frame + 1); }
      else if (e.key === "ArrowLeft") { stop(); showFrame(state.frame - 1); }
    });
  }

  // ---- history, settings, versions ----------------------------------------------------------
  function renderHistory() {
    const gens = data.history, chart = $("history-chart"), p = data.palette;
    const outcomes = Object.keys(p.outcomes);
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
        svg("rect", { x: L + i * bw + 0.12 * bw, y: y0 - h, width: 0.76 * bw, height: h, fill: p.outcomes[o] }, chart)
          .appendChild(document.createElementNS(SVG_NS, "title")).textContent = `generation ${g.generation}: ${n} ${o.replace("_", " ")}`;
        y0 -= h;
      }
      svg("text", { x: L + (i + 0.5) * bw, y: H - B + 14, "text-anchor": "middle" }, chart).textContent = String(g.generation);
    });
    svg("text", { x: L - 4, y: TOP + 4, "text-anchor": "end" }, chart).textContent = String(most);
    svg("text", { x: L - 4, y: H - B, "text-anchor": "end" }, chart).textContent = "0";
    svg("text", { x: L + (W - L) / 2, y: H - 2, "text-anchor": "middle" }, chart).textContent = "generation";
    let lx = L;
    for (const o of outcomes) {
      svg("rect", { x: lx, y: 4, width: 10, height: 10, fill: p.outcomes[o] }, chart);
      const label = svg("text", { x: lx + 14, y: 13 }, chart);
      label.textContent = o.replace("_", " ");
      lx += 24 + 7 * o.length;
    }
    const head = ["generation", "tested", ...outcomes.map((o) => o.replace("_", " "))];
    $("history-table").innerHTML = `<thead><tr>${head.map((h) => `<th>${h}</th>`).join("")}</tr></thead><tbody>`
      + gens.map((g) => `<tr><td>${g.generation}</td><td>${g.tested}</td>`
        + outcomes.map((o) => `<td>${g.outcomes[o] || 0}</td>`).join("") + "</tr>").join("")
      + "</tbody>";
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
    const table = (pairs) => pairs.map(([k, v]) => `<tr><th>${esc(k)}</th><td><code>${esc(v)}</code></td></tr>`).join("");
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
  const first = [...successes].sort((a, b) => (a.rank ?? Infinity) - (b.rank ?? Infinity))[0];
  if (first && trajectories.has(first.seq)) select(first.seq);
  window.armboxReport = { performanceScores, data }; // for a console or a test
}());
