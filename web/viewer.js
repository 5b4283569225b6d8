// The 3D view embedded in a page: an iframe on the viser port that shows one trial of one run.
//
//   window.ilcrcViewer.mount(container, {port})   put the view in `container` (port: /api/health viewer.port)
//   window.ilcrcViewer.show(runId, trial)         show trial `trial` (1-based) of run `runId` in this tab
//
// How it chooses (docs/api.md, "Viewer"): viser's page connects to the websocket URL given in its
// `?websocket=` parameter, and the viewer reads the run and trial from that URL's path,
// ws://HOST:PORT/run/ID/trial/K/tab/TOKEN. Each tab gets its own viewer session. show() reloads the
// iframe (about a second); TOKEN (one per page) lets the view keep the camera and the playback
// settings across reloads. Calls that follow each other quickly (a dragged slider) are coalesced.

const SETTLE_MS = 150;

const state = { frame: null, port: null, wanted: null, timer: null, token: Math.random().toString(36).slice(2, 12) };

function pageUrl(port, runId, trial) {
  const secure = window.location.protocol === "https:";
  const host = window.location.hostname || "127.0.0.1";
  const socket = `${secure ? "wss" : "ws"}://${host}:${port}/run/${runId}/trial/${trial}/tab/${state.token}`;
  return `${secure ? "https" : "http"}://${host}:${port}/?websocket=${encodeURIComponent(socket)}`;
}

function apply() {
  state.timer = null;
  if (!state.frame || !state.wanted) return;
  const url = pageUrl(state.port, state.wanted.runId, state.wanted.trial);
  if (state.frame.dataset.src !== url) {
    state.frame.dataset.src = url;
    state.frame.src = url;
  }
}

function mount(container, { port } = {}) {
  if (!container) throw new Error("ilcrcViewer.mount: no container element");
  if (!Number.isInteger(port) || port <= 0) throw new Error(`ilcrcViewer.mount: port must be a positive integer; got ${port}`);
  if (!state.frame) {
    state.frame = document.createElement("iframe");
    state.frame.className = "ilcrc-viewer";
    state.frame.title = "3D view of the gantry";
    state.frame.allow = "fullscreen";
    Object.assign(state.frame.style, { width: "100%", height: "100%", minHeight: "420px", border: "0", display: "block" });
  }
  if (state.port !== port) delete state.frame.dataset.src;
  state.port = port;
  container.replaceChildren(state.frame);
  apply();
}

function show(runId, trial) {
  const run = Number(runId);
  const k = Number(trial);
  if (!Number.isInteger(run) || run <= 0 || !Number.isInteger(k) || k <= 0) {
    throw new Error(`ilcrcViewer.show: run and trial must be positive integers; got ${runId}, ${trial}`);
  }
  state.wanted = { runId: run, trial: k };
  clearTimeout(state.timer);
  state.timer = setTimeout(apply, state.frame && state.frame.dataset.src ? SETTLE_MS : 0);
}

window.ilcrcViewer = { mount, show };
