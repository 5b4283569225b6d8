// A run's actions in the runs table: edit (name, tags, notes), clone into the launch panel, cancel or delete
// (behind a dialog), export its per-trial metrics.

import { api } from "./api.js";
import { el, toast } from "./ui.js";
import { upsert, forget } from "./store.js";
import { cloneIntoForm } from "./launch.js";

/** The buttons of `run` (`active`: queued or running, so it can be cancelled instead of deleted). */
export function actions(run, active) {
  const b = (label, title, fn, cls = "") => el(`button.small${cls}`, { type: "button", title, onclick: fn }, label);
  const exp = (format) => el("a", { href: api.exportUrl(run.id, format), download: `run-${run.id}.${format}`,
    title: `download the per-trial metrics as ${format.toUpperCase()}` }, format.toUpperCase());
  const exports = el("details.menu", {}, el("summary", { "aria-label": `export run ${run.id}`, title: "export the per-trial metrics" }, "⤓"),
    el("div.menu-items", {}, exp("csv"), exp("json")));
  return [
    b("Edit", "rename, tag or annotate", () => editRun(run)),
    b("Clone", "copy the settings into the launch panel", () => cloneIntoForm(run)),
    active ? b("Cancel", "stop this run", () => cancelRun(run)) : b("Delete", "delete this run", () => deleteRun(run), ".danger"),
    exports,
  ];
}

function editRun(run) {
  const dialog = document.getElementById("edit-dialog");
  document.getElementById("edit-title").textContent = `Edit run #${run.id}`;
  document.getElementById("edit-name").value = run.name;
  document.getElementById("edit-tags").value = (run.tags || []).join(", ");
  document.getElementById("edit-notes").value = run.notes || "";
  document.getElementById("edit-error").textContent = "";
  dialog.onclose = async () => {
    if (dialog.returnValue !== "save") return;
    const body = {
      name: document.getElementById("edit-name").value.trim(),
      tags: document.getElementById("edit-tags").value.split(",").map((t) => t.trim()).filter(Boolean),
      notes: document.getElementById("edit-notes").value,
    };
    try {
      upsert(await api.patch(run.id, body));
      toast(`Run #${run.id} saved`);
    } catch (err) {
      toast(`Could not save run #${run.id}: ${err.message}`, "error");
    }
  };
  dialog.returnValue = "";
  dialog.showModal();
}

async function cancelRun(run) {
  try {
    upsert(await api.cancel(run.id));
    toast(`Run #${run.id} cancelled`);
  } catch (err) {
    toast(`Could not cancel run #${run.id}: ${err.message}`, "error");
  }
}

function deleteRun(run) {
  const dialog = document.getElementById("confirm-dialog");
  document.getElementById("confirm-text").textContent =
    `Run #${run.id} "${run.name}" and all its trials will be deleted. This cannot be undone.`;
  dialog.onclose = async () => {
    if (dialog.returnValue !== "ok") return;
    try {
      await api.remove(run.id);
      forget(run.id);
      toast(`Run #${run.id} deleted`);
    } catch (err) {
      toast(`Could not delete run #${run.id}: ${err.message}`, "error");
    }
  };
  dialog.returnValue = "";
  dialog.showModal();
  dialog.querySelector("[data-close]").focus(); // Enter keeps the run: deleting takes a deliberate click
}
