"""The OPC UA server, laid out as an S7-1200's (firmware V4.4 on) and secured as it is.

Address space, in the namespace ``http://www.siemens.com/simatic-s7-opcua`` (index
3, as on the CPU)::

    Objects / PLC_1 / Inputs / "HSC1_Count"            ns=3;s="HSC1_Count"
                    / Outputs / "Air_Valve"
                    / Memory / "Start_Button"
                    / DataBlocksGlobal / "Steps" / "Step1_Preset"   ns=3;s="Steps"."Step1_Preset"

Each tag is a variable of its S7 type's OPC UA type, with its description; a number
with a unit or limits is an analog item with EngineeringUnits and EURange. Values
follow the CPU's image every cycle (`follow`), so monitored items see each change.

Security: the policies of the configuration (None only if listed), client
certificates checked against a trust list (a refused one is kept under
``rejected/`` for an administrator to move), user names and passwords, and roles.
asyncua has no per-user write rights, so two thin hooks supply them:

- `WriteService` takes the place of asyncua's attribute service for Write: an
  observer's write is BadUserAccessDenied, a read-only tag's BadNotWritable, and an
  operator's write on a writable tag goes to the CPU's queue (the node itself changes
  when the CPU's next image shows the value), never into the address space directly;
- `DoorRules`, the permission ruleset, answers Write and Call with
  BadServiceUnsupported on the lab conduit, which has no write path at all;
- `user_attributes`, a post-read callback, answers the attributes that depend on the
  session's user from that user's rights: UserAccessLevel without the write bits for
  anyone but an operator, UserWriteMask 0 (no attribute but a value is ever writable),
  UserExecutable false on the lab conduit (where Call does not exist).
"""
from __future__ import annotations

import asyncio
import contextlib
import logging
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

from asyncua import Server, ua
from asyncua.common.callback import CallbackType, ServerItemCallback
from asyncua.common.utils import ServiceError
from asyncua.crypto import cert_gen, uacrypto
from asyncua.crypto.permission_rules import USER_TYPES, PermissionRuleset, User, UserRole
from asyncua.crypto.truststore import TrustStore
from asyncua.crypto.validator import CertificateValidator, CertificateValidatorOptions
from asyncua.server.address_space import AttributeService
from asyncua.server.user_managers import UserManager
from cryptography import x509
from cryptography.hazmat.primitives import serialization
from cryptography.x509.oid import ExtendedKeyUsageOID

from plc.comm import access
from plc.comm.access import AccessRules, Refused, Write
from plc.comm.config import CommConfig, Security
from plc.comm.image import ImageReader, tag_decoders
from plc.comm.users import OBSERVER, OPERATOR, Users
from plc.tags import Tag, TagTable

SIEMENS_NS = "http://www.siemens.com/simatic-s7-opcua"
DEVICE_NS = "urn:camdrum:soft-plc:device"
APPLICATION_URI = "urn:camdrum:soft-plc"
POLL_S = 0.002
"""How often the image is looked at for a new cycle: far below any cycle time or sampling interval."""

VARIANT = {"Bool": ua.VariantType.Boolean, "Byte": ua.VariantType.Byte, "Word": ua.VariantType.UInt16,
           "DWord": ua.VariantType.UInt32, "Int": ua.VariantType.Int16, "DInt": ua.VariantType.Int32,
           "Real": ua.VariantType.Float, "Time": ua.VariantType.Int32}
"""S7 type -> OPC UA built-in type, as the S7-1200's server maps them (TIME as Int32 milliseconds)."""
FOLDERS = {"I": "Inputs", "Q": "Outputs", "M": "Memory"}
POLICIES = {Security.none: ua.SecurityPolicyType.NoSecurity,
            Security.sign: ua.SecurityPolicyType.Basic256Sha256_Sign,
            Security.sign_and_encrypt: ua.SecurityPolicyType.Basic256Sha256_SignAndEncrypt}
UNECE = {"Hz": "HTZ", "A": "AMP", "W": "WTT", "rpm": "RPM", "h": "HUR", "°C": "CEL", "km/h": "KMH",
         "s": "SEC", "ms": "C26", "mm": "MMT", "N": "NEW", "V": "VLT", "%": "P1"}
"""Unit symbols of the tag table -> UN/CEFACT common codes (OPC UA's EUInformation.UnitId)."""
STATUS = {access.READ_ONLY: ua.StatusCodes.BadNotWritable, access.LIMITS: ua.StatusCodes.BadOutOfRange,
          access.TYPE: ua.StatusCodes.BadTypeMismatch, access.ABSENT: ua.StatusCodes.BadNodeIdUnknown,
          access.ADDRESS: ua.StatusCodes.BadNotWritable, access.UNTAGGED: ua.StatusCodes.BadNotWritable}

USER_ATTRIBUTES = (ua.AttributeIds.UserAccessLevel, ua.AttributeIds.UserWriteMask, ua.AttributeIds.UserExecutable)
WRITE_BITS = ua.AccessLevel.CurrentWrite.mask | ua.AccessLevel.HistoryWrite.mask
log = logging.getLogger(__name__)


def tag_nodeid(tag: Tag, config: CommConfig, ns: int) -> ua.NodeId:
    a = tag.location
    name = f'"{config.db_name(a.db)}"."{tag.name}"' if a.db is not None else f'"{tag.name}"'
    return ua.NodeId(name, ns)


class RoleUsers(UserManager):
    """Users from the users file; anonymous sessions (when allowed) are observers. Nobody is Admin."""

    def __init__(self, users: Users, anonymous: bool) -> None:
        self._users, self._anonymous = users, anonymous
        self.roles: dict[str | None, str] = {None: OBSERVER}

    def get_user(self, iserver: Any, username: str | None = None, password: str | None = None,
                 certificate: Any = None) -> User | None:
        if username is None:
            return User(role=UserRole.User, name=None) if self._anonymous else None
        role = self._users.role(username, password or "")
        if role is None:
            log.warning("OPC UA: wrong user name or password for %r", username)
            return None
        self.roles[username] = role
        return User(role=UserRole.User, name=username)


class DoorRules(PermissionRuleset):
    """The services a session may use; on the lab conduit Write and Call do not exist."""

    WRITE_SERVICES = (ua.ObjectIds.WriteRequest_Encoding_DefaultBinary, ua.ObjectIds.CallRequest_Encoding_DefaultBinary)

    def __init__(self, writes: bool) -> None:
        self._absent = set() if writes else {ua.NodeId(i) for i in self.WRITE_SERVICES}
        self._allowed = {ua.NodeId(i) for i in USER_TYPES} - self._absent

    def check_validity(self, user: User, action_type_id: ua.NodeId, body: Any) -> bool:
        if action_type_id in self._absent:
            raise ServiceError(ua.StatusCodes.BadServiceUnsupported)
        return user.role is not UserRole.Anonymous and action_type_id in self._allowed


class WriteService(AttributeService):
    """Write, per item: role, tag access and limits, then the CPU's queue; see the module docstring."""

    def __init__(self, aspace: Any, door: "OpcUaDoor") -> None:
        super().__init__(aspace)
        self._door = door

    async def write(self, params: ua.WriteParameters, user: User = User(role=UserRole.Admin)) -> list[ua.StatusCode]:
        if user.role == UserRole.Admin:          # the server's own session
            return await super().write(params, user)
        return await self._door.write(params.NodesToWrite, user)


class OpcUaDoor:
    """One OPC UA server over the CPU's image. `channel` is the write path (None on the lab conduit)."""

    def __init__(self, image: ImageReader, tags: TagTable, rules: AccessRules, config: CommConfig,
                 host: str, port: int, state: Path, channel: Any | None, lab: bool) -> None:
        self.image, self.tags, self.rules, self.config = image, tags, rules, config
        self.host, self.port, self.state, self.channel, self.lab = host, port, state, channel, lab
        self.users = RoleUsers(Users.load(config.opcua.users_file), config.opcua.anonymous)
        self.server = Server(user_manager=self.users)
        self._nodes: dict[ua.NodeId, Tag] = {}
        self._follow: list[tuple[ua.NodeId, Any, ua.VariantType]] = []
        self._follower: asyncio.Task | None = None

    @property
    def url(self) -> str:
        return f"opc.tcp://{self.host}:{self.port}/"

    async def start(self) -> None:
        cfg, server = self.config.opcua, self.server
        await server.init()
        server.set_endpoint(self.url)
        server.set_server_name(f"camdrum soft-PLC {cfg.plc_name} (S7-1200 OPC UA)"
                               + (" lab conduit, read-only" if self.lab else ""))
        await server.set_application_uri(APPLICATION_URI)
        certificate, key = cfg.certificate, cfg.private_key
        if certificate is None:
            certificate, key = own_certificate(self.state / "pki" / "own", self.host)
        for field, path, load, what in (("certificate", certificate, server.load_certificate, "an X.509 certificate"),
                                        ("private_key", key, server.load_private_key, "an unencrypted private key")):
            try:
                await load(str(path))
            except (ValueError, TypeError, OSError):   # the parser's own words name no file
                raise ValueError(f"opcua.{field} {path}: expected {what}, PEM or DER") from None
        security = [Security.sign_and_encrypt] if self.lab else cfg.security
        server.set_security_policy([POLICIES[s] for s in security], permission_ruleset=DoorRules(writes=not self.lab))
        tokens = [ua.UserNameIdentityToken] + ([ua.AnonymousIdentityToken] if cfg.anonymous else [])
        server.set_identity_tokens(tokens)
        server.set_certificate_validator(TrustList([self.state / "pki" / "trusted", *cfg.trusted], cfg.revoked,
                                                   self.state / "pki" / "rejected"))
        server.iserver.attribute_service = WriteService(server.iserver.aspace, self)
        server.subscribe_server_callback(CallbackType.PostRead, self.user_attributes)
        await self._build()
        await server.start()
        self._follower = asyncio.get_running_loop().create_task(self.follow())

    async def stop(self) -> None:
        # The follower reads the shared image, which the caller closes next: it must be gone first.
        if self._follower is not None:
            self._follower.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await self._follower
        await self.server.stop()

    # -- the address space --------------------------------------------------------

    async def _build(self) -> None:
        server = self.server
        await server.register_namespace(DEVICE_NS)
        ns = await server.register_namespace(SIEMENS_NS)
        plc = await server.nodes.objects.add_object(ua.NodeId("PLC", ns), ua.QualifiedName(self.config.opcua.plc_name, ns))
        parents: dict[str, Any] = {}
        for key, name in FOLDERS.items():
            parents[key] = await plc.add_folder(ua.NodeId(name, ns), ua.QualifiedName(name, ns))
        blocks = await plc.add_folder(ua.NodeId("DataBlocksGlobal", ns), ua.QualifiedName("DataBlocksGlobal", ns))
        for db in sorted(self.tags.data_blocks):
            name = self.config.db_name(db)
            parents[f"DB{db}"] = await blocks.add_object(ua.NodeId(f'"{name}"', ns), ua.QualifiedName(name, ns))
        items: list[ua.AddNodesItem] = []
        for tag in self.tags:
            nodeid = tag_nodeid(tag, self.config, ns)
            self._nodes[nodeid] = tag
            items += _variable_items(tag, nodeid, parents[tag.location.key].nodeid, ns,
                                     writable=tag.access == "read-write" and not self.lab and not self.rules.read_only)
        results = await server.iserver.isession.add_nodes(items)
        for r in results:
            r.StatusCode.check()
        decoders = dict((t.name, d) for t, d in tag_decoders(self.image.layout, self.tags))
        self._follow = [(nodeid, decoders[tag.name], VARIANT[tag.type]) for nodeid, tag in self._nodes.items()]

    async def follow(self) -> None:
        """Copy each new cycle's values into the nodes; a change reaches subscribers at their next publish."""
        last_seq, last = -1, [None] * len(self._follow)
        write = self.server.iserver.aspace.write_attribute_value
        value_attr = ua.AttributeIds.Value
        while True:
            snapshot = self.image.snapshot()
            if snapshot.seq != last_seq:
                last_seq, data = snapshot.seq, snapshot.data
                stamp = datetime.fromtimestamp(snapshot.wall_ns / 1e9, timezone.utc)
                now = datetime.now(timezone.utc)
                for k, (nodeid, decode, vtype) in enumerate(self._follow):
                    value = decode(data)
                    if value != last[k]:
                        last[k] = value
                        await write(nodeid, value_attr, ua.DataValue(ua.Variant(value, vtype),
                                                                     SourceTimestamp=stamp, ServerTimestamp=now))
            await asyncio.sleep(POLL_S)

    # -- the user's own rights ----------------------------------------------------

    def user_attributes(self, event: ServerItemCallback, _dispatcher: Any) -> None:
        """Rewrite, in the Read's results, each attribute that depends on the user (see the module docstring)."""
        user = event.user
        if user is None or user.role == UserRole.Admin:
            return
        operator = self.users.roles.get(user.name, OBSERVER) == OPERATOR
        results = event.response_params
        for k, rv in enumerate(event.request_params.NodesToRead):
            attribute, dv = rv.AttributeId, results[k]
            if attribute not in USER_ATTRIBUTES or dv.StatusCode is not None and not dv.StatusCode.is_good():
                continue
            if attribute == ua.AttributeIds.UserAccessLevel:
                level = dv.Value.Value if operator else dv.Value.Value & ~WRITE_BITS
                value = ua.Variant(level, ua.VariantType.Byte)
            elif attribute == ua.AttributeIds.UserWriteMask:
                value = ua.Variant(0, ua.VariantType.UInt32)
            else:
                value = ua.Variant(bool(dv.Value.Value) and not self.lab, ua.VariantType.Boolean)
            results[k] = ua.DataValue(value)

    # -- writes -------------------------------------------------------------------

    async def write(self, nodes: list[ua.WriteValue], user: User) -> list[ua.StatusCode]:
        role = self.users.roles.get(user.name, OBSERVER)
        who = {"user": user.name, "role": role}
        codes: list[int] = []
        passed: list[tuple[int, Write]] = []
        snapshot = self.image.snapshot()
        for k, wv in enumerate(nodes):
            tag = self._nodes.get(wv.NodeId)
            requested = wv.Value.Value.Value if wv.Value and wv.Value.Value else None
            why = self._refusal(tag, wv, role)
            if why is None:
                try:
                    value = self.rules.check(tag.name, _python(requested, VARIANT[tag.type], wv.Value.Value.VariantType))
                except Refused as exc:
                    why = STATUS[exc.kind], exc.reason
            if why is not None:
                codes.append(why[0])
                if self.channel is not None and tag is not None:
                    self.channel.refused("opcua", who, tag.name, requested, why[1])
                continue
            codes.append(ua.StatusCodes.Good)
            passed.append((k, Write(tag.name, value, access.tag_value(snapshot, tag))))
        if passed:
            failure = await self.channel.submit_async("opcua", who, [w for _, w in passed])
            if failure is not None:
                for k, _ in passed:
                    codes[k] = ua.StatusCodes.BadNotWritable
        return [ua.StatusCode(c) for c in codes]

    def _refusal(self, tag: Tag | None, wv: ua.WriteValue, role: str) -> tuple[int, str] | None:
        if tag is None:
            return ua.StatusCodes.BadNotWritable, "not a tag of the PLC"
        if wv.AttributeId != ua.AttributeIds.Value or wv.IndexRange:
            return ua.StatusCodes.BadNotWritable, "only a tag's whole value can be written"
        if role != OPERATOR:
            return ua.StatusCodes.BadUserAccessDenied, f"{role}s may not write"
        if self.channel is None:
            return ua.StatusCodes.BadNotWritable, "this server has no write path"
        if wv.Value is None or wv.Value.Value is None:
            return ua.StatusCodes.BadTypeMismatch, "no value"
        return None


def _python(value: Any, wanted: ua.VariantType, given: ua.VariantType) -> Any:
    if given != wanted:
        raise Refused(access.TYPE, f"expected {wanted.name}, got {given.name}")
    return value


def _variable_items(tag: Tag, nodeid: ua.NodeId, parent: ua.NodeId, ns: int, writable: bool) -> list[ua.AddNodesItem]:
    """The AddNodes items for one tag: the variable and, for an analog item, its properties."""
    vtype = VARIANT[tag.type]
    zero = False if tag.type == "Bool" else 0.0 if tag.type == "Real" else 0
    analog = tag.type not in ("Bool", "Time") and (tag.unit or tag.min is not None or tag.max is not None)
    level = ua.AccessLevel.CurrentRead.mask | (ua.AccessLevel.CurrentWrite.mask if writable else 0)
    attrs = ua.VariableAttributes(
        DisplayName=ua.LocalizedText(tag.name), Description=ua.LocalizedText(tag.description or tag.name),
        Value=ua.Variant(zero, vtype), DataType=ua.NodeId(vtype.value), ValueRank=ua.ValueRank.Scalar,
        AccessLevel=level, UserAccessLevel=level, WriteMask=0, UserWriteMask=0, Historizing=False)
    item = ua.AddNodesItem(
        ParentNodeId=parent, ReferenceTypeId=ua.NodeId(ua.ObjectIds.Organizes), RequestedNewNodeId=nodeid,
        BrowseName=ua.QualifiedName(tag.name, ns), NodeClass=ua.NodeClass.Variable, NodeAttributes=attrs,
        TypeDefinition=ua.NodeId(ua.ObjectIds.BaseAnalogType if analog else ua.ObjectIds.BaseDataVariableType))
    items = [item]
    if analog and (tag.min is not None or tag.max is not None):
        lo = tag.min if tag.min is not None else -3.402823e38
        hi = tag.max if tag.max is not None else 3.402823e38
        items.append(_property(nodeid, "EURange", ua.Variant(ua.Range(Low=lo, High=hi)), ua.ObjectIds.Range))
    if analog and tag.unit:
        info = ua.EUInformation(NamespaceUri="http://www.opcfoundation.org/UA/units/un/cefact",
                                UnitId=_unit_id(tag.unit), DisplayName=ua.LocalizedText(tag.unit),
                                Description=ua.LocalizedText(tag.unit))
        items.append(_property(nodeid, "EngineeringUnits", ua.Variant(info), ua.ObjectIds.EUInformation))
    return items


def _property(parent: ua.NodeId, name: str, value: ua.Variant, datatype: int) -> ua.AddNodesItem:
    attrs = ua.VariableAttributes(DisplayName=ua.LocalizedText(name), Value=value, DataType=ua.NodeId(datatype),
                                  ValueRank=ua.ValueRank.Scalar, AccessLevel=ua.AccessLevel.CurrentRead.mask,
                                  UserAccessLevel=ua.AccessLevel.CurrentRead.mask)
    return ua.AddNodesItem(
        ParentNodeId=parent, ReferenceTypeId=ua.NodeId(ua.ObjectIds.HasProperty),
        RequestedNewNodeId=ua.NodeId(f"{parent.Identifier}.{name}", parent.NamespaceIndex),
        BrowseName=ua.QualifiedName(name, 0), NodeClass=ua.NodeClass.Variable, NodeAttributes=attrs,
        TypeDefinition=ua.NodeId(ua.ObjectIds.PropertyType))


def _unit_id(unit: str) -> int:
    code = UNECE.get(unit)
    if code is None:
        return -1
    value = 0
    for c in code:
        value = value << 8 | ord(c)
    return value


class TrustList:
    """Client certificates must be trusted (a folder of .der/.pem), unexpired and not revoked.

    The folders are read again at every session, so a certificate moved from
    ``rejected/`` into a trusted folder works without a restart.
    """

    OPTIONS = (CertificateValidatorOptions.TIME_RANGE | CertificateValidatorOptions.URI
               | CertificateValidatorOptions.TRUSTED | CertificateValidatorOptions.REVOKED
               | CertificateValidatorOptions.PEER_CLIENT)

    def __init__(self, trusted: list[Path], revoked: list[Path], rejected: Path) -> None:
        trusted[0].mkdir(parents=True, exist_ok=True)      # the state folder's own trust list
        self._store = TrustStore([p for p in trusted if p.is_dir()], [p for p in revoked if p.is_dir()])
        self._rejected = rejected

    async def __call__(self, cert: x509.Certificate, app: ua.ApplicationDescription) -> None:
        try:
            try:
                await self._store.load()
            except ValueError:                  # no certificate trusted at all
                raise ServiceError(ua.StatusCodes.BadCertificateUntrusted) from None
            await CertificateValidator(self.OPTIONS, self._store).validate(cert, app)
        except ServiceError:
            self._rejected.mkdir(parents=True, exist_ok=True)
            der = cert.public_bytes(serialization.Encoding.DER)
            (self._rejected / f"{cert.fingerprint(cert.signature_hash_algorithm).hex()[:16]}.der").write_bytes(der)
            log.warning("OPC UA: client certificate %s refused; kept in %s", cert.subject.rfc4514_string(),
                        self._rejected)
            raise


def own_certificate(folder: Path, host: str) -> tuple[Path, Path]:
    """The server's certificate and key in `folder`, made (self-signed, 5 years) on first use."""
    cert_path, key_path = folder / "server_cert.der", folder / "server_key.pem"
    if cert_path.is_file() and key_path.is_file():
        return cert_path, key_path
    folder.mkdir(parents=True, exist_ok=True)
    key = cert_gen.generate_private_key()
    names = [x509.UniformResourceIdentifier(APPLICATION_URI), x509.DNSName("localhost")]
    if host not in ("127.0.0.1", "localhost", "0.0.0.0", "::", "::1"):
        names.append(x509.DNSName(host))
    cert = cert_gen.generate_self_signed_app_certificate(
        key, "camdrum soft-PLC", {"organizationName": "Cam Drum"}, names,
        [ExtendedKeyUsageOID.SERVER_AUTH, ExtendedKeyUsageOID.CLIENT_AUTH], days=5 * 365)
    key_path.write_bytes(cert_gen.dump_private_key_as_pem(key))
    key_path.chmod(0o600)
    cert_path.write_bytes(uacrypto.der_from_x509(cert))
    return cert_path, key_path
