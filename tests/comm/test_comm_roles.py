"""Who may do what over OPC UA, seen by two independent Python clients: asyncua and o6 (open62541).

Each session reads the attributes that depend on its user (UserAccessLevel,
UserWriteMask, UserExecutable) and tries a write; the PLC then shows whether it
landed. No Node.js needed: the role rules are checked wherever Python runs.
"""
from __future__ import annotations

import asyncio

import pytest
from asyncua import Client, ua

SETPOINT = 'ns=3;s="Steps"."Setpoint_kmh"'      # read-write, 0..50 km/h
COUNTER = 'ns=3;s="Counter"'                     # read-only
READ, READ_WRITE = 0x01, 0x03
IDENTITIES = {"anonymous": None, "viewer": ("vera", "viewer-pass"), "operator": ("olle", "operator-pass")}
POLICY = "http://opcfoundation.org/UA/SecurityPolicy#Basic256Sha256"


async def _asyncua(url: str, who: tuple[str, str] | None, comm_dir, value: float) -> dict:
    client = Client(url)
    await client.set_security_string(
        f"Basic256Sha256,SignAndEncrypt,{comm_dir / 'client_cert.der'},{comm_dir / 'client_key.pem'}")
    client.application_uri = "urn:camdrum:test-client"
    if who is not None:
        client.set_user(who[0])
        client.set_password(who[1])
    async with client:
        setpoint, counter = client.get_node(SETPOINT), client.get_node(COUNTER)
        out = {"user_access": [await n.read_attribute(ua.AttributeIds.UserAccessLevel) for n in (setpoint, counter)],
               "access": (await setpoint.read_attribute(ua.AttributeIds.AccessLevel)).Value.Value,
               "user_write_mask": (await setpoint.read_attribute(ua.AttributeIds.UserWriteMask)).Value.Value}
        out["user_access"] = [dv.Value.Value for dv in out["user_access"]]
        try:
            await setpoint.write_value(ua.DataValue(ua.Variant(value, ua.VariantType.Float)))
            out["write"] = "Good"
        except ua.UaStatusCodeError as exc:
            out["write"] = type(exc).__name__
    return out


def _o6(url: str, who: tuple[str, str] | None, comm_dir, value: float) -> dict:
    import o6

    kw = {"username": who[0], "password": who[1]} if who is not None else {}
    with o6.Client(url, certificate=comm_dir / "client_cert.der", privateKey=comm_dir / "client_key.pem",
                   securityMode=3, securityPolicy=POLICY, applicationUri="urn:camdrum:test-client", **kw) as client:
        out = {"user_access": [client.read(n, attr="UserAccessLevel") for n in (SETPOINT, COUNTER)],
               "access": client.read(SETPOINT, attr="AccessLevel"),
               "user_write_mask": client.read(SETPOINT, attr="UserWriteMask")}
        status = client.write(SETPOINT, o6.Float(value))
        out["write"] = "".join(w.title() for w in status.name.split("_"))     # BAD_USER_... -> BadUser...
    return out


@pytest.fixture(scope="module", params=["asyncua", "o6"])
def sessions(request, doors, comm_dir, plc):
    """Per identity: what the client read and whether its write landed in the PLC."""
    if request.param == "o6":
        pytest.importorskip("o6", reason="o6 (open62541 for Python) is a test dependency: pip install -e '.[test]'")
    url, results = doors.endpoints["opcua"], {}
    for k, (name, who) in enumerate(IDENTITIES.items()):
        value = 11.0 + k + (0.25 if request.param == "o6" else 0)      # a value no other session writes
        if request.param == "asyncua":
            out = asyncio.run(_asyncua(url, who, comm_dir, value))
        else:
            out = _o6(url, who, comm_dir, value)
        plc.wait_scans(3)
        out["landed"] = any(v == value for _, v in plc.landed("Setpoint_kmh"))
        results[name] = out
    return results


@pytest.mark.parametrize("name", ["anonymous", "viewer"])
def test_observers_are_told_they_may_only_read_and_cannot_write(sessions, name):
    out = sessions[name]
    assert out["access"] == READ_WRITE                 # the tag is writable, for someone
    assert out["user_access"] == [READ, READ]          # but not by this session
    assert out["user_write_mask"] == 0
    assert "UserAccessDenied" in out["write"] and not out["landed"]


def test_an_operator_is_told_it_may_write_and_can(sessions):
    out = sessions["operator"]
    assert out["user_access"] == [READ_WRITE, READ]    # the read-only tag stays read-only
    assert out["user_write_mask"] == 0
    assert out["write"] == "Good" and out["landed"]


def test_on_the_lab_conduit_nobody_may_write(lab_doors, comm_dir):
    out = asyncio.run(_asyncua(lab_doors.endpoints["opcua"], IDENTITIES["operator"], comm_dir, 5.0))
    assert out["access"] == READ and out["user_access"] == [READ, READ]
    assert out["write"] != "Good"


def test_one_command_trusts_a_refused_client(doors, tmp_path, capsys):
    """A new client is refused and kept in pki/rejected; `camdrum opcua trust --rejected` lets it in."""
    from asyncua.crypto import cert_gen, uacrypto
    from cryptography import x509
    from cryptography.x509.oid import ExtendedKeyUsageOID

    from plc.comm.trust import main as opcua_main

    key = cert_gen.generate_private_key()
    cert = cert_gen.generate_self_signed_app_certificate(
        key, "camdrum test newcomer", {}, [x509.UniformResourceIdentifier("urn:camdrum:test-client")],
        [ExtendedKeyUsageOID.CLIENT_AUTH], days=30)
    (tmp_path / "cert.der").write_bytes(uacrypto.der_from_x509(cert))
    (tmp_path / "key.pem").write_bytes(cert_gen.dump_private_key_as_pem(key))

    async def connect() -> int:
        client = Client(doors.endpoints["opcua"])
        await client.set_security_string(f"Basic256Sha256,SignAndEncrypt,{tmp_path / 'cert.der'},{tmp_path / 'key.pem'}")
        client.application_uri = "urn:camdrum:test-client"
        async with client:
            return await client.get_node('ns=3;s="Steps"."Step_Count"').read_value()

    with pytest.raises(Exception, match="BadCertificateUntrusted|BadSecurityChecksFailed|Untrusted|closed"):
        asyncio.run(connect())
    state = str(doors.state)
    assert opcua_main(["rejected", "--comm-state", state]) == 0 and "newcomer" in capsys.readouterr().out
    assert opcua_main(["trust", "--rejected", "--comm-state", state]) == 0
    assert "newcomer" in capsys.readouterr().out
    assert asyncio.run(connect()) == 3                 # no restart needed
