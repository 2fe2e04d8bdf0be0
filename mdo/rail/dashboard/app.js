// railmdo study dashboard: polls the read-only JSON of `railmdo serve` and draws it with
// plotly (served from the installed plotly wheel). Text from the data is always set with
// textContent, never parsed as HTML.
"use strict";

const params = new URLSearchParams(location.search);
const INTERVAL = Math.max(200, Number(params.get("interval")) || 2000); // ms while running
const IDLE_INTERVAL = Math.max(INTERVAL, 10000); // ms once nothing runs
const COLOURS = ["#1f77b4", "#2ca02c", "#9467bd", "#ff7f0e", "#17becf", "#8c564b", "#e377c2"];

const designs = new Map(); // hash -> {id, hash, status, feasible, <criterion>: value}
let lastId = 0;
let state = null;
const selected = { a: null, b: null }; // design details by slot

// -- small helpers ---------------------------------------------------------------------------
function el(tag, attrs = {}, children = []) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k === "text") e.textContent = v;
    else if (k === "class") e.className = v;
    else if (k === "style") e.setAttribute("style", v);
    else e.setAttribute(k, v);
  }
  for (const c of children) e.append(c);
  return e;
}

function fmt(v, digits = 5) {
  if (v === null || v === undefined || Number.isNaN(v)) return "–";
  if (typeof v !== "number") return String(v);
  if (v !== 0 && (Math.abs(v) >= 1e6 || Math.abs(v) < 1e-3)) return v.toExponential(digits - 1);
  return String(Number(v.toPrecision(digits)));
}

function fmtTime(s) {
  if (s === null || s === undefined) return "–";
  s = Math.max(0, Math.round(s));
  const h = Math.floor(s / 3600), m = Math.floor((s % 3600) / 60), sec = s % 60;
  const mm = String(m).padStart(h ? 2 : 1, "0"), ss = String(sec).padStart(2, "0");
  return h ? `${h}:${mm}:${ss}` : `${mm}:${ss}`;
}

function pct(v) {
  return v === null || v === undefined ? "–" : `${v >= 0 ? "+" : ""}${v.toFixed(1)} %`;
}

function row(cells, tag = "td") {
  return el("tr", {}, cells.map((c) => (c instanceof Node ? el(tag, {}, [c]) : el(tag, { text: c }))));
}

function criterion(name) {
  return state.study.criteria.find((c) => c.name === name);
}

function axisTitle(name) {
  if (name === "id") return "design (store order)";
  return criterion(name).label;
}

// -- polling ---------------------------------------------------------------------------------
async function getJSON(url) {
  const r = await fetch(url, { cache: "no-store" });
  const data = await r.json();
  if (!r.ok) throw new Error(data.error || `${r.status}`);
  return data;
}

async function poll() {
  let running = true;
  try {
    const [s, d] = await Promise.all([getJSON("/api/state"), getJSON(`/api/designs?since=${lastId}`)]);
    state = s;
    for (const r of d.rows) {
      const entry = {};
      d.columns.forEach((c, i) => (entry[c] = r[i]));
      designs.set(entry.hash, entry);
    }
    lastId = Math.max(lastId, d.last_id);
    render();
    document.getElementById("error").textContent = "";
    running = Boolean(state.owner);
  } catch (err) {
    document.getElementById("error").textContent = `cannot read the study: ${err.message}`;
  }
  setTimeout(poll, running ? INTERVAL : IDLE_INTERVAL);
}

// -- rendering -------------------------------------------------------------------------------
function render() {
  const s = state.study;
  document.getElementById("study-name").textContent = `railmdo study ${s.name}`;
  document.getElementById("study-description").textContent = s.description;
  document.getElementById("study-folder").textContent = s.folder;
  const allDone = state.runs.every((r) => r.status === "finished");
  const status = state.owner ? "running" : allDone ? "finished" : "stopped";
  const badge = document.getElementById("study-status");
  badge.textContent = status;
  // every run done, the study still holding its folder: the report's full analyses
  document.getElementById("phase").textContent =
    state.owner && allDone ? "every run finished; writing the report (full analyses of the nominal and best designs)" : "";
  badge.className = `badge ${status}`;
  badge.title = state.owner || "";
  const c = state.counts;
  document.getElementById("design-count").textContent = String(c.designs);
  document.getElementById("design-breakdown").textContent =
    `${c.ok} ok, ${c.failed} failed, ${c.feasible} feasible, ${c.ep} EP-optimal`;
  document.getElementById("updated").textContent = new Date(state.time * 1000).toLocaleTimeString();
  renderRuns();
  renderConvergence();
  renderScatters();
  renderEpTable();
}

function renderRuns() {
  const body = document.querySelector("#runs tbody");
  body.replaceChildren();
  for (const r of state.runs) {
    const gen = r.generation === null ? "–" : `${r.generation}/${r.generations}`;
    const tr = row([
      r.label,
      r.kind + (r.weights ? ` nu = [${r.weights.join(", ")}]` : ""),
      r.status,
      gen,
      String(r.designs),
      String(r.failures),
      String(r.store_hits),
      fmt(r.best_utility, 6),
      fmtTime(r.elapsed_s),
      r.status === "running" ? fmtTime(r.eta_s) : r.status === "finished" ? "done" : "–",
    ]);
    tr.dataset.run = r.label;
    tr.children[2].className = `status-${r.status}`;
    const reasons = Object.entries(r.failure_reasons || {});
    if (reasons.length) tr.children[5].title = reasons.map(([k, n]) => `${n} x ${k}`).join("\n");
    body.append(tr);
  }
  const box = document.getElementById("failures");
  box.replaceChildren();
  const reasons = Object.entries(state.failures).sort((a, b) => b[1] - a[1]);
  if (!reasons.length) {
    box.append(el("p", { class: "meta", text: "No design has failed." }));
    return;
  }
  box.append(el("h3", { text: "Failures by reason (every stored design)" }));
  box.append(el("ul", {}, reasons.map(([k, n]) => el("li", { text: `${n} x ${k}` }))));
}

let convergenceKey = "";

function renderConvergence() {
  const key = JSON.stringify(state.history);
  if (key === convergenceKey) return;
  convergenceKey = key;
  const byRun = new Map();
  for (const h of state.history) {
    if (!byRun.has(h.run)) byRun.set(h.run, { x: [], y: [] });
    byRun.get(h.run).x.push(h.designs);
    byRun.get(h.run).y.push(h.best_utility);
  }
  const traces = [...byRun.entries()].map(([label, v], i) => ({
    x: v.x, y: v.y, name: label, mode: "lines+markers", type: "scatter",
    line: { color: COLOURS[i % COLOURS.length] }, marker: { size: 5 },
  }));
  Plotly.react("convergence", traces, {
    title: { text: "convergence per run" },
    xaxis: { title: { text: "designs evaluated by the run" } },
    yaxis: { title: { text: "best penalized utility (eq. 17, dimensionless)" } },
    margin: { l: 60, r: 10, t: 40, b: 45 }, uirevision: "keep", legend: { font: { size: 10 } },
  }, { displaylogo: false, responsive: true });
}

function scatterTraces(x, y) {
  const ep = new Set(state.ep);
  const val = (d, k) => (k === "id" ? d.id : d[k]);
  const pick = (list, name, marker, extra = {}) => ({
    x: list.map((d) => val(d, x)), y: list.map((d) => val(d, y)),
    customdata: list.map((d) => d.hash), name, mode: "markers", type: "scatter", marker,
    hovertemplate: `%{customdata}<br>${x}=%{x}<br>${y}=%{y}<extra>${name}</extra>`, ...extra,
  });
  const ok = [...designs.values()].filter((d) => d.status === "ok" && val(d, x) !== null && val(d, y) !== null);
  const traces = [
    pick(ok.filter((d) => d.feasible && !ep.has(d.hash)), `evaluated`, { size: 5, color: "#a8a8a8" }),
    pick(ok.filter((d) => !d.feasible), "infeasible", { size: 6, color: "#e0a060", symbol: "x" }),
    pick(ok.filter((d) => ep.has(d.hash)), `EP-optimal`, { size: 8, color: "#d62728" }),
  ];
  const nominal = designs.get(state.nominal);
  if (nominal) traces.push(pick([nominal], "nominal", { size: 15, color: "black", symbol: "star" }));
  Object.entries(state.bests).forEach(([label, hash], i) => {
    const d = designs.get(hash);
    const run = state.runs.find((r) => r.label === label);
    const name = run && run.status !== "finished" ? `best so far ${label}` : `best ${label}`;
    if (d) traces.push(pick([d], name, {
      size: 13, symbol: "diamond", color: COLOURS[i % COLOURS.length], line: { width: 1, color: "black" },
    }));
  });
  for (const slot of ["a", "b"]) {
    const d = selected[slot] && designs.get(selected[slot].hash);
    if (d) traces.push(pick([d], slot.toUpperCase(), {
      size: 20, color: "rgba(0,0,0,0)", line: { width: 2, color: slot === "a" ? "#000" : "#555" },
    }, { mode: "markers+text", text: [slot.toUpperCase()], textposition: "top right" }));
  }
  return traces;
}

let scatterKey = "";
const ranges = {};

// An axis range that only grows, in steps of a fifth of the data's span: points arriving
// inside it leave the axes (and the marker under the pointer) where they are.
function steadyRange(key, values) {
  const v = values.filter((x) => typeof x === "number" && Number.isFinite(x));
  if (!v.length) return undefined;
  const lo = Math.min(...v), hi = Math.max(...v);
  const r = ranges[key];
  if (r && lo >= r[0] && hi <= r[1]) return r;
  const pad = 0.2 * (hi - lo || Math.abs(hi) || 1);
  ranges[key] = [Math.min(lo - pad, r ? r[0] : Infinity), Math.max(hi + pad, r ? r[1] : -Infinity)];
  return ranges[key];
}

function renderScatters() {
  // redraw only when what is drawn changed (a redraw under the pointer can swallow a click)
  const key = [designs.size, lastId, state.ep.join(), JSON.stringify(state.bests), state.nominal,
    selected.a && selected.a.hash, selected.b && selected.b.hash].join("|");
  if (key === scatterKey) return;
  scatterKey = key;
  const box = document.getElementById("scatters");
  state.study.pairs.forEach(([x, y], i) => {
    let div = document.getElementById(`scatter-${i}`);
    if (!div) {
      div = el("div", { class: "plot scatter", id: `scatter-${i}` });
      box.append(div);
    }
    const yc = criterion(y);
    const traces = scatterTraces(x, y);
    Plotly.react(div, traces, {
      title: { text: `${yc.short} (${yc.unit}) vs ${x === "id" ? "design" : `${criterion(x).short} (${criterion(x).unit})`}` },
      xaxis: { title: { text: axisTitle(x) }, range: steadyRange(`${i}x`, traces.flatMap((t) => t.x)) },
      yaxis: { title: { text: axisTitle(y) }, range: steadyRange(`${i}y`, traces.flatMap((t) => t.y)) },
      margin: { l: 60, r: 10, t: 40, b: 45 }, uirevision: "keep", hovermode: "closest",
      legend: { font: { size: 10 } },
    }, { displaylogo: false, responsive: true });
    if (!div.dataset.bound) {
      div.on("plotly_click", (ev) => {
        const p = ev.points && ev.points[0];
        if (p && p.customdata) select(p.customdata);
      });
      div.dataset.bound = "1";
    }
  });
}

function renderEpTable() {
  const crits = state.study.criteria;
  document.getElementById("ep-count").textContent = String(state.ep.length);
  const head = document.querySelector("#ep-table thead");
  head.replaceChildren(row(["design", ...crits.map((c) => `${c.short} (${c.unit})`)], "th"));
  const body = document.querySelector("#ep-table tbody");
  body.replaceChildren();
  for (const hash of state.ep.slice(0, 300)) {
    const d = designs.get(hash);
    if (!d) continue;
    const tr = row([hash.slice(0, 10), ...crits.map((c) => fmt(d[c.name]))]);
    tr.dataset.hash = hash;
    tr.addEventListener("click", () => select(hash));
    body.append(tr);
  }
}

// -- one design ------------------------------------------------------------------------------
function slot() {
  return document.querySelector('input[name="slot"]:checked').value;
}

async function select(hash) {
  const where = slot();
  try {
    selected[where] = await getJSON(`/api/design/${hash}`);
  } catch (err) {
    document.getElementById("error").textContent = `design ${hash}: ${err.message}`;
    return;
  }
  renderPanel(where);
  renderCompare();
  renderScatters();
}

function bar(position) {
  const b = el("span", { class: "bar", title: position === null ? "" : position.toFixed(3) });
  b.append(el("span", { class: "nom" }));
  if (position !== null) b.append(el("span", { class: "pos", style: `left:${Math.min(100, Math.max(0, 100 * position))}%` }));
  const wrap = el("span", {}, [b, ` ${position === null ? "–" : position.toFixed(2)}`]);
  return wrap;
}

function renderPanel(where) {
  const d = selected[where];
  const panel = document.getElementById(`design-${where}`);
  panel.replaceChildren(el("h3", { text: `Design ${where.toUpperCase()}: ` }, [el("code", { class: "hash", text: d.hash })]));
  const tags = [];
  if (d.nominal) tags.push("nominal");
  if (d.ep_optimal) tags.push("EP-optimal");
  for (const l of d.best_of) tags.push(`best of ${l}`);
  if (d.status !== "ok") tags.push(`failed: ${d.error}`);
  else if (!d.feasible) tags.push("infeasible");
  panel.append(el("p", { class: "tags" }, tags.map((t) => el("span", { text: t }))));

  const ct = el("table", { class: "criteria" });
  ct.append(row(["criterion", "value", "nominal", "change"], "th"));
  for (const c of d.criteria) {
    const tr = row([`${c.short} (${c.unit}, ${c.sense === "max" ? "max" : "min"})`, fmt(c.value), fmt(c.nominal), pct(c.change_pct)]);
    tr.dataset.criterion = c.name;
    if (c.better !== null) tr.children[3].className = c.better ? "better" : "worse";
    ct.append(tr);
  }
  panel.append(el("h3", { text: "Criteria against the nominal design" }), ct);

  const vt = el("table", { class: "variables" });
  vt.append(row(["variable", "unit", "value", "bounds", "position"], "th"));
  for (const v of d.variables) {
    const tr = row([v.name, v.unit, fmt(v.value), `${fmt(v.lower, 4)} – ${fmt(v.upper, 4)}`, bar(v.position)]);
    tr.dataset.variable = v.name;
    tr.title = v.description;
    vt.append(tr);
  }
  panel.append(el("h3", { text: "Design variables (SI units; position 0 at the lower bound, 0.5 nominal, 1 upper)" }), vt);
  const moments = Object.entries(d.moments || {});
  if (moments.length) {
    panel.append(el("p", { class: "meta", text: "principal moments (kg m^2): " + moments.map(([k, v]) => `${k} ${fmt(v)}`).join(", ") }));
  }

  const ot = el("table", { class: "outputs" });
  ot.append(row(["discipline", "output", "value"], "th"));
  for (const [disc, outs] of Object.entries(d.outputs)) {
    for (const [k, v] of Object.entries(outs)) {
      const tr = row([disc, k, fmt(v, 6)]);
      tr.dataset.output = k;
      ot.append(tr);
    }
  }
  panel.append(el("h3", { text: "Discipline outputs" }), ot);
  const a = d.analyses || {};
  if (a.name) {
    const lines = [`full analyses (${a.name}):`];
    if (a.critical_speed !== undefined) lines.push(`V_c from the tracked root locus ${fmt(a.critical_speed)} m/s`);
    if (a.peak_angle_of_attack_mrad) lines.push(`peak |AoA| per wheelset ${a.peak_angle_of_attack_mrad.map((x) => fmt(x, 3)).join(", ")} mrad`);
    if (a.peak_lv) lines.push(`peak |L/V| per wheel ${a.peak_lv.map((x) => fmt(x, 3)).join(", ")}`);
    for (const k of ["stability_error", "curving_error"]) if (a[k]) lines.push(`${k}: ${a[k]}`);
    panel.append(el("p", { class: "meta analyses", text: lines.join("; ") }));
  }
  panel.append(el("p", { class: "meta", text: `status ${d.status}; ${d.calls} discipline calls, ${fmt(d.wall_time, 3)} s on ${d.worker || "?"}; store row ${d.id}` }));
}

function renderCompare() {
  const box = document.getElementById("compare");
  box.replaceChildren();
  const { a, b } = selected;
  if (!a || !b) return;
  const t = el("table", { id: "compare-table" });
  t.append(row(["", "A", "B", "B - A", "B vs A"], "th"));
  const rel = (x, y) => (x && y !== null && x !== null ? pct((100 * (y - x)) / Math.abs(x)) : "–");
  a.criteria.forEach((ca, i) => {
    const cb = b.criteria[i];
    t.append(row([`${ca.short} (${ca.unit})`, fmt(ca.value), fmt(cb.value), fmt(cb.value - ca.value), rel(ca.value, cb.value)]));
  });
  a.variables.forEach((va, i) => {
    const vb = b.variables[i];
    const tr = row([`${va.name} (${va.unit})`, fmt(va.value), fmt(vb.value), fmt(vb.value - va.value), rel(va.value, vb.value)]);
    tr.dataset.variable = va.name;
    t.append(tr);
  });
  box.append(el("h3", { text: "A and B side by side" }), t);
}

poll();
