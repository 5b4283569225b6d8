"""The catalog (/api/schemes) carries what the dashboard would otherwise copy: a label and a meaning for every
choice it offers, the lab conditions, the weights every offered scheme defaults to, and each rig effect's label."""

from __future__ import annotations

from ilcrc.engine import VARIANTS, Scheme, catalog, default_observer, default_weights
from ilcrc.engine.defaults import LAB_CONDITIONS
from ilcrc.engine.rig.effects import EFFECTS


def test_every_offered_choice_has_a_label_and_a_meaning() -> None:
    c = catalog()
    assert set(c["labels"]) == set(c["choices"])
    for name, values in c["choices"].items():
        assert c["labels"][name]["label"]
        assert {str(v) for v in values} == set(c["labels"][name]["values"])
        assert all(entry["text"] and entry["help"] for entry in c["labels"][name]["values"].values())


def test_the_lab_conditions_and_default_weights_are_the_engines() -> None:
    c = catalog()
    assert c["lab_conditions"]["spec"] == LAB_CONDITIONS and "30 %" in c["lab_conditions"]["text"]
    for variant in VARIANTS:
        key = variant.scheme.key
        assert c["defaults"]["weights"][key] == default_weights(variant.scheme).model_dump()
        assert c["defaults"]["observer"][key] == default_observer(variant.scheme).model_dump()
    offered = {(v.scheme.mode, v.scheme.models, v.scheme.error_path) for v in VARIANTS}
    assert set(c["defaults"]["observer"]) == {Scheme(mode=m, models=n, error_path=e).key for m, n, e in offered}


def test_every_rig_effect_has_its_label() -> None:
    rig = catalog()["rig"]
    assert list(rig) == list(EFFECTS)
    assert rig["delay"]["label"] == "Extra delay" and all(entry["label"] for entry in rig.values())
