// The REST client (docs/api.md): JSON in and out, errors as ApiError with the service's detail.
// Every request says it is the dashboard's (X-Requested-With, which the service asks of mutations) and
// carries the stored API token; a 401 asks for the token (auth.js) and retries.

import { askToken, storedToken } from "./auth.js";

const MAX_TOKEN_PROMPTS = 5;

const describe = (status, detail) => {
  if (typeof detail === "string") return detail;
  if (Array.isArray(detail)) return fieldErrors(detail).map(({ field, msg }) => (field ? `${field}: ${msg}` : msg)).join("; ");
  return `request failed (${status})`;
};

export class ApiError extends Error {
  constructor(status, detail) {
    super(describe(status, detail));
    this.status = status;
    this.detail = detail;
  }
}

function send(method, path, body, signal) {
  const init = { method, headers: { "X-Requested-With": "ilcrc" }, signal };
  const token = storedToken();
  if (token) init.headers.Authorization = `Bearer ${token}`;
  if (body !== undefined) {
    init.headers["Content-Type"] = "application/json";
    init.body = JSON.stringify(body);
  }
  return fetch(`api${path}`, init); // relative to the page: the service may live under a path (ILCRC_ROOT_PATH)
}

/** `ask: false`: a 401 is thrown, not asked about (requests the user did not make: previews, the view's sync). */
async function request(method, path, body, { signal, ask = true } = {}) {
  for (let prompts = 0; ; prompts++) {
    const res = await send(method, path, body, signal);
    if (res.status === 204) return null;
    const text = await res.text();
    let data = null;
    try { data = text ? JSON.parse(text) : null; } catch { data = text; }
    const detail = data && data.detail !== undefined ? data.detail : data;
    if (res.status === 401 && ask && prompts < MAX_TOKEN_PROMPTS && (await askToken(describe(401, detail)))) continue;
    if (!res.ok) throw new ApiError(res.status, detail);
    return data;
  }
}

// The service designs a few specs at a time and answers 429 beyond that: wait for a free slot instead of failing.
const BUSY_RETRY_MS = 1000;
const BUSY_RETRIES = 180;

async function whenFree(call, onStage = () => {}) {
  for (let attempt = 0; ; attempt++) {
    try {
      return await call();
    } catch (err) {
      if (!(err instanceof ApiError) || err.status !== 429 || attempt >= BUSY_RETRIES) throw err;
      onStage("busy");
      await new Promise((resolve) => setTimeout(resolve, BUSY_RETRY_MS));
      onStage("computing");
    }
  }
}

const query = (params) => {
  const q = new URLSearchParams();
  for (const [k, v] of Object.entries(params)) if (v !== undefined && v !== null && v !== "") q.set(k, v);
  const s = q.toString();
  return s ? `?${s}` : "";
};

export const api = {
  health: () => request("GET", "/health"),
  schemes: () => request("GET", "/schemes"),
  runs: (params = {}) => request("GET", `/runs${query(params)}`),
  facets: () => request("GET", "/runs/facets"),
  newest: (params = {}) => request("GET", `/runs/newest${query(params)}`),
  run: (id) => request("GET", `/runs/${id}`),
  metrics: (id) => request("GET", `/runs/${id}/metrics`),
  trial: (id, k) => request("GET", `/runs/${id}/trials/${k}`),
  spectrum: (id) => request("GET", `/runs/${id}/spectrum`),
  rig: (id, k) => request("GET", `/runs/${id}/rig/${k}`),
  launch: (body) => request("POST", "/runs", body),
  patch: (id, body) => request("PATCH", `/runs/${id}`, body),
  cancel: (id) => request("POST", `/runs/${id}/cancel`),
  remove: (id) => request("DELETE", `/runs/${id}`),
  design: (spec) => whenFree(() => request("POST", "/designs", { spec })),
  // The launch preview; `signal` aborts it (a newer edit). A 429 is the caller's to retry; a 401 does not ask
  // for the token (the user did not ask for anything): the preview says so and waits for a token.
  preview: (spec, signal) => request("POST", "/designs/preview", { spec }, { signal, ask: false }),
  // The run's design analysis: stored after its first computation. onStage("busy") while the design
  // pool is full (429, retried), onStage("computing") when the request goes (again).
  analysis: (id, onStage) => whenFree(() => request("GET", `/runs/${id}/analysis`), onStage),
  sweeps: (params = {}) => request("GET", `/sweeps${query(params)}`),
  sweep: (id) => request("GET", `/sweeps/${id}`),
  submitSweep: (body) => request("POST", "/sweeps", body),
  cancelSweep: (id) => request("POST", `/sweeps/${id}/cancel`),
  removeSweep: (id) => request("DELETE", `/sweeps/${id}`),
  tunings: (params = {}) => request("GET", `/tunings${query(params)}`),
  tuning: (id) => request("GET", `/tunings/${id}`),
  submitTuning: (body) => request("POST", "/tunings", body),
  cancelTuning: (id) => request("POST", `/tunings/${id}/cancel`),
  removeTuning: (id) => request("DELETE", `/tunings/${id}`),
  // The page's embedded 3D view, named by its token: what it shows, and moving it without a reload.
  viewerTab: (tab) => request("GET", `/viewer/tabs/${tab}`),
  moveViewer: (tab, run, trial) => request("PUT", `/viewer/tabs/${tab}`, { run, trial }, { ask: false }),
  exportUrl: (id, format) => `api/runs/${id}/export?format=${format}`,
  eventsUrl: (id) => `api/runs/${id}/events`,
};

/** A 422 detail as [{field: "weights.q1", msg}] with the "body"/"spec" prefix removed. */
export function fieldErrors(detail) {
  if (!Array.isArray(detail)) return [{ field: "", msg: String(detail ?? "request failed") }];
  return detail.map((d) => {
    const loc = (d.loc || []).map(String);
    while (loc.length && (loc[0] === "body" || loc[0] === "spec")) loc.shift();
    return { field: loc.join("."), msg: d.msg || String(d) };
  });
}
