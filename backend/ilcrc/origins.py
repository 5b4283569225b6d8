"""Host and Origin values as the service and the 3D view compare them (no I/O, no dependencies).

A host is compared without its port, lower-cased, an IPv6 address in brackets (`[::1]`). An origin is
`(scheme, host, port)` with the scheme's default port filled in, so `http://localhost` and
`http://localhost:80` are one origin (RFC 6454, section 4).
"""

from __future__ import annotations

import dataclasses
import ipaddress
import urllib.parse
from collections.abc import Iterable

__all__ = [
    "LOOPBACK_HOSTS",
    "Origin",
    "OriginPolicy",
    "csp_source",
    "host_name",
    "is_loopback",
    "local_hosts",
    "split_host",
]

LOOPBACK_HOSTS = frozenset({"127.0.0.1", "localhost", "[::1]"})
_WILDCARD_BINDS = frozenset({"0.0.0.0", "[::]", ""})
_DEFAULT_PORTS = {"http": 80, "https": 443}


def host_name(host: str) -> str:
    """`host` as compared: lower-case, without a port, an IPv6 address in brackets (`::1` -> `[::1]`)."""
    host = host.strip().lower().rstrip(".")
    if host.startswith("["):
        return host.partition("]")[0] + "]"
    try:
        if ipaddress.ip_address(host).version == 6:
            return f"[{host}]"
    except ValueError:
        pass
    return host.partition(":")[0]


def split_host(value: str) -> tuple[str, int | None]:
    """A `Host` header as (name, port): `[::1]:8000` -> (`[::1]`, 8000); ("", None) if malformed."""
    value = value.strip().lower()
    if value.startswith("["):
        name, _, rest = value.partition("]")
        name += "]"
        port = rest.removeprefix(":") if rest.startswith(":") else ("" if not rest else None)
    else:
        name, _, port = value.partition(":")
    if not name or name == "[]" or port is None or (port and not port.isdigit()):
        return "", None
    return host_name(name), int(port) if port else None


def csp_source(host: str, port: int, *, scheme: str | None = None) -> str | None:
    """`host` (as `host_name`) on `port` as a Content-Security-Policy source: `lab.example:8080`, which a
    browser matches with the page's own scheme (and https for http), or `scheme://lab.example:8080`. None
    for an IPv6 address: CSP's grammar has none (Chromium ignores `[::1]:8080` as invalid)."""
    if host.startswith("["):
        return None
    return f"{scheme}://{host}:{port}" if scheme else f"{host}:{port}"


def is_loopback(host: str) -> bool:
    """Whether binding to `host` listens on this machine only (`127.0.0.0/8`, `::1`, `localhost`)."""
    name = host_name(host).strip("[]")
    if name == "localhost":
        return True
    try:
        return ipaddress.ip_address(name).is_loopback
    except ValueError:
        return False


def local_hosts(bound: str) -> frozenset[str]:
    """The names a server bound to `bound` answers to by default: loopback, and `bound` if it is a
    specific address or name (not `0.0.0.0` or `::`)."""
    name = host_name(bound)
    return LOOPBACK_HOSTS | ({name} if name not in _WILDCARD_BINDS else set())


@dataclasses.dataclass(frozen=True)
class Origin:
    """A parsed `Origin` header: scheme, host (as `host_name`) and port (the default one filled in)."""

    scheme: str
    host: str
    port: int

    @classmethod
    def parse(cls, value: str) -> Origin | None:
        """`http://Lab.example:8080` -> Origin("http", "lab.example", 8080); None for `null` or junk."""
        try:
            parts = urllib.parse.urlsplit(value.strip())
            port = parts.port
        except ValueError:
            return None
        scheme = parts.scheme.lower()
        if scheme not in _DEFAULT_PORTS or not parts.hostname or parts.path not in ("", "/"):
            return None
        return cls(scheme, host_name(parts.hostname), port if port is not None else _DEFAULT_PORTS[scheme])

    def matches_host(self, host_header: str) -> bool:
        """Same origin as a request with this `Host` (no port in it: the scheme's default port)."""
        name, port = split_host(host_header)
        return name == self.host and (port if port is not None else _DEFAULT_PORTS[self.scheme]) == self.port


@dataclasses.dataclass(frozen=True)
class OriginPolicy:
    """Which browser pages may talk to a server: `hosts` on `ports`, and the listed `origins`."""

    hosts: frozenset[str] = LOOPBACK_HOSTS
    ports: frozenset[int] = frozenset()
    origins: frozenset[Origin] = frozenset()

    @classmethod
    def build(cls, *, hosts: Iterable[str], ports: Iterable[int], origins: Iterable[str]) -> OriginPolicy:
        """A policy from strings; an origin that does not parse raises ValueError naming it."""
        parsed = []
        for text in origins:
            origin = Origin.parse(text)
            if origin is None:
                raise ValueError(f"allowed origin {text!r} is not scheme://host[:port]")
            parsed.append(origin)
        return cls(frozenset(map(host_name, hosts)), frozenset(ports), frozenset(parsed))

    def with_port(self, port: int) -> OriginPolicy:
        """The same policy also allowing `port` on its hosts."""
        return dataclasses.replace(self, ports=self.ports | {port})

    def csp_sources(self) -> list[str]:
        """These pages as Content-Security-Policy sources (`frame-ancestors` of the 3D view), each host also
        on its scheme's default port (`lab.example`: a proxy's https on 443), but those named by an IPv6
        address, which CSP cannot name (`csp_source`)."""
        sources = {csp_source(host, port) for host in self.hosts for port in self.ports}
        sources |= {None if host.startswith("[") else host for host in self.hosts}
        sources |= {csp_source(o.host, o.port, scheme=o.scheme) for o in self.origins}
        return sorted(source for source in sources if source is not None)

    def allows(self, value: str) -> bool:
        """Whether an `Origin` header value is one of this policy's pages."""
        origin = Origin.parse(value)
        if origin is None:
            return False
        return origin in self.origins or (origin.host in self.hosts and origin.port in self.ports)
