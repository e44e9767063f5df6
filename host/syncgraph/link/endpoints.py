"""Whether a device URL stays on this machine, decided from the URL alone.

Serial frames are not encrypted, so a network key sent over ``socket://`` to
another machine crosses that network in the clear. :func:`require_local` is
called before anything is opened: deciding needs no connection and no name
lookup (a DNS query would itself leave the machine), so only loopback
addresses written as such and the name ``localhost`` count as local.
"""

from __future__ import annotations

import ipaddress
import urllib.parse

from syncgraph.errors import LinkError

NETWORK_SCHEMES = ("socket", "rfc2217")
"""URL schemes whose bytes travel over IP."""


def remote_host(url: str | None) -> str | None:
    """The host named by a network URL if it is not this machine; None for loopback, serial ports and emu://."""
    if not url or "://" not in url:
        return None
    parts = urllib.parse.urlsplit(url)
    if parts.scheme.lower() not in NETWORK_SCHEMES:
        return None
    try:
        host = parts.hostname
    except ValueError:  # a malformed netloc: not provably local
        return parts.netloc or url
    if not host:
        return parts.netloc or url
    if host.lower() == "localhost":
        return None
    try:
        return None if ipaddress.ip_address(host).is_loopback else host
    except ValueError:  # a name: resolving it would already send a query off the machine
        return host


def require_local(url: str | None, *, insecure_remote: bool, what: str = "provision") -> None:
    """Refuse to send secrets over a network URL that leaves this machine, unless explicitly allowed.

    Raises:
        LinkError: ``url`` names another host and ``insecure_remote`` is False; the
            message says why and what to do.
    """
    host = remote_host(url)
    if host is None or insecure_remote:
        return
    raise LinkError(f"refusing to {what} over {url}: {host} is not this machine, and the network key would "
                    "cross the network unencrypted; use a serial port or a loopback address "
                    "(127.0.0.1, ::1, localhost), or pass --insecure-remote if you trust every hop to that host")
