"""Two network namespaces joined by a link with Wi-Fi-like delay and loss, for system tests.

``wifi_link()`` prefers the kernel's own emulator: a veth pair with a ``netem`` qdisc on each
end.  Where the kernel has no netem (``tc`` answers "Specified qdisc kind is unknown", as on
these CI machines), the link is a pair of TUN devices, one in each namespace, with a userspace
relay between them that delays each packet by a uniform 10-30 ms (20 +- 10 ms, like
``netem delay 20ms 10ms``; packets may overtake each other, as with netem) and drops 5 % of them
independently in each direction.  ``link.kind`` says which one was built.

Needs CAP_NET_ADMIN (``ip netns add``); :func:`wifi_link` raises :class:`NamespaceUnavailable`
with the reason where namespaces cannot be created, and the test skips with that reason.
"""

from __future__ import annotations

import contextlib
import fcntl
import heapq
import os
import random
import select
import shutil
import struct
import subprocess
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass, field

_TUNSETIFF = 0x400454CA
_IFF_TUN, _IFF_NO_PI = 0x0001, 0x1000


class NamespaceUnavailable(RuntimeError):
    """Network namespaces cannot be created here (the reason is the message)."""


@dataclass
class Link:
    kind: str
    namespaces: tuple[str, str]
    addresses: tuple[str, str]
    delay: float
    jitter: float
    loss: float
    stats: dict[str, int] = field(default_factory=lambda: {"packets": 0, "dropped": 0})

    def prefix(self, side: int) -> list[str]:
        """Command prefix running a program in namespace ``side`` (0 or 1) with the other side
        as its DDS static peer (discovery stays LOCALHOST: nothing goes elsewhere)."""
        return ["ip", "netns", "exec", self.namespaces[side], "env",
                f"ROS_STATIC_PEERS={self.addresses[1 - side]}"]


def _ip(*args: str, check: bool = True) -> subprocess.CompletedProcess:
    return subprocess.run(["ip", *args], check=check, capture_output=True, text=True)


def _netem_args(delay: float, jitter: float, loss: float) -> list[str]:
    return ["netem", "delay", f"{delay * 1e3:g}ms", f"{jitter * 1e3:g}ms",
            "loss", f"{loss * 100:g}%"]


class _Relay(threading.Thread):
    """Moves packets between two TUN file descriptors with random delay and loss."""

    def __init__(self, fds: tuple[int, int], link: Link, seed: int = 1) -> None:
        super().__init__(daemon=True, name="netem-relay")
        self.fds, self.link = fds, link
        self.rng = random.Random(seed)
        self.stop = threading.Event()

    def run(self) -> None:
        a, b = self.fds
        lo, hi = self.link.delay - self.link.jitter, self.link.delay + self.link.jitter
        pending: list[tuple[float, int, int, bytes]] = []
        n = 0
        while not self.stop.is_set():
            wait = max(0.0, pending[0][0] - time.monotonic()) if pending else 0.05
            try:
                ready, _, _ = select.select([a, b], [], [], min(wait, 0.05))
                for fd in ready:
                    packet = os.read(fd, 65536)
                    n += 1
                    self.link.stats["packets"] += 1
                    if self.rng.random() < self.link.loss:
                        self.link.stats["dropped"] += 1
                        continue
                    due = time.monotonic() + self.rng.uniform(lo, hi)
                    heapq.heappush(pending, (due, n, b if fd == a else a, packet))
                now = time.monotonic()
                while pending and pending[0][0] <= now:
                    _due, _n, out, packet = heapq.heappop(pending)
                    os.write(out, packet)
            except OSError:
                return  # a namespace (and its device) went away: the link is being torn down


def _tun(name: str) -> int:
    fd = os.open("/dev/net/tun", os.O_RDWR)
    fcntl.ioctl(fd, _TUNSETIFF, struct.pack("16sH", name.encode(), _IFF_TUN | _IFF_NO_PI))
    return fd


@contextlib.contextmanager
def wifi_link(delay: float = 0.020, jitter: float = 0.010, loss: float = 0.05) -> Iterator[Link]:
    """Two fresh namespaces ``(robot side, controller side)`` joined by a lossy, late link."""
    if shutil.which("ip") is None:
        raise NamespaceUnavailable("iproute2 (ip) is not installed")
    tag = f"wbc{os.getpid() % 100000}"
    names = (f"{tag}r", f"{tag}c")
    addresses = ("10.77.0.1", "10.77.0.2")
    made: list[str] = []
    relay = None
    fds: list[int] = []
    try:
        for ns in names:
            res = _ip("netns", "add", ns, check=False)
            if res.returncode != 0:
                raise NamespaceUnavailable(f"ip netns add failed: {res.stderr.strip()}")
            made.append(ns)
            _ip("-n", ns, "link", "set", "lo", "up")
        devs = (f"{tag}a", f"{tag}b")
        _ip("link", "add", devs[0], "type", "veth", "peer", "name", devs[1])
        for ns, dev in zip(names, devs, strict=True):
            _ip("link", "set", dev, "netns", ns)
        netem = all(subprocess.run(
            ["ip", "netns", "exec", ns, "tc", "qdisc", "add", "dev", dev, "root",
             *_netem_args(delay, jitter, loss)],
            capture_output=True).returncode == 0 for ns, dev in zip(names, devs, strict=True))
        if netem:
            # A packet meets only its sender's egress qdisc: each direction gets the figures.
            link = Link("veth+netem", names, addresses, delay, jitter, loss)
            for ns, dev, me in zip(names, devs, addresses, strict=True):
                _ip("-n", ns, "addr", "add", f"{me}/24", "dev", dev)
                _ip("-n", ns, "link", "set", dev, "up")
        else:
            for ns, dev in zip(names, devs, strict=True):
                _ip("-n", ns, "link", "del", dev, check=False)
            link = Link("tun+userspace relay", names, addresses, delay, jitter, loss)
            for i, (ns, me, peer) in enumerate(zip(names, addresses, addresses[::-1],
                                                   strict=True)):
                dev = f"{tag}t{i}"
                fds.append(_tun(dev))
                _ip("link", "set", dev, "netns", ns)
                _ip("-n", ns, "addr", "add", me, "peer", peer, "dev", dev)
                _ip("-n", ns, "link", "set", dev, "multicast", "on", "up")
            relay = _Relay((fds[0], fds[1]), link)
            relay.start()
        yield link
    finally:
        if relay is not None:
            relay.stop.set()
            relay.join(timeout=2)
        for fd in fds:
            os.close(fd)
        for ns in made:
            _ip("netns", "del", ns, check=False)
