"""Reading talus' VTK frames (PolyData, binary DataArrays in base64) without VTK, for the
examples' scripts: `from talus_frames import read_vtp_arrays, frames` (with examples/ on
sys.path)."""
import base64
import pathlib
import re
import struct
import xml.etree.ElementTree as ET

import numpy as np

DTYPES = {"Float64": "<f8", "Float32": "<f4", "Int64": "<i8", "Int32": "<i4", "UInt8": "u1"}


def read_vtp_arrays(path):
    """A frame's DataArrays by name (`position` is the points), as numpy arrays of shape (n,)
    or (n, components). Each array's data starts with its byte count, a UInt64 since talus'
    frames of 2026-12-18 (the file's header_type), a UInt32 before."""
    text = pathlib.Path(path).read_text()
    head = 8 if 'header_type="UInt64"' in text[:300] else 4
    out = {}
    for m in re.finditer(r'<DataArray type="(\w+)" Name="([^"]+)" NumberOfComponents="(\d+)" format="binary">\s*(\S+)\s*</DataArray>', text):
        kind, name, comps, payload = m.group(1), m.group(2), int(m.group(3)), base64.b64decode(m.group(4))
        n = struct.unpack("<Q" if head == 8 else "<I", payload[:head])[0]
        dtype = DTYPES.get(kind)
        if dtype:
            a = np.frombuffer(payload[head:head + n], dtype=dtype)
            out[name] = a.reshape(-1, comps) if comps > 1 else a
    return out


def frames(out):
    """(time, arrays) of every frame of a run directory, in the order of its frames.pvd."""
    out = pathlib.Path(out)
    for ds in ET.parse(out / "frames.pvd").getroot().iter("DataSet"):
        yield float(ds.get("timestep")), read_vtp_arrays(out / ds.get("file"))
