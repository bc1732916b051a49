#!/usr/bin/env python3
"""Rewrites the generated key tables of docs/scenario.md from `talus keys TABLE`.

Each block between `<!-- keys: TABLE -->` and `<!-- end keys -->` is replaced by what the
talus binary prints for that table (the keys declared in src/talus/scenario/keys.cpp), so the
reference cannot drift from the parser; tests/unit/test_scenario_keys.cpp fails when it has.
Usage: scripts/update_key_reference.py [TALUS_BINARY]   (default build/apps/talus/talus)
"""
import os
import pathlib
import re
import subprocess
import sys

root = pathlib.Path(__file__).resolve().parent.parent
exe = pathlib.Path(sys.argv[1]) if len(sys.argv) > 1 else root / "build" / "apps" / "talus" / "talus"
doc = root / "docs" / "scenario.md"
block = re.compile(r"(<!-- keys: (\S+) -->\n)(.*?)(<!-- end keys -->)", re.S)


def table(m):
    out = subprocess.run([str(exe), "keys", m.group(2)], check=True, capture_output=True, text=True).stdout
    return m.group(1) + out + m.group(4)


text = doc.read_text()
new = block.sub(table, text)
if new != text:
    tmp = doc.with_suffix(".md.tmp")
    tmp.write_text(new)
    os.replace(tmp, doc)
    print(f"{doc}: key tables updated")
else:
    print(f"{doc}: key tables already current")
