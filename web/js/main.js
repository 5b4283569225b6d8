// Boot: load the catalog and health, build the panels, restore the view from the URL.

import { api } from "./api.js";
import { forgetToken, storedToken } from "./auth.js";
import { store, on, readUrl, setState } from "./store.js";
import { loadSchemes } from "./schemes.js";
import { buildLaunch } from "./launch.js";
import { buildRuns, loadRuns } from "./runs.js";
import { buildCompare } from "./compare.js";
import { buildDetail } from "./detail.js";
import { buildSweeps } from "./sweeps.js";
import { buildTunings } from "./tunings.js";
import { toast } from "./ui.js";
import { VIEWS } from "./url.js";


function showView() {
  for (const v of VIEWS) {
    const tab = document.getElementById(`tab-${v}`);
    const active = store.view === v;
    tab.setAttribute("aria-selected", String(active));
    tab.tabIndex = active ? 0 : -1;
    document.getElementById(`view-${v}`).hidden = !active;
  }
  document.getElementById("sel-count").textContent = String(store.selected.length);
  document.getElementById("tab-run").textContent = store.runId ? `Run #${store.runId}` : "Run detail";
}

function wireTabs() {
  const tabs = VIEWS.map((v) => document.getElementById(`tab-${v}`));
  tabs.forEach((tab, i) => {
    tab.addEventListener("click", () => setState({ view: tab.dataset.view }));
    tab.addEventListener("keydown", (e) => {
      const d = { ArrowRight: 1, ArrowLeft: -1 }[e.key];
      if (!d) return;
      const next = tabs[(i + d + tabs.length) % tabs.length];
      next.focus();
      setState({ view: next.dataset.view });
    });
  });
}

function wireToken() {
  const forget = document.getElementById("forget-token");
  const show = () => { forget.hidden = !storedToken(); };
  forget.addEventListener("click", () => { forgetToken(); toast("API token forgotten in this browser"); });
  document.addEventListener("ilcrc:token", show);
  show();
}

async function boot() {
  readUrl();
  wireTabs();
  wireToken();
  for (const b of document.querySelectorAll("dialog [data-close]")) {
    b.addEventListener("click", () => b.closest("dialog").close("cancel"));
  }
  try {
    [store.catalog, store.health] = await Promise.all([loadSchemes(), api.health()]);
  } catch (err) {
    document.getElementById("health").textContent = `service unreachable: ${err.message}`;
    document.getElementById("health").className = "health bad";
    return;
  }
  const h = document.getElementById("health");
  h.textContent = `engine ${store.health.engine_version} · connected`;
  h.className = "health ok";
  buildLaunch(store.catalog);
  buildRuns();
  buildCompare();
  buildDetail();
  buildSweeps();
  buildTunings();
  on("state", showView);
  showView();
  const runs = loadRuns(); // the runs table's first page, while the view in the URL renders (it asks for its own)
  setState({ view: store.view }); // first render of the view in the URL
  try { await runs; } catch (err) { toast(`Could not load the runs: ${err.message}`, "error"); }
}

boot();
