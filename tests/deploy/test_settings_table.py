"""docs/settings.md is the table of every setting, generated from `Settings`: it is current, and it says what
each setting means and its default."""

from __future__ import annotations

from pathlib import Path

from ilcrc.service.settings import Settings
from ilcrc.service.settings_table import env_names, markdown

DOC = Path(__file__).resolve().parents[2] / "docs" / "settings.md"


def test_the_table_in_the_docs_is_the_one_the_settings_generate():
    assert DOC.read_text() == markdown(), "regenerate it: python -m ilcrc.service.settings_table > docs/settings.md"


def test_every_setting_has_a_row_with_its_meaning_and_default():
    rows = {line.split(" | ")[0].lstrip("| "): line for line in DOC.read_text().splitlines() if line.startswith("| `")}
    for name, field in Settings.model_fields.items():
        names = ", ".join(f"`{n}`" for n in env_names(name, field))
        assert names in rows, f"{name}: no row for {names}"
        assert field.description and len(field.description) > 10, f"{name}: no docstring saying what it means"
        _names, default, meaning = (cell.strip() for cell in rows[names].strip("| ").split(" | "))
        assert default and meaning, rows[names]
    assert len(rows) == len(Settings.model_fields)


def test_each_environment_name_sets_its_setting(monkeypatch):
    """The table's names are the ones the service reads (a row naming a variable nobody reads would lie)."""
    monkeypatch.setenv("ILCRC_WORKERS", "3")
    monkeypatch.setenv("ILCRC_ROOT_PATH", "/lab/ilcrc/")
    monkeypatch.setenv("ILCRC_LOG_FORMAT", "JSON")
    monkeypatch.setenv("ILCRC_SOLUTIONS", "/tmp/solutions-alias")
    settings = Settings()
    assert (settings.workers, settings.root_path, settings.log_format) == (3, "/lab/ilcrc", "json")
    assert settings.solutions_dir == Path("/tmp/solutions-alias")
