"""From the designs to a rig and back over UDP (issue 29): the protocol (`protocol`), the bridge that runs a stored
run's controller against a rig and streams the measured trials to the service (`bridge`, `controllers`,
`recorder`), and the engine's plant and rig effects behind the same protocol (`simulator`).

`ilcrc rig bridge` and `ilcrc rig simulate` (`ilcrc.commands`) put them together; docs/api.md has the protocol.
"""

from __future__ import annotations

__all__ = ["address"]


def address(text: str) -> tuple[str, int]:
    """HOST:PORT as (host, port); ValueError naming what is wrong."""
    host, sep, port = text.rpartition(":")
    if not sep or not host or not port.isdigit() or not 0 <= int(port) <= 65535:
        raise ValueError(f"{text!r} is not HOST:PORT")
    return host, int(port)
