"""Shared fixtures of the HMI tests: a small tag table, users, and an HMI on an in-memory PLC."""
from __future__ import annotations

import contextlib
from pathlib import Path

import pytest
from aiohttp.test_utils import TestClient, TestServer

from hmi.hmi_config import load_hmi_config
from hmi.plc_link import MemoryLink
from hmi.server import HmiServer, make_app
from hmi.texts import Texts
from hmi.users import Role, UserStore, add_user
from plc.tags import TagTable

HERE = Path(__file__).parent
OPERATOR = ("olle", "operator-pw-1")
VIEWER = ("lisa", "viewer-pw-12")
ENGINEER = ("erik", "engineer-pw-1")


def bench_logic(values: dict) -> None:
    """A toy program: the start button runs the motor at 18 km/h, the stop button stops it."""
    if values["Start_Button"]:
        values["Motor_Run"], values["Speed_Kmh"] = True, 18.0
    if values["Stop_Button"]:
        values["Motor_Run"], values["Speed_Kmh"] = False, 0.0


@pytest.fixture(scope="session")
def tags() -> TagTable:
    return TagTable.load(HERE / "fixture_tags.yaml")


@pytest.fixture(scope="session")
def users_file(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("users") / "hmi_users.yaml"
    add_user(path, OPERATOR[0], Role.operator, OPERATOR[1])
    add_user(path, VIEWER[0], Role.viewer, VIEWER[1])
    add_user(path, ENGINEER[0], Role.engineer, ENGINEER[1])
    return path


@pytest.fixture
def make_hmi(tags, users_file, tmp_path):
    """`make_hmi(lab=False, state=None)`: an HmiServer on a MemoryLink running `bench_logic`."""
    def make(lab: bool = False, state: Path | None = None, link=None) -> HmiServer:
        link = link or MemoryLink(list(tags), logic=bench_logic)
        config = load_hmi_config(HERE / "fixture_hmi.yaml", set(tags.tags))
        return HmiServer(link, UserStore.load(users_file), config, state or tmp_path / "state", lab=lab,
                         texts=Texts(ui={}))
    return make


@contextlib.asynccontextmanager
async def serve(hmi: HmiServer):
    """A real server on loopback and a client with its own cookie jar."""
    client = TestClient(TestServer(make_app(hmi), host="127.0.0.1"))
    await client.start_server()
    try:
        yield client
    finally:
        await client.close()


def origin(client: TestClient) -> str:
    return str(client.make_url("/")).rstrip("/")


async def login(client: TestClient, who: tuple[str, str]) -> str:
    """Log in; return the session's CSRF token."""
    r = await client.post("/login", json={"user": who[0], "password": who[1]}, headers={"Origin": origin(client)})
    assert r.status == 200, await r.text()
    info = await (await client.get("/api/session")).json()
    return info["csrf"]
