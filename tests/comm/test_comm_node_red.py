"""Node-RED, headless, reads the same tags over both doors, set up as a lab user would.

The flow: an `s7 endpoint` (node-red-contrib-s7) polling five tags every 200 ms, and an
`OpcUa-Client` (node-red-contrib-opcua) reading the same five every 300 ms on the None
endpoint; both write what they get to a JSON-lines file, which the test compares with
the PLC. Node-RED's OPC UA client makes itself a certificate the server has never
seen, and is refused: `camdrum opcua trust` on the refused certificate, the one
documented command, lets it in at its next attempt, without a restart of either side.
(node-red-contrib-opcua 0.2.354 ignores a certificate file given to the client node, so
the certificate is Node-RED's own, as a lab user meets it.)
"""
from __future__ import annotations

import json
import os
import subprocess
import time

import pytest

from plc.comm.trust import main as opcua_main

TAGS = {  # tag: (nodes7 address, OPC UA node id, OPC UA type)
    "Step_Count": ("DB2,INT8", 'ns=3;s="Steps"."Step_Count"', "Int16"),
    "Count_Limit": ("MD20", 'ns=3;s="Count_Limit"', "Int32"),
    "Echo_kmh": ("DB2,REAL4", 'ns=3;s="Steps"."Echo_kmh"', "Float"),
    "Running": ("M10.1", 'ns=3;s="Running"', "Boolean"),
    "Counter": ("MW30", 'ns=3;s="Counter"', "Int16"),
}
STEADY = ("Step_Count", "Count_Limit", "Echo_kmh", "Running")
"""Tags nothing changes during the run: both doors must give the PLC's value exactly."""


def _flow(s7_port: int, url: str, out: str) -> list[dict]:
    tab = {"id": "flow", "type": "tab", "label": "camdrum"}
    s7 = [{"id": "ep", "type": "s7 endpoint", "transport": "iso-on-tcp", "address": "127.0.0.1", "port": str(s7_port),
           "rack": "0", "slot": "1", "connmode": "rack-slot", "cycletime": "200", "timeout": "3000", "name": "plc",
           "vartable": [{"addr": addr, "name": name} for name, (addr, _, _) in TAGS.items()]},
          {"id": "s7in", "type": "s7 in", "z": "flow", "endpoint": "ep", "mode": "all", "variable": "", "diff": False,
           "wires": [["fs7"]]},
          {"id": "fs7", "type": "function", "z": "flow", "outputs": 1, "wires": [["sink"]],
           "func": "msg.payload = {door: 's7', values: msg.payload}; return msg;"}]
    ua = [{"id": "uaep", "type": "OpcUa-Endpoint", "endpoint": url, "secpol": "None", "secmode": "None",
           "none": True, "login": False},
          {"id": "tick", "type": "inject", "z": "flow", "repeat": "0.3", "once": True, "onceDelay": "0.5",
           "topic": "", "payload": "", "payloadType": "date", "wires": [[f"item{k}" for k in range(len(TAGS))]]},
          *({"id": f"item{k}", "type": "OpcUa-Item", "z": "flow", "item": node, "datatype": dtype, "value": "",
             "name": name, "wires": [["uac"]]} for k, (name, (_, node, dtype)) in enumerate(TAGS.items())),
          {"id": "uac", "type": "OpcUa-Client", "z": "flow", "endpoint": "uaep", "action": "read", "time": 10,
           "timeUnit": "s", "certificate": "n", "name": "ua",
           "wires": [["fua"], []]},
          {"id": "fua", "type": "function", "z": "flow", "outputs": 1, "wires": [["sink"]],
           "func": "msg.payload = {door: 'opcua', tag: msg.browseName, value: msg.payload,"
                   " status: msg.statusCode && msg.statusCode.name}; return msg;"}]
    sink = {"id": "sink", "type": "file", "z": "flow", "filename": out, "filenameType": "str", "appendNewline": True,
            "createDir": True, "overwriteFile": "false", "encoding": "none", "wires": []}
    return [tab, *s7, *ua, sink]


def _refused_node_red(state: str, capsys) -> str | None:
    """The path of Node-RED's refused certificate, as `camdrum opcua rejected` lists it."""
    capsys.readouterr()
    opcua_main(["rejected", "--comm-state", state])
    lines = [line for line in capsys.readouterr().out.splitlines() if "O=Sterfive" in line]   # node-opcua's own
    return lines[0].split("  ")[0] if lines else None


@pytest.mark.slow
@pytest.mark.subprocess
@pytest.mark.timeout(480)                           # Node-RED loads node-opcua: seconds idle, minutes under load
def test_node_red_reads_the_same_tags_over_s7_and_opcua(node_red_dir, doors, plc, tmp_path, capsys):
    state = str(doors.state)
    user = tmp_path / "node-red"
    user.mkdir()
    (user / "node_modules").symlink_to(node_red_dir / "node_modules")
    out = tmp_path / "readings.jsonl"
    (user / "flows.json").write_text(json.dumps(_flow(doors.endpoints["s7"][1], doors.endpoints["opcua"],
                                                      str(out))))
    (user / "settings.js").write_text(
        "module.exports = {uiPort: 0, httpAdminRoot: false, httpNodeRoot: false, flowFile: 'flows.json',"
        " credentialSecret: false, logging: {console: {level: 'info'}}};\n")
    env = {**os.environ, "XDG_CONFIG_HOME": str(tmp_path / "config")}   # node-red-contrib-opcua's own PKI

    def node_red() -> subprocess.Popen:
        return subprocess.Popen(["node", str(node_red_dir / "node_modules" / "node-red" / "red.js"),
                                 "--userDir", str(user), "--settings", str(user / "settings.js")],
                                cwd=user, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)

    def stop(red: subprocess.Popen) -> str:
        red.terminate()
        try:
            text = red.communicate(timeout=5)[0]
        except subprocess.TimeoutExpired:         # an OPC UA client node stuck in its retry loop
            red.kill()
            text = red.communicate(timeout=10)[0]
        return "\n".join(line for line in text.splitlines()
                         if "can't work without OPC UA client" not in line)   # one per tick while refused

    # 1. first start: S7 reads flow at once; the OPC UA client is refused and its certificate kept
    red, refused = node_red(), None
    try:
        deadline = time.monotonic() + 240
        while refused is None and time.monotonic() < deadline and red.poll() is None:
            time.sleep(0.5)
            refused = _refused_node_red(state, capsys)
    finally:
        log = stop(red)
    assert refused is not None, f"Node-RED's OPC UA client was never refused:\n{log[-3000:]}"
    assert opcua_main(["trust", refused, "--comm-state", state]) == 0      # the lab user's one command
    # 2. the flow restarted (node-red-contrib-opcua does not retry after BadCertificateUntrusted): both doors read
    out.write_text("")
    red, readings = node_red(), []
    try:
        deadline = time.monotonic() + 180
        while time.monotonic() < deadline and red.poll() is None:
            readings = [json.loads(line) for line in out.read_text().splitlines()]
            s7 = [r for r in readings if r["door"] == "s7"]
            ua = {r["tag"] for r in readings if r["door"] == "opcua"}
            if len(s7) >= 3 and len(ua) == len(TAGS):
                break
            time.sleep(0.2)
    finally:
        log = stop(red)
    s7 = [r["values"] for r in readings if r["door"] == "s7"]
    ua = [r for r in readings if r["door"] == "opcua"]
    assert s7 and ua, f"Node-RED read nothing over {'S7' if not s7 else 'OPC UA'}:\n{log[-3000:]}"
    assert all(r["status"] == "Good" for r in ua), ua[:5]
    last_ua = {r["tag"]: r["value"] for r in ua}
    for tag in STEADY:
        value = plc.cpu.read(tag)
        assert s7[-1][tag] == pytest.approx(value) and last_ua[tag] == pytest.approx(value), (tag, s7[-1], last_ua)
    counters = [v["Counter"] for v in s7] + [r["value"] for r in ua if r["tag"] == "Counter"]
    assert max(counters) <= plc.cpu.read("Counter") and len(set(counters)) > 1     # it moved, never ahead
