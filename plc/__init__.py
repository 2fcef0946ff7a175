"""The soft-PLC runtime: S7-1200 memory, tags, scan cycle, instructions, trace and replay.

Import what you need from its modules (`plc.cpu`, `plc.tags`, `plc.instructions`, ...);
this package file imports nothing so that `camdrum` subcommands stay quick to start.
"""
