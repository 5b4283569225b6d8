"""docs/settings.md: every setting of `Settings` with its environment name, default and meaning, generated from
the class (its fields, their defaults or default factories, and their docstrings), so that it cannot drift:

    python -m ilcrc.service.settings_table > docs/settings.md
"""

from __future__ import annotations

import typing

from pydantic import AliasChoices
from pydantic.fields import FieldInfo
from pydantic_core import PydanticUndefined

from .settings import Settings

__all__ = ["env_names", "markdown", "rows"]

HEADER = """# Settings

Every setting of `ilcrc serve`, read once at start from the environment (`ILCRC_*`; in the container, every
line of `docker/.env` is passed in); `ilcrc serve --print-config` prints them as resolved. Generated from
`backend/ilcrc/service/settings.py` by `python -m ilcrc.service.settings_table > docs/settings.md`
(tests/deploy/test_settings_table.py checks that it is current).

| environment | default | meaning |
|---|---|---|
"""


def env_names(name: str, field: FieldInfo) -> list[str]:
    """The environment names of a field: `ILCRC_<NAME>`, then the aliases it declares."""
    names = [f"ILCRC_{name.upper()}"]
    if isinstance(field.validation_alias, AliasChoices):
        for choice in field.validation_alias.choices:
            if isinstance(choice, str) and choice.upper().startswith("ILCRC_") and choice.upper() not in names:
                names.append(choice.upper())
    return names


def _default(field: FieldInfo) -> str:
    if field.default_factory is not None:
        doc = field.default_factory.__doc__ or field.default_factory.__name__
        return " ".join(doc.split("\n\n")[0].split())
    value = field.default
    if value is None or value == () or value == "" or value is PydanticUndefined:
        return "none"
    return f"`{value}`"


def _meaning(field: FieldInfo) -> str:
    text = " ".join((field.description or "").split())
    choices = [arg for arg in typing.get_args(field.annotation) if isinstance(arg, str)]
    if typing.get_origin(field.annotation) is typing.Literal:
        text += " One of " + ", ".join(f"`{c}`" for c in choices) + "."
    return text


def rows() -> list[tuple[str, str, str]]:
    """(environment names, default, meaning) of every setting, in the class's order."""
    out = []
    for name, field in Settings.model_fields.items():
        out.append((", ".join(f"`{n}`" for n in env_names(name, field)), _default(field), _meaning(field)))
    return out


def markdown() -> str:
    """docs/settings.md."""
    return HEADER + "".join("| " + " | ".join(c.replace("|", "\\|") for c in row) + " |\n" for row in rows())


def _main() -> None:
    print(markdown(), end="")


if __name__ == "__main__":
    _main()
