"""HMI users: names, roles and scrypt password hashes kept in a YAML file.

The file never holds a password, only `scrypt(password, salt)` with a per-user random
salt, so a copy of it does not give away a login.
"""
from __future__ import annotations

import hashlib
import hmac
import secrets
from enum import Enum
from pathlib import Path

import yaml
from pydantic import BaseModel, ConfigDict, Field

from plc.yamlfile import YamlDoc

# scrypt cost: 16 MiB of memory per check, about 50 ms; slow enough to make a stolen
# file expensive to attack, fast enough for a login.
SCRYPT_N, SCRYPT_R, SCRYPT_P = 2**14, 8, 1


class Role(str, Enum):
    viewer = "viewer"
    """Reads every screen; cannot press a button or write a value (the lab)."""
    operator = "operator"
    """Buttons and value entry, within the tag table's access and limits; chooses and starts programs."""
    engineer = "engineer"
    """An operator who also edits, copies and saves the test programs of the library."""

    @property
    def operates(self) -> bool:
        """May press buttons, enter values, acknowledge alarms and choose programs."""
        return self in (Role.operator, Role.engineer)


class User(BaseModel):
    model_config = ConfigDict(extra="forbid")
    role: Role
    salt: str = Field(pattern=r"^[0-9a-f]{32}$", description="16 random bytes, hex")
    scrypt: str = Field(pattern=r"^[0-9a-f]{64}$", description="32-byte scrypt hash, hex")
    n: int = SCRYPT_N
    r: int = SCRYPT_R
    p: int = SCRYPT_P


class UsersFile(BaseModel):
    model_config = ConfigDict(extra="forbid")
    users: dict[str, User] = {}


def _hash(password: str, salt: bytes, n: int, r: int, p: int) -> bytes:
    return hashlib.scrypt(password.encode("utf-8"), salt=salt, n=n, r=r, p=p, maxmem=2**26, dklen=32)


def make_user(password: str, role: Role) -> User:
    salt = secrets.token_bytes(16)
    return User(role=role, salt=salt.hex(), scrypt=_hash(password, salt, SCRYPT_N, SCRYPT_R, SCRYPT_P).hex())


class UserStore:
    """The users of one HMI, checked against their stored hashes."""

    def __init__(self, users: dict[str, User]):
        self._users = dict(users)
        # A login for an unknown name costs the same as for a known one, so timing
        # does not tell which names exist.
        self._decoy = make_user(secrets.token_hex(8), Role.viewer)

    @classmethod
    def load(cls, path: str | Path) -> "UserStore":
        path = Path(path)
        if not path.exists():
            return cls({})
        return cls(_load(path).users)

    def __len__(self) -> int:
        return len(self._users)

    def role(self, name: str) -> Role | None:
        """The user's role, or None if there is no such user (any more)."""
        user = self._users.get(name)
        return user.role if user is not None else None

    def verify(self, name: str, password: str) -> Role | None:
        """The user's role if the password is right, else None. Takes the scrypt time: call it off the event loop."""
        user = self._users.get(name)
        check = user or self._decoy
        digest = _hash(password, bytes.fromhex(check.salt), check.n, check.r, check.p)
        ok = hmac.compare_digest(digest, bytes.fromhex(check.scrypt))
        return user.role if (user is not None and ok) else None


def _load(path: Path) -> UsersFile:
    doc = YamlDoc.load(path)
    return doc.validate(UsersFile, doc.data if doc.data is not None else {})


def add_user(path: str | Path, name: str, role: Role, password: str) -> None:
    """Add or replace `name` in the users file at `path` (created if missing)."""
    if not name or not name.replace("_", "").replace("-", "").replace(".", "").isalnum():
        raise ValueError(f"user name {name!r}: expected letters, digits, '_', '-' or '.'")
    if len(password) < 8:
        raise ValueError("password: expected at least 8 characters")
    path = Path(path)
    current = _load(path) if path.exists() else UsersFile()
    current.users[name] = make_user(password, role)
    data = {"users": {k: v.model_dump(mode="json") for k, v in current.users.items()}}
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text("# camdrum HMI users: scrypt hashes only (camdrum hmi --add-user NAME --role R)\n"
                   + yaml.safe_dump(data, sort_keys=True), encoding="utf-8")
    tmp.chmod(0o600)
    tmp.replace(path)
