"""Which ``Host`` headers the playback server answers: its own address, never a foreign name.

An Origin check alone does not stop DNS rebinding: a page of ``http://evil.example:7000/``
whose name the attacker then points at 127.0.0.1 reaches a playback server there, and its
requests, WebSocket upgrade included, carry ``Host: evil.example:7000`` and a matching
``Origin: http://evil.example:7000`` — same-origin as far as the Origin check can tell. So
:mod:`gjmctl.viz._server` also answers only requests whose Host header names the address it
is bound to, with its port (:class:`HostRule`), and refuses the others with 403:

* bound to a loopback address (127.0.0.0/8, ::1) or ``localhost``: ``localhost`` and the
  loopback addresses (``127.0.0.1``, ``[::1]``);
* bound to one other address: that address only (a name: the name and its addresses);
* bound to every interface (``0.0.0.0``, ``::``): any address literal, ``localhost`` and this
  machine's name — an address literal cannot be rebound, only a name can.

A Host header without a port means port 80; the host bound by is always accepted as written.
"""

from __future__ import annotations

import contextlib
import ipaddress
import re
import socket
from dataclasses import dataclass

#: Hosts that mean "every interface".
WILDCARDS = frozenset({"0.0.0.0", "::"})
#: Longest Host header quoted in a refusal [characters].
QUOTED = 80

_HOST = re.compile(r"(?:\[(?P<v6>[0-9a-f:.]+)\]|(?P<name>[a-z0-9._-]+))(?::(?P<port>[0-9]{1,5}))?")

Address = ipaddress.IPv4Address | ipaddress.IPv6Address


def _address(host: str) -> Address | None:
    try:
        return ipaddress.ip_address(host)
    except ValueError:
        return None


def _normal(host: str) -> str:
    """A host name lowercased, an address in its normal form (``0:0::1`` -> ``::1``)."""
    host = host.lower()
    address = _address(host)
    return host if address is None else address.compressed


def url_host(host: str) -> str:
    """``host`` as a URL writes it: an IPv6 address in brackets (``[::1]``)."""
    address = _address(host)
    return f"[{address.compressed}]" if isinstance(address, ipaddress.IPv6Address) else host


def parse_host(header: str) -> tuple[str, int] | None:
    """The host (:func:`_normal`) and port of a Host header, or ``None`` when it is not one.

    ``name``, ``name:port``, ``1.2.3.4:port``, ``[v6]:port``; no port is port 80. Anything
    else (user info, a path, spaces, an IPv6 address without brackets, a port outside
    1–65535) is not a Host header.
    """
    match = _HOST.fullmatch(header.lower())
    if match is None:
        return None
    port = int(match["port"]) if match["port"] else 80
    if not 1 <= port <= 65535:
        return None
    if match["v6"] is not None:
        address = _address(match["v6"])
        if not isinstance(address, ipaddress.IPv6Address):
            return None
        return address.compressed, port
    return _normal(match["name"]), port


@dataclass(frozen=True)
class HostRule:
    """The Host headers a server bound to one host and port answers.

    Attributes:
        port: The server's port.
        names: Hosts accepted as written (normal forms, :func:`_normal`).
        loopback: Whether any loopback address is accepted too.
        any_address: Whether any address literal is accepted too.
    """

    port: int
    names: frozenset[str]
    loopback: bool = False
    any_address: bool = False

    @classmethod
    def bound_to(cls, host: str, port: int) -> HostRule:
        """The rule of a server listening on ``host`` (an address or a name) and ``port``.

        A name is resolved (the server's own address check did so a moment before).
        """
        bound = _normal(host.strip("[]"))
        if bound in WILDCARDS:
            names = {bound, "localhost", _normal(socket.gethostname())}
            return cls(port, frozenset(names), loopback=True, any_address=True)
        addresses = {bound} if _address(bound) is not None else _resolved(bound)
        names = {bound} | addresses
        loopback = bound == "localhost" or (
            bool(addresses) and all(_address(address).is_loopback for address in addresses)
        )
        if loopback:
            names |= {"localhost", "127.0.0.1", "::1"}
        return cls(port, frozenset(names), loopback=loopback)

    def allows(self, header: str | None) -> bool:
        """Whether a request with this Host header (``None``: none) is answered."""
        parsed = parse_host(header) if header else None
        if parsed is None:
            return False
        host, port = parsed
        if port != self.port:
            return False
        if host in self.names:
            return True
        address = _address(host)
        return address is not None and (self.any_address or (self.loopback and address.is_loopback))

    def refusal(self, header: str | None) -> str:
        """The one-line text of a 403: the Host refused and the valid ones."""
        shown = "no Host header" if not header else f"Host {header[:QUOTED]!r}"
        names = sorted(self.names - WILDCARDS, key=lambda name: (_address(name) is None, name))
        valid = ", ".join(f"{url_host(name)}:{self.port}" for name in names)
        if self.any_address:
            valid += f", or any address of this machine with port {self.port}"
        return (
            f"gjmctl playback: {shown} is not this server's address; valid hosts: {valid}"
            " (a foreign name that resolves here is refused: DNS rebinding)"
        )


def _resolved(name: str) -> set[str]:
    """The addresses ``name`` resolves to (normal forms); none when it does not resolve."""
    with contextlib.suppress(OSError, UnicodeError):
        return {_normal(found[4][0]) for found in socket.getaddrinfo(name, None)}
    return set()
