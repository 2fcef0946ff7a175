"""`camdrum opcua`: the OPC UA door's trust list, without moving files by hand.

    camdrum opcua rejected [--comm-state DIR]          the refused client certificates, newest first
    camdrum opcua trust FILE... [--comm-state DIR]     trust these certificates (DER or PEM)
    camdrum opcua trust --rejected [--comm-state DIR]  trust every refused one (a lab's first connection)

A client the server has not seen is refused (BadCertificateUntrusted) and its
certificate kept in ``<state>/pki/rejected``. Trusting it copies it, as DER, into
``<state>/pki/trusted`` and takes it out of ``rejected``; the running server reads the
folder again at the client's next attempt, so no restart is needed.
"""
from __future__ import annotations

import argparse
import sys
from datetime import datetime, timezone
from pathlib import Path

from cryptography import x509
from cryptography.hazmat.primitives import serialization


def load_certificate(path: Path) -> x509.Certificate:
    """A certificate from a DER or PEM file; ValueError naming the file if it is neither."""
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise ValueError(f"{path}: cannot read it ({exc.strerror})") from None
    for load in (x509.load_der_x509_certificate, x509.load_pem_x509_certificate):
        try:
            return load(data)
        except ValueError:
            continue
    raise ValueError(f"{path}: expected an X.509 certificate, DER or PEM")


def trust(paths: list[Path], state: Path) -> list[Path]:
    """Copy each certificate into the trust list; returns where they went."""
    certificates = [(p, load_certificate(p)) for p in paths]        # every file checked before any is copied
    trusted, rejected = state / "pki" / "trusted", state / "pki" / "rejected"
    trusted.mkdir(parents=True, exist_ok=True)
    placed = []
    for path, cert in certificates:
        target = trusted / f"{cert.fingerprint(cert.signature_hash_algorithm).hex()[:16]}.der"
        target.write_bytes(cert.public_bytes(serialization.Encoding.DER))
        if path.resolve().parent == rejected.resolve():
            path.unlink()
        placed.append(target)
    return placed


def _describe(path: Path) -> str:
    cert = load_certificate(path)
    uri = ""
    try:
        names = cert.extensions.get_extension_for_class(x509.SubjectAlternativeName).value
        uri = " ".join(names.get_values_for_type(x509.UniformResourceIdentifier))
    except x509.ExtensionNotFound:
        pass
    when = datetime.fromtimestamp(path.stat().st_mtime, timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    return f"{path}  {cert.subject.rfc4514_string()}  {uri}  (refused {when})"


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="camdrum opcua", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="action", required=True)
    listing = sub.add_parser("rejected", help="list the refused client certificates")
    t = sub.add_parser("trust", help="trust client certificates")
    t.add_argument("files", nargs="*", type=Path, metavar="FILE", help="certificate files, DER or PEM")
    t.add_argument("--rejected", action="store_true", help="trust every certificate refused so far")
    for p in (listing, t):
        p.add_argument("--comm-state", metavar="DIR", default="camdrum-out/comm",
                       help="the doors' state folder, as given to camdrum run or hmi (default %(default)s)")
    args = parser.parse_args(argv)
    state = Path(args.comm_state)
    rejected = sorted((state / "pki" / "rejected").glob("*.der"), key=lambda p: -p.stat().st_mtime)
    try:
        if args.action == "rejected":
            for path in rejected:
                print(_describe(path))
            if not rejected:
                print(f"no refused certificate in {state / 'pki' / 'rejected'}")
            return 0
        files = list(args.files) + (rejected if args.rejected else [])
        if not files:
            t.error("give certificate files, or --rejected")
        for path in trust(files, state):
            print(f"trusted: {_describe(path).split('  (refused')[0]}")
    except ValueError as exc:
        print(f"camdrum opcua: {exc}", file=sys.stderr)
        return 2
    return 0
