"""Server-side login sessions and the login rate limit.

A session is a random token in an HttpOnly, SameSite=Strict cookie; the server keeps
who it belongs to, the role and a CSRF token bound to it. Nothing in the cookie can be
forged into another role: it is only a key into this table.
"""
from __future__ import annotations

import hmac
import secrets
from collections import deque
from dataclasses import dataclass, field
from typing import Callable

from hmi.users import Role

NS_PER_S = 1_000_000_000


@dataclass
class Session:
    token: str
    user: str
    role: Role
    csrf: str
    last_seen_ns: int

    def csrf_ok(self, candidate: str | None) -> bool:
        return candidate is not None and hmac.compare_digest(candidate.encode(), self.csrf.encode())


@dataclass
class SessionTable:
    """Live sessions; `clock()` returns integer nanoseconds (injected so tests control expiry)."""

    clock: Callable[[], int]
    idle_timeout_ns: int = 8 * 3600 * NS_PER_S
    _sessions: dict[str, Session] = field(default_factory=dict)

    def open(self, user: str, role: Role) -> Session:
        now = self.clock()
        s = Session(secrets.token_urlsafe(32), user, role, secrets.token_urlsafe(32), now)
        self._sessions[s.token] = s
        return s

    def get(self, token: str | None) -> Session | None:
        """The session for `token` if it exists and has not idled out; touching it keeps it alive."""
        if not token:
            return None
        s = self._sessions.get(token)
        now = self.clock()
        if s is None:
            return None
        if now - s.last_seen_ns > self.idle_timeout_ns:
            del self._sessions[token]
            return None
        s.last_seen_ns = now
        return s

    def alive(self, token: str) -> bool:
        """Whether `token` is a live session, without touching it (an open page does not keep it alive)."""
        s = self._sessions.get(token)
        return s is not None and self.clock() - s.last_seen_ns <= self.idle_timeout_ns

    def close(self, token: str) -> None:
        self._sessions.pop(token, None)


@dataclass
class LoginLimiter:
    """At most `max_failures` failed logins per `window_ns`, per client address and per user name."""

    clock: Callable[[], int]
    max_failures: int = 5
    window_ns: int = 60 * NS_PER_S
    _failures: dict[str, deque[int]] = field(default_factory=dict)

    def _recent(self, key: str) -> deque[int]:
        q = self._failures.setdefault(key, deque())
        now = self.clock()
        while q and now - q[0] > self.window_ns:
            q.popleft()
        return q

    def retry_after_s(self, address: str, user: str) -> int:
        """0 if a login may be tried now, else the seconds to wait."""
        waits = []
        for key in (f"addr:{address}", f"user:{user}"):
            q = self._recent(key)
            if len(q) >= self.max_failures:
                waits.append((q[0] + self.window_ns - self.clock()) // NS_PER_S + 1)
        return max(waits, default=0)

    def failed(self, address: str, user: str) -> None:
        for key in (f"addr:{address}", f"user:{user}"):
            self._recent(key).append(self.clock())

    def succeeded(self, address: str, user: str) -> None:
        self._failures.pop(f"user:{user}", None)
