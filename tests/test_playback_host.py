"""The playback server answers only its own Host: a DNS-rebinding request is refused.

Real HTTP and WebSocket-upgrade requests go to one server on 127.0.0.1 (never another
address), each with a 10 s timeout, about twenty in all; the rules for other bindings are
checked on :class:`gjmctl.viz.host_check.HostRule` itself, which sends nothing.
"""

from __future__ import annotations

import base64
import http.client
import ipaddress
import os
from collections.abc import Iterator

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gjmctl.viz.host_check import HostRule, parse_host, url_host
from gjmctl.viz.serving import start_viewer, stop_server

#: Seconds a request to the test server may take.
TIMEOUT = 10.0
#: A foreign name, as a rebinding page's requests carry it (the name resolves to 127.0.0.1).
FOREIGN = "evil.example"


@pytest.fixture(scope="module")
def port() -> Iterator[int]:
    """The port of a playback server (with the page controls) bound to 127.0.0.1."""
    viewer, process = start_viewer("127.0.0.1", None, title="host check")
    try:
        yield int(viewer.url().rsplit(":", 1)[1].split("/")[0])
    finally:
        stop_server(process)


def _request(port: int, path: str, host: str, origin: str | None, upgrade: bool) -> tuple:
    """(status, body) of one GET to the server on 127.0.0.1 with these Host and Origin."""
    headers = {"Host": host}
    if origin is not None:
        headers["Origin"] = origin
    if upgrade:
        key = base64.b64encode(os.urandom(16)).decode()
        headers |= {"Upgrade": "websocket", "Connection": "Upgrade"}
        headers |= {"Sec-WebSocket-Key": key, "Sec-WebSocket-Version": "13"}
    connection = http.client.HTTPConnection("127.0.0.1", port, timeout=TIMEOUT)
    try:
        connection.request("GET", path, headers=headers)
        response = connection.getresponse()
        body = b"" if response.status == 101 else response.read()
        return response.status, body.decode("utf-8", "replace")
    finally:
        connection.close()


def _page(port: int, host: str) -> tuple:
    return _request(port, "/static/", host, None, upgrade=False)


def _websocket(port: int, host: str, origin: str | None) -> tuple:
    return _request(port, "/", host, origin, upgrade=True)


@pytest.mark.parametrize("host", [FOREIGN, f"{FOREIGN}:{{port}}"])
def test_a_rebinding_request_is_refused_for_the_page_and_the_websocket(port, host):
    host = host.format(port=port)
    status, body = _page(port, host)
    assert status == 403 and "gjmctl playback: Host" in body and "DNS rebinding" in body
    assert f"valid hosts: 127.0.0.1:{port}, [::1]:{port}, localhost:{port}" in body
    assert body.count("\n") == 1 and "meshcat" not in body.lower()  # no page, one line
    assert _request(port, "/static/main.min.js", host, None, upgrade=False)[0] == 403
    # Host and Origin agree, as on a rebound page: the Origin check alone let this through.
    status, body = _websocket(port, host, f"http://{host}")
    assert status == 403 and f"Host {host!r} is not this server's address" in body


@pytest.mark.parametrize("name", ["127.0.0.1", "localhost", "[::1]", "LocalHost"])
def test_the_loopback_names_with_the_port_are_answered(port, name):
    host = f"{name}:{port}"
    status, body = _page(port, host)
    assert status == 200 and "<title>host check · gjmctl playback</title>" in body
    assert _websocket(port, host, f"http://{host}") == (101, "")


def test_another_port_no_port_or_no_host_is_refused(port):
    for host in (f"127.0.0.1:{port + 1}", "127.0.0.1", f"localhost:{port}0", ""):
        assert _page(port, host)[0] == 403, host
        assert _websocket(port, host, None)[0] == 403, host


def test_a_foreign_origin_is_still_refused_with_the_right_host(port):
    host = f"127.0.0.1:{port}"
    status, _ = _websocket(port, host, f"http://{FOREIGN}:{port}")
    assert status == 403  # Tornado's Origin check, kept
    assert _websocket(port, host, None) == (101, "")  # a client that is not a browser


def test_bound_to_one_other_address_only_that_address_is_answered():
    rule = HostRule.bound_to("192.0.2.7", 7000)  # an address literal: nothing is resolved
    assert rule.allows("192.0.2.7:7000")
    for host in ("localhost:7000", "127.0.0.1:7000", "[::1]:7000", "192.0.2.8:7000"):
        assert not rule.allows(host), host
    assert not rule.allows("192.0.2.7:7001") and not rule.allows(f"{FOREIGN}:7000")
    ipv6 = HostRule.bound_to("2001:db8::5", 7000)
    assert ipv6.allows("[2001:DB8:0::5]:7000") and not ipv6.allows("[2001:db8::6]:7000")
    assert not ipv6.allows("[::1]:7000") and not ipv6.allows("2001:db8::5:7000")
    assert url_host("2001:db8::5") == "[2001:db8::5]" and url_host("localhost") == "localhost"


def test_bound_to_every_interface_any_address_but_no_foreign_name_is_answered():
    rule = HostRule.bound_to("0.0.0.0", 7000)
    for host in ("192.0.2.7:7000", "[2001:db8::5]:7000", "127.0.0.1:7000", "localhost:7000"):
        assert rule.allows(host), host
    assert not rule.allows(f"{FOREIGN}:7000") and not rule.allows("192.0.2.7:7001")
    assert "any address of this machine with port 7000" in rule.refusal(FOREIGN)


_LABEL = st.text("abcdefghijklmnopqrstuvwxyz0123456789-", min_size=1, max_size=12)
_NAMES = st.lists(_LABEL, min_size=1, max_size=4).map(".".join)


# Derandomized (as tests/fuzz.py's ci profile): the same examples on every run.
@settings(max_examples=300, deadline=None, derandomize=True, database=None)
@given(name=_NAMES, port=st.integers(1, 65535), other=st.integers(1, 65535))
def test_no_foreign_name_passes_a_loopback_server(name, port, other):
    rule = HostRule.bound_to("127.0.0.1", port)
    try:  # labels of digits can make an address: 127.0.0.9 is loopback, 10.0.0.1 is not
        expected = ipaddress.ip_address(name).is_loopback
    except ValueError:
        expected = name == "localhost"
    assert rule.allows(f"{name}:{port}") == expected
    assert rule.allows(f"{name.upper()}:{port}") == expected  # names are case-insensitive
    assert not rule.allows(f"{name}:{other}") or other == port


@settings(max_examples=300, deadline=None, derandomize=True, database=None)
@given(address=st.ip_addresses(), port=st.integers(1, 65535))
def test_a_loopback_server_takes_exactly_the_loopback_addresses(address, port):
    rule = HostRule.bound_to("127.0.0.1", port)
    host = url_host(str(address))
    assert rule.allows(f"{host}:{port}") == address.is_loopback
    assert parse_host(f"{host}:{port}") == (address.compressed, port)


@settings(max_examples=300, deadline=None, derandomize=True, database=None)
@given(header=st.text(max_size=40))
def test_any_header_text_is_parsed_or_refused_never_an_error(header):
    parsed = parse_host(header)
    rule = HostRule.bound_to("127.0.0.1", 7000)
    assert rule.allows(header) == (
        parsed is not None and parsed[1] == 7000 and rule.allows(f"{url_host(parsed[0])}:7000")
    )
    assert "\n" not in rule.refusal(header)  # one line, whatever the header holds
