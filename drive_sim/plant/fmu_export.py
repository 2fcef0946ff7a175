"""`camdrum fmu export RUN.yaml -o suspension.fmu`: the project's plant as an FMI 2.0 co-simulation FMU.

PythonFMU packs `drive_sim.plant.fmu_slave` with the run file as its resource. PythonFMU 0.7
writes no units, so the model description is completed afterwards with the SI units of the
variables (`UNITS`) and their unit definitions, which is what lets an importer (and our own
`--plant fmu:` loader) check them. The FMU declares that it can get, set and serialise its
state (its state variables are all it has), so a harness can snapshot a bench that runs it.

The FMU runs the project's Python code: the tool that imports it needs a Python with this
project installed, as every PythonFMU FMU does (docs/cosim.md).
"""
from __future__ import annotations

import shutil
import tempfile
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

from drive_sim.plant.config import load_run

SI = {"m": {"m": "1"}, "N": {"kg": "1", "m": "1", "s": "-2"}, "W": {"kg": "1", "m": "2", "s": "-3"},
      "rad": {"rad": "1"}, "rad/s": {"rad": "1", "s": "-1"}}
"""FMI 2.0 BaseUnit exponents of each unit the FMU uses."""
UNITS = {"drum_speed": "rad/s", "drum_angle": "rad", "travel": "m", "tire_force": "N", "tire_fx": "N",
         "damper_power": "W"}


def export(run_file: str | Path, out: str | Path) -> Path:
    """Write the FMU of `run_file`'s suspension to `out`; the run file is checked first."""
    from pythonfmu import FmuBuilder

    from drive_sim.plant import fmu_slave
    from drive_sim.plant.fmu_slave import RUN_RESOURCE

    load_run(run_file)                      # a bad run file is refused here, naming its line
    out = Path(out)
    with tempfile.TemporaryDirectory() as tmp:
        staged = Path(tmp) / RUN_RESOURCE
        shutil.copyfile(run_file, staged)
        built = FmuBuilder.build_FMU(fmu_slave.__file__, dest=tmp, project_files={staged},
                                     canGetAndSetFMUstate=True, canSerializeFMUstate=True)
        _add_units(built, out)
    return out


def _add_units(fmu: Path, out: Path) -> None:
    """Copy `fmu` to `out` with the units of `UNITS` in its modelDescription.xml."""
    with zipfile.ZipFile(fmu) as src:
        root = ET.fromstring(src.read("modelDescription.xml"))
        defs = ET.Element("UnitDefinitions")
        for name, exponents in SI.items():
            ET.SubElement(ET.SubElement(defs, "Unit", name=name), "BaseUnit", exponents)
        # FMI 2.0's order: CoSimulation, then UnitDefinitions.
        root.insert(list(root).index(root.find("CoSimulation")) + 1, defs)
        for var in root.iter("ScalarVariable"):
            unit = UNITS.get(var.get("name"))
            if unit is not None:
                var.find("Real").set("unit", unit)
        text = ET.tostring(root, encoding="utf-8", xml_declaration=True)
        with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as dst:
            for item in src.infolist():
                data = text if item.filename == "modelDescription.xml" else src.read(item)
                dst.writestr(item, data)
