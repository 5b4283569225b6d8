// A 422's detail (docs/api.md: [{loc, msg, type}]) in a user's words: the field it is about, with pydantic's
// schema tags left out of the path ("grid.weights.q1.list[json-or-python[…]]" is "grid.weights.q1"), a range's
// ends named ("log.0" is "from"), the other branches of a union dropped ("Input should be a valid list" beside
// the dict branch's real reason) and "Input should be" as "must be". Pure functions (no DOM), unit-tested
// under node --test; the forms place each message beside its field.

/** A path part that is pydantic's name of a schema, not a field: "constrained-float", "list[...]",
 * "function-after[_one_scale(), Range]", "json-or-python[...]", "tagged-union[...]". */
const SCHEMA_TAG = /[[(]|^(constrained|function|json-or-python|tagged-union|nullable|union|lax|strict|chain)(-|$)|^(list|dict|float|int|str|bool|none)$/;
/** A union branch's type mismatch: said only when no other branch has a reason for the same field. */
const MISMATCH = new Set(["list_type", "dict_type", "model_type", "float_type", "int_type", "string_type", "bool_type",
  "float_parsing", "none_required"]);
const ENDS = ["from", "to"];

/** A loc as a dotted field: "body"/"spec" and the schema tags left out, a range's 0/1 as from/to. */
export function fieldOf(loc) {
  const parts = (loc || []).map(String).filter((p) => !SCHEMA_TAG.test(p));
  while (parts.length && (parts[0] === "body" || parts[0] === "spec")) parts.shift();
  return parts.map((p, i) => (/^[01]$/.test(p) && (parts[i - 1] === "log" || parts[i - 1] === "linear") ? ENDS[p] : p))
    .filter((p, i, all) => !((p === "log" || p === "linear") && ENDS.includes(all[i + 1]))).join(".");
}

/** "Input should be greater than 0" as "must be greater than 0"; pydantic's "Value error, " prefix dropped. */
export const plainText = (msg) => String(msg ?? "").replace(/^Value error, /, "").replace(/^Input should be /, "must be ");

/** A 422 detail as [{field: "weights.q1", msg}], one reason per field where a union gave several. */
export function fieldErrors(detail) {
  if (!Array.isArray(detail)) return [{ field: "", msg: String(detail ?? "request failed") }];
  const all = detail.map((d) => ({ field: fieldOf(d.loc), msg: plainText(d.msg || String(d)), type: d.type }));
  const explained = (e) => all.some((o) => o !== e && !MISMATCH.has(o.type) && (o.field === e.field || o.field.startsWith(`${e.field}.`)));
  const kept = all.filter((e) => !(MISMATCH.has(e.type) && explained(e)));
  return kept.map(({ field, msg }) => ({ field, msg }));
}

/** The errors placed by `places` (field prefixes, as "grid.weights.q1"): {prefix: ["from: must be ...", ...]}
 * for each placed, the longest prefix first, and `rest` for those no prefix takes. The part of the field past
 * its prefix leads the message. */
export function placeErrors(errors, places) {
  const byLength = [...places].sort((a, b) => b.length - a.length);
  const out = { rest: [] };
  for (const { field, msg } of errors) {
    const place = byLength.find((p) => field === p || field.startsWith(`${p}.`));
    if (!place) { out.rest.push(field ? `${field}: ${msg}` : msg); continue; }
    const inner = field.slice(place.length + 1);
    (out[place] ??= []).push(inner ? `${inner}: ${msg}` : msg);
  }
  return out;
}
