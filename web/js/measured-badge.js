// The mark of a measured run (measured.js markOf), in the runs table and the run detail's head.

import { el } from "./ui.js";
import { markOf } from "./measured.js";

export function measuredBadge(run) {
  const mark = markOf(run);
  return mark && el("span.tag.measured", { title: mark.title, dataset: { design: run.design_run_id ?? "" } }, mark.text);
}
