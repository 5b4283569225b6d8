// format.js: numbers, counts and schemes as the dashboard writes them.
import { test } from "node:test";
import assert from "node:assert/strict";
import { countText, fmt, fmtExact, plural, rankDigits, schemeKey, schemeShort, schemeTiny } from "../../web/js/format.js";

test("fmt gives significant digits, exponents outside 1e-3 ... 1e4, a dash for no value", () => {
  assert.equal(fmt(0.012345), "0.0123");
  assert.equal(fmt(1.5512e-9), "1.55e-9");
  assert.equal(fmt(1.5512e-9, 5), "1.5512e-9");
  assert.equal(fmt(123456), "1.23e+5");
  assert.equal(fmt(0), "0");
  for (const v of [null, undefined, NaN]) assert.equal(fmt(v), "–");
});

test("fmtExact keeps every digit a user typed and writes powers of ten short", () => {
  assert.equal(fmtExact(631), "631");
  assert.equal(fmtExact(0.01), "0.01");
  assert.equal(fmtExact(1e-5), "1e-5");
  assert.equal(fmtExact(1e300), "1e300");
  assert.equal(fmtExact(0.1 + 0.2), "0.3"); // 12 significant digits: the float's noise is not a digit anyone typed
  assert.equal(fmtExact("12a"), "12a");
  assert.equal(fmtExact(undefined), "–");
});

test("rankDigits is the fewest digits at which distinct values read distinct", () => {
  assert.equal(rankDigits([1.55e-9, 1.55e-9]), 3); // equal values need no more
  assert.equal(rankDigits([1.5512e-9, 1.5514e-9, 2e-9]), 5);
  assert.equal(rankDigits([1.5512e-9, 1.5518e-9]), 4);
  assert.equal(rankDigits([1.551e-9, 1.554e-9, undefined, null]), 4);
  const shown = [1.5512e-9, 1.5518e-9].map((v) => fmt(v, rankDigits([1.5512e-9, 1.5518e-9])));
  assert.notEqual(shown[0], shown[1]);
  assert.equal(rankDigits([1, 1 + 1e-14]), 6); // at most 6: beyond that it is round-off
  assert.equal(rankDigits([]), 3);
});

test("counts read with thousands apart and a plural that agrees", () => {
  assert.equal(countText(10000), "10 000");
  assert.equal(countText(600), "600");
  assert.equal(plural(1, "run"), "1 run");
  assert.equal(plural(1203, "run"), "1 203 runs");
});

test("a scheme's key and short names, for the paper's variants and a classical family", () => {
  const ilc = { mode: "ilc", models: 2, error_path: "current" };
  const family = { family: "plug-in-rc", mode: "rc" };
  assert.equal(schemeKey(ilc), "ilc-2-current");
  assert.equal(schemeKey(family), "plug-in-rc");
  assert.equal(schemeShort(ilc), "ILC · 2 models · current e");
  assert.equal(schemeShort(family), "RC · classical · plug-in-rc");
  assert.equal(schemeTiny({ mode: "rc", models: 1, error_path: "current" }), "RC 1 current");
});
