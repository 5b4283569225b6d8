// The 3D view embedded in a page: an iframe on the viser port that shows one trial of one run.
//
//   window.ilcrcViewer.mount(container, {port, url})   put the view in `container` (/api/health's viewer.port
//                                                      and viewer.url: the public address behind a proxy, if set)
//   window.ilcrcViewer.show(runId, trial[, reload])  show trial `trial` (1-based) of run `runId` in this tab: true
//                                                 if that (re)loads the view, false if the view has this run already
//                                                 (the page then moves it through /api/viewer/tabs/{tab}, no reload);
//                                                 reload: load it anyway
//   window.ilcrcViewer.tab                        this page's token, which names its view to the service
//
// How it chooses (docs/api.md, "Viewer"): viser's page connects to the websocket URL given in its
// `?websocket=` parameter, and the viewer reads the run and trial from that URL's path,
// ws://HOST:PORT/run/ID/trial/K/tab/TOKEN/embed/1/size/WxH[/play/0]. Each tab gets its own viewer session
// (embed: its controls start folded; WxH, the container's CSS size when the view loads, frames its camera clear
// of them and places its labels; play/0, sent when this page's URL has `play=0` (a link to a still trial),
// starts the view paused until its Play button is pressed). Another run reloads the iframe (about a second);
// TOKEN (one per page) lets the view keep the camera and the playback settings across reloads, and lets the
// page move the open view to another trial without a reload. Calls that follow each other quickly (a dragged
// slider) are coalesced.

const SETTLE_MS = 150;

const state = {
  frame: null, port: null, url: null, wanted: null, timer: null, token: Math.random().toString(36).slice(2, 12),
  play: new URLSearchParams(window.location.search).get("play") !== "0",
};

// The view's page: the configured public URL, else this page's host on the viewer's port.
function viewBase() {
  if (state.url) return new URL(state.url, window.location.href);
  const base = new URL(window.location.href);
  base.port = String(state.port);
  base.pathname = "/";
  return base;
}

function pageUrl(runId, trial) {
  const page = viewBase();
  page.search = "";
  page.hash = "";
  const socket = new URL(page.href);
  socket.protocol = page.protocol === "https:" ? "wss:" : "ws:";
  const box = state.frame.parentElement || state.frame;
  const size = box.clientWidth > 0 && box.clientHeight > 0 ? `/size/${box.clientWidth}x${box.clientHeight}` : "";
  const still = state.play ? "" : "/play/0";
  socket.pathname = `${page.pathname.replace(/\/?$/, "/")}run/${runId}/trial/${trial}/tab/${state.token}/embed/1${size}${still}`;
  page.search = `?websocket=${encodeURIComponent(socket.href)}`;
  return page.href;
}

function apply() {
  state.timer = null;
  if (!state.frame || !state.wanted) return;
  const url = pageUrl(state.wanted.runId, state.wanted.trial);
  if (state.frame.dataset.src !== url) {
    state.frame.dataset.src = url;
    state.frame.dataset.run = String(state.wanted.runId);
    state.frame.src = url;
  }
}

function mount(container, { port, url = null } = {}) {
  if (!container) throw new Error("ilcrcViewer.mount: no container element");
  if (!url && (!Number.isInteger(port) || port <= 0)) {
    throw new Error(`ilcrcViewer.mount: port must be a positive integer; got ${port}`);
  }
  if (!state.frame) {
    state.frame = document.createElement("iframe");
    state.frame.className = "ilcrc-viewer";
    state.frame.title = "3D view of the gantry";
    state.frame.allow = "fullscreen";
    Object.assign(state.frame.style, { width: "100%", height: "100%", minHeight: "420px", border: "0", display: "block" });
  }
  if (state.port !== port || state.url !== url) { delete state.frame.dataset.src; delete state.frame.dataset.run; }
  state.port = port;
  state.url = url;
  container.replaceChildren(state.frame);
  apply();
}

function show(runId, trial, reload = false) {
  const run = Number(runId);
  const k = Number(trial);
  if (!Number.isInteger(run) || run <= 0 || !Number.isInteger(k) || k <= 0) {
    throw new Error(`ilcrcViewer.show: run and trial must be positive integers; got ${runId}, ${trial}`);
  }
  state.wanted = { runId: run, trial: k };
  if (!reload && state.frame && state.frame.isConnected && state.frame.dataset.run === String(run)) return false;
  if (reload && state.frame) delete state.frame.dataset.src;
  clearTimeout(state.timer);
  state.timer = setTimeout(apply, state.frame && state.frame.dataset.src ? SETTLE_MS : 0);
  return true;
}

window.ilcrcViewer = { mount, show, tab: state.token };
