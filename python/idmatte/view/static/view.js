// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// idmatte view: the page's logic. A thin client: every image and every list edit comes from
// the server's nodes; this file only maps the cursor to image pixels and keeps the controls in
// step. No external requests: everything goes to the origin that served the page.
"use strict";

const token = new URLSearchParams(location.search).get("token") || "";
const $ = (id) => document.getElementById(id);
const img = $("image");

let state = null;          // the server's /api/state
let listEdited = false;    // the list box holds text the server has not answered yet
let view = "beauty";
let busy = 0;              // requests in flight (body[data-busy] lets tests wait for quiet)

function setBusy(delta) {
  busy += delta;
  document.body.dataset.busy = String(busy);
}

function status(text, bad) {
  $("status").textContent = text || "";
  $("status").classList.toggle("bad", !!bad);
}

async function api(path, body) {
  setBusy(1);
  try {
    const init = { headers: { "X-Idmatte-Token": token } };
    if (body !== undefined) {
      init.method = "POST";
      init.headers["Content-Type"] = "application/json";
      init.body = JSON.stringify(body);
    }
    const r = await fetch(path, init);
    const data = await r.json();
    if (!r.ok) throw new Error(data.error || r.statusText);
    return data;
  } finally {
    setBusy(-1);
  }
}

// ---- the image ----------------------------------------------------------------------------

// Pictures cover the display window (as the CLI's PNGs do); picks are in image coordinates.
const size = () => [state.display_window[2] - state.display_window[0],
                    state.display_window[3] - state.display_window[1]];

// One image request at a time; a newer wish replaces a queued one, so dragging a slider never
// piles up renders.
let loading = false, queued = false;
function refresh() {
  if (!state) return;
  if (loading) { queued = true; return; }
  loading = true;
  setBusy(1);
  const [w] = size();
  const screen = Math.round(img.clientWidth * (window.devicePixelRatio || 1));
  const want = Math.max(1, Math.min(w, screen || w));
  const fmt = view === "beauty" ? "jpeg" : "png";
  const version = state.version, shown = view;
  const url = `/api/image?view=${shown}&w=${want}&format=${fmt}&v=${version}` +
              `&token=${encodeURIComponent(token)}`;
  const next = new Image();
  const done = (ok) => {
    loading = false;
    setBusy(-1);
    if (ok) {
      img.src = next.src;
      img.dataset.version = String(version);
      img.dataset.view = shown;
    }
    if (queued) { queued = false; refresh(); }
  };
  next.onload = () => done(true);
  next.onerror = () => {
    status(`could not load the ${shown} image`, true);
    done(false);
  };
  next.src = url;
}

function pixelAt(ev) {
  const r = img.getBoundingClientRect();
  const [w, h] = size();
  const x = Math.floor((ev.clientX - r.left) / r.width * w);
  const y = Math.floor((ev.clientY - r.top) / r.height * h);
  if (x < 0 || y < 0 || x >= w || y >= h) return null;
  return [state.display_window[0] + x, state.display_window[1] + y];
}

// ---- state -> controls --------------------------------------------------------------------

function apply(s) {
  const first = state === null;
  state = s;
  document.body.dataset.version = String(s.version);
  $("file").textContent = s.file;
  $("save-dir").textContent = "into " + s.save_dir;
  const layer = $("layer");
  if (layer.options.length !== s.layers.length) {
    layer.replaceChildren(...s.layers.map((n) => new Option(n, n)));
  }
  layer.value = s.layer;
  // The box keeps what the user typed or pasted until it is sent, focused or not: a state that
  // arrives meanwhile (a view change, a hover) must not put the old list back.
  if ((document.activeElement !== $("list") && !listEdited) || first) $("list").value = s.list;
  // Refused text keeps its mark for as long as the box holds it.
  if ($("list").value === s.list) $("list").classList.remove("bad");
  // The core's words for a doubtful list (with the closest name), as the CLI warns.
  $("unmatched").textContent = s.list ? s.diagnostics.join("; ") : "";
  if (s.frames.length) {
    $("frame-box").hidden = false;
    const f = $("frame");
    f.min = 0;
    f.max = s.frames.length - 1;
    if (document.activeElement !== f) f.value = s.frames.indexOf(s.frame);
    $("frame-number").textContent = s.frame;
  }
  listed = new Set(s.entries);
  resetNames(s);
  drawRows();
  if (first) buildSliders(s.grade);
  $("before").checked = s.before;
  refresh();
}

// ---- names: a tree, or the names a search finds -------------------------------------------

// The server builds one level of the tree at a time (/api/tree, a page of children per
// request) and searches on its side (/api/names), so a 250,000-name manifest never crosses the
// wire. Only the rows in view are in the page: a block of 1,000 props is 1,000 rows of which
// about twenty exist, each ROW_H pixels tall.
const ROW_H = 20;
let treeRoot = null;      // {path, count, kids: [node] | null, total, open}
let treeFor = "";         // the layer and frame the tree shows
let rows = [];            // what the box holds, in order: {node, depth} | {more, depth} | {result}
let found = null;         // the search's answer while the box has text
let listed = new Set();   // the matte list's entries, for marking what it selects
let namesHelp = "";       // the note under the box while no search is shown

const treeNode = (n) => ({ ...n, kids: null, total: 0, open: false });

async function loadLevel(node) {
  const offset = node.kids ? node.kids.length : 0;
  const r = await api(`/api/tree?path=${encodeURIComponent(node.path)}&offset=${offset}`);
  node.kids = (node.kids || []).concat(r.children.map(treeNode));
  node.total = r.total;
  node.count = r.count;
}

function flatten() {
  rows = [];
  if (found) {
    for (const n of found.names) rows.push({ result: n, depth: 0 });
  } else if (treeRoot && treeRoot.kids) {
    const walk = (node, depth) => {
      for (const k of node.kids) {
        rows.push({ node: k, depth });
        if (k.open && k.kids) walk(k, depth + 1);
      }
      if (node.kids.length < node.total) rows.push({ more: node, depth });
    };
    walk(treeRoot, 0);
  }
  $("names-rows").style.height = `${rows.length * ROW_H}px`;
  drawRows();
}

function drawRows() {
  const box = $("names");
  const first = Math.max(0, Math.floor(box.scrollTop / ROW_H) - 5);
  const last = Math.min(rows.length, first + Math.ceil(box.clientHeight / ROW_H) + 10);
  const els = [];
  for (let i = first; i < last; i++) els.push(rowElement(rows[i], i));
  $("names-rows").replaceChildren(...els);
}

function rowElement(row, i) {
  const el = document.createElement("div");
  el.className = "name-row";
  el.style.top = `${i * ROW_H}px`;
  el.style.paddingLeft = `${4 + 14 * row.depth}px`;
  el.dataset.index = String(i);
  if (row.more) {
    el.classList.add("more");
    el.textContent = `${(row.more.total - row.more.kids.length).toLocaleString("en")} more: load`;
    return el;
  }
  const toggle = document.createElement("span");
  toggle.className = "toggle";
  const label = document.createElement("span");
  label.className = "label";
  const entries = row.result ? [row.result.entry] : row.node.entries;
  if (row.result) {
    label.textContent = row.result.name;
    el.title = row.result.name;
    el.append(toggle, label);
  } else {
    const n = row.node;
    if (n.has_children) toggle.textContent = n.open ? "\u25be" : "\u25b8";
    label.textContent = n.name;
    const count = document.createElement("span");
    count.className = "count";
    count.textContent = n.has_children ? n.count.toLocaleString("en") : "";
    el.append(toggle, label, count);
    el.title = `${n.path}: adds ${entries.join(", ")}`;
    el.dataset.path = n.path;
  }
  el.dataset.entries = JSON.stringify(entries);
  el.classList.toggle("sel", entries.every((e) => listed.has(e)));
  return el;
}

function resetNames(s) {
  const key = `${s.layer}\u0000${s.frame}`;
  if (key === treeFor) return;
  treeFor = key;
  const root = treeNode({ path: "", count: 0 });
  root.open = true;
  treeRoot = null;
  loadLevel(root)
    .then(async () => {
      if (treeFor !== key) return;   // another layer or frame was chosen meanwhile
      // A scene under one top group (/city) opens it: the first level is its contents.
      if (root.kids.length === 1 && root.kids[0].has_children) {
        root.kids[0].open = true;
        await loadLevel(root.kids[0]);
        if (treeFor !== key) return;
      }
      treeRoot = root;
      $("names-count").textContent = `${root.count.toLocaleString("en")} names`;
      $("names").dataset.ready = key;
      flatten();
    })
    .catch((e) => status(e.message, true));
  if (found) search();
}

// One search in flight; the newest text waits for it, older ones are dropped.
let searching = false, searchAgain = false;
function search() {
  const query = $("name-search").value;
  if (!query) {
    found = null;
    $("names-note").textContent = namesHelp;
    flatten();
    return;
  }
  if (searching) { searchAgain = true; return; }
  searching = true;
  const t0 = performance.now();
  api(`/api/names?q=${encodeURIComponent(query)}`)
    .then((r) => {
      if (!$("name-search").value) return;
      found = r;
      $("names").scrollTop = 0;
      flatten();
      $("names-note").textContent = r.total > r.names.length
        ? `${r.names.length} of ${r.total.toLocaleString("en")} matches shown: type more to narrow`
        : `${r.total.toLocaleString("en")} ${r.total === 1 ? "match" : "matches"}`;
      $("names").dataset.query = r.query;
      $("names").dataset.searchMs = String(Math.round(performance.now() - t0));
    })
    .catch((e) => status(e.message, true))
    .finally(() => { searching = false; if (searchAgain) { searchAgain = false; search(); } });
}

function clickName(ev) {
  const el = ev.target.closest(".name-row");
  if (!el) return;
  const row = rows[Number(el.dataset.index)];
  if (row.more) {
    loadLevel(row.more).then(flatten).catch((e) => status(e.message, true));
    return;
  }
  if (row.node && row.node.has_children && ev.target.classList.contains("toggle")) {
    const n = row.node;
    n.open = !n.open;
    if (n.open && !n.kids) loadLevel(n).then(flatten).catch((e) => status(e.message, true));
    else flatten();
    return;
  }
  const entries = JSON.parse(el.dataset.entries);
  api("/api/entries", { entries, mode: removing(ev) ? "remove" : "add" })
    .then(showKeyed)
    .catch((e) => status(e.message, true));
}

// A pick, a names click, another layer or frame: the box shows the list the server keys now,
// not text that was refused or never sent.
function showKeyed(s) {
  status("");
  listEdited = false;
  $("list").value = s.list;
  apply(s);
}

// ---- cursor readout -----------------------------------------------------------------------

let hoverBusy = false, hoverNext = null;
function hover(px) {
  if (hoverBusy) { hoverNext = px; return; }
  hoverBusy = true;
  api(`/api/hover?x=${px[0]}&y=${px[1]}`).then(showHover).catch((e) => status(e.message, true))
    .finally(() => {
      hoverBusy = false;
      if (hoverNext) { const p = hoverNext; hoverNext = null; hover(p); }
    });
}

function showHover(h) {
  $("pixel").textContent = `(${h.x}, ${h.y})`;
  const rows = h.ids.map((e) => {
    const tr = document.createElement("tr");
    if (e.selected) tr.className = "sel";
    const name = document.createElement("td");
    name.className = "name";
    name.textContent = e.id === "00000000" ? "(background)" : (e.name ?? `<${e.id}>`);
    name.title = `id ${e.id}, rank ${e.rank}, entry ${e.entry}`;
    const cov = document.createElement("td");
    cov.className = "cov";
    cov.textContent = e.coverage.toFixed(3);
    tr.append(name, cov);
    return tr;
  });
  $("hover").tBodies[0].replaceChildren(...rows);
}

// ---- grading ------------------------------------------------------------------------------

const SLIDERS = [
  ["exposure", null, -5, 5, 0.05], ["saturation", null, 0, 2, 0.01],
  ["slope", 0, 0, 4, 0.01], ["slope", 1, 0, 4, 0.01], ["slope", 2, 0, 4, 0.01],
  ["offset", 0, -0.5, 0.5, 0.005], ["offset", 1, -0.5, 0.5, 0.005],
  ["offset", 2, -0.5, 0.5, 0.005],
  ["power", 0, 0.2, 4, 0.01], ["power", 1, 0.2, 4, 0.01], ["power", 2, 0.2, 4, 0.01],
];
let grade = null;

function buildSliders(g) {
  grade = structuredClone(g);
  const box = $("sliders");
  box.replaceChildren();
  for (const [key, i, lo, hi, step] of SLIDERS) {
    const label = document.createElement("label");
    const text = document.createElement("span");
    text.textContent = i === null ? key : `${key} ${"RGB"[i]}`;
    const input = Object.assign(document.createElement("input"),
                                { type: "range", min: lo, max: hi, step });
    input.id = i === null ? `g-${key}` : `g-${key}-${i}`;
    const out = document.createElement("output");
    const get = () => (i === null ? grade[key] : grade[key][i]);
    const show = () => { input.value = get(); out.textContent = Number(get()).toFixed(2); };
    input.addEventListener("input", () => {
      if (i === null) grade[key] = Number(input.value); else grade[key][i] = Number(input.value);
      out.textContent = Number(input.value).toFixed(2);
      sendGrade();
    });
    input.show = show;
    show();
    label.append(text, input, out);
    box.append(label);
  }
}

let gradeBusy = false, gradeAgain = false;
function sendGrade() {
  if (gradeBusy) { gradeAgain = true; return; }
  gradeBusy = true;
  api("/api/grade", { grade, before: $("before").checked }).then(apply)
    .catch((e) => status(e.message, true))
    .finally(() => { gradeBusy = false; if (gradeAgain) { gradeAgain = false; sendGrade(); } });
}

// ---- wiring -------------------------------------------------------------------------------

function setView(v) {
  view = v;
  for (const b of document.querySelectorAll("#views button")) {
    b.classList.toggle("on", b.dataset.view === v);
  }
  refresh();
}

function removing(ev) {
  return $("remove-mode").checked !== ev.shiftKey;   // Shift inverts the mode
}

function wire() {
  namesHelp = $("names-note").textContent;
  for (const b of document.querySelectorAll("#views button")) {
    b.addEventListener("click", () => setView(b.dataset.view));
  }
  document.addEventListener("keydown", (ev) => {
    if (ev.target.closest("textarea, input, select")) return;
    const i = "1234".indexOf(ev.key);
    if (i >= 0) setView(state.views[i]);
  });
  img.addEventListener("mousemove", (ev) => { const p = pixelAt(ev); if (p) hover(p); });
  img.addEventListener("click", (ev) => {
    const p = pixelAt(ev);
    if (!p) return;
    const mode = removing(ev) ? "remove" : "add";
    api("/api/pick", { x: p[0], y: p[1], mode })
      .then(showKeyed)
      .then(() => hover(p))
      .catch((e) => status(e.message, true));
  });
  $("remove-mode").addEventListener("change", (ev) => {
    document.body.classList.toggle("remove", ev.target.checked);
  });
  let typing = null, listSends = 0;
  const sendList = () => {
    clearTimeout(typing);
    typing = null;
    const sent = ++listSends;
    api("/api/list", { list: $("list").value })
      .then((s) => {
        status("");
        if (sent === listSends && !typing) listEdited = false;  // nothing newer is pending
        apply(s);
      })
      .catch((e) => { $("list").classList.add("bad"); status(e.message, true); });
  };
  $("list").addEventListener("input", () => {
    listEdited = true;
    clearTimeout(typing);
    typing = setTimeout(sendList, 250);
  });
  $("list").addEventListener("change", sendList);
  $("clear").addEventListener("click", () => { $("list").value = ""; sendList(); });
  $("layer").addEventListener("change", (ev) => {
    api("/api/layer", { layer: ev.target.value }).then(showKeyed)
      .catch((e) => status(e.message, true));
  });
  $("frame").addEventListener("input", (ev) => {
    const frame = state.frames[Number(ev.target.value)];
    $("frame-number").textContent = frame;
    api("/api/frame", { frame }).then(showKeyed).catch((e) => status(e.message, true));
  });
  $("name-search").addEventListener("input", search);
  $("names").addEventListener("click", clickName);
  $("names").addEventListener("scroll", drawRows);
  $("before").addEventListener("change", sendGrade);
  $("reset-grade").addEventListener("click", () => {
    grade = { exposure: 0, saturation: 1, slope: [1, 1, 1], offset: [0, 0, 0], power: [1, 1, 1] };
    for (const input of document.querySelectorAll("#sliders input")) input.show();
    sendGrade();
  });
  const save = (kind, field) => () => {
    api("/api/save", { kind, name: $(field).value.trim() })
      .then((r) => status(`saved ${r.path}`))
      .catch((e) => status(e.message, true));
  };
  $("save-matte").addEventListener("click", save("matte", "matte-name"));
  $("save-graded").addEventListener("click", save("graded", "graded-name"));
  let resizing = null;
  window.addEventListener("resize", () => { clearTimeout(resizing); resizing = setTimeout(refresh, 150); });
}

wire();
setView(view);
api("/api/state").then(apply).catch((e) => status(e.message, true));
