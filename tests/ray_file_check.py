#!/usr/bin/env python3
"""An independent reader of ray files: ANSI/IES TM-25-13 and the Zemax
OpticStudio / Radiant ProSource binary source file.

Written from the published layouts alone (the TM-25-13 field table as the
open implementations TM25RaySetTools and tm25ray lay it out, and the
OpticStudio help's "Binary Source File format" header), not from nfp's C++
reader, so that a file nfp writes is read by a second program in another
language. photometry_test's IndependentReader tests run it on files that
`ExportRayFile` writes.

  ray_file_check.py summary FILE        check FILE, print a JSON summary
  ray_file_check.py same-rays TM25 DAT  check both, then that DAT holds the
                                        first 7 columns of every TM25 ray
  ray_file_check.py write-zemax-seeds DIR   fuzz seeds for the Zemax reader

What `summary` checks, each failure a message naming the file, the byte
offset and the field, and exit status 1:
- TM-25: the file type TM25 and version 2013; the total fluxes 0 or more or
  NaN; the eight flags 0 or 1 with position and direction set; the nine
  4000-byte UTF-32LE texts (valid code points); the spectral tables, the
  additional column names and the text sized from the header's counts;
  that the rays exactly fill the rest of the file; per ray finite values,
  a unit direction (1e-3), non-negative fluxes and tristimulus values; the
  luminous flux column summing to the header's total (1e-5).
- Zemax: the 208-byte header, identifier 1010 or 8675309, dimension units
  0 to 4, ray format type 0 or 2, flux type 0 or 1 (spectral rays in
  watts), that the rays exactly fill the rest of the file; per ray finite
  values, a unit direction, a non-negative flux (positive wavelength); the
  fluxes summing to the header's ray-set flux (1e-5).
It prints the format, the counts, the header's flux and, per column, the
sum and the sum of squares of every ray's value (doubles), which the C++
test compares with its own reader's: the two readers agree on where every
field lies.
"""
import json
import math
import struct
import sys
from pathlib import Path

TM25_TEXT_UNITS = 1000   # UTF-32 code units per description text
TM25_FIXED = 256 + 32 + 9 * 4 * TM25_TEXT_UNITS
ZEMAX_HEADER = 208
UNIT_TOLERANCE = 1e-3
SUM_TOLERANCE = 1e-5     # float32 rays summed in double against a float32 total
CHUNK = 1 << 14


class Bad(Exception):
    pass


def fail(path, offset, field, rule):
    raise Bad(f"{path}: offset {offset}: {field}: {rule}")


def utf32(path, raw, offset, field):
    text = []
    for i in range(0, len(raw), 4):
        (c,) = struct.unpack_from("<I", raw, i)
        if c == 0:
            break
        if c > 0x10FFFF or 0xD800 <= c <= 0xDFFF:
            fail(path, offset + i, field, f"code point {c} is not Unicode")
        text.append(chr(c))
    return "".join(text)


def flux_or_nan(v):
    return math.isnan(v) or (math.isfinite(v) and v >= 0)


def tm25_header(path, data):
    if len(data) < TM25_FIXED:
        fail(path, len(data), "header", f"truncated: {len(data)} bytes, the fixed blocks take {TM25_FIXED}")
    if data[0:4] != b"TM25":
        fail(path, 0, "file type", "must be TM25")
    version, method, lm, watts, rays = struct.unpack_from("<iiffQ", data, 4)
    if version != 2013:
        fail(path, 4, "version", f"{version}, must be 2013")
    if not flux_or_nan(lm):
        fail(path, 12, "total luminous flux", f"{lm}")
    if not flux_or_nan(watts):
        fail(path, 16, "total radiant flux", f"{watts}")
    created = data[28:56].split(b"\0")[0].decode("ascii", errors="strict")
    spectral_id, = struct.unpack_from("<i", data, 60)
    if not 0 <= spectral_id <= 4:
        fail(path, 60, "spectral data identifier", f"{spectral_id}")
    tables, items, text_bytes = struct.unpack_from("<iii", data, 76)
    flags = struct.unpack_from("<8i", data, 256)
    for i, f in enumerate(flags):
        if f not in (0, 1):
            fail(path, 256 + 4 * i, f"flag {i + 1}", f"{f}, must be 0 or 1")
    if flags[0] != 1 or flags[1] != 1:
        fail(path, 256, "position and direction flags", "must be 1")
    texts = [utf32(path, data[288 + 4000 * i:288 + 4000 * (i + 1)], 288 + 4000 * i, f"text {i + 1}")
             for i in range(9)]
    at = TM25_FIXED
    if tables < 0 or items < 0 or text_bytes < 0 or text_bytes % 4:
        fail(path, 76, "counts", f"tables {tables}, items {items}, text bytes {text_bytes}")
    start = at
    for t in range(tables):
        if at + 4 > len(data):
            fail(path, at, f"spectral table {t + 1}", "truncated")
        (pairs,) = struct.unpack_from("<i", data, at)
        if pairs <= 0 or at + 4 + 8 * pairs > len(data):
            fail(path, at, f"spectral table {t + 1} point count", f"{pairs}")
        at += 4 + 8 * pairs
    if (at - start) % 32:
        at += 32 - (at - start) % 32
    at += 512 * items + text_bytes
    radiant, wavelength, luminous, stokes, tristimulus, index = flags[2:]
    columns = 6 + radiant + wavelength + luminous + 6 * stokes + 2 * tristimulus + index + items
    lum_col = 6 + radiant + wavelength if luminous else None
    tri_col = 6 + radiant + wavelength + luminous + 6 * stokes if tristimulus else None
    if rays == 0 or len(data) - at != rays * 4 * columns:
        fail(path, 20, "number of rays", f"{rays} rays of {4 * columns} bytes after {at} header bytes, "
             f"the file holds {len(data) - at} bytes")
    return {"format": "TM-25", "rays": rays, "ray_offset": at, "columns": columns, "created": created,
            "creation_method": method, "luminous_flux_lm": lm, "texts": texts, "flags": list(flags),
            "flux_column": lum_col, "nonnegative": [c for c in (6 if radiant else None, lum_col) if c is not None],
            "tristimulus_column": tri_col, "wavelength_column": None}


def zemax_header(path, data):
    if len(data) < ZEMAX_HEADER:
        fail(path, len(data), "header", "truncated: the header takes 208 bytes")
    identifier, rays = struct.unpack_from("<iI", data, 0)
    if identifier not in (1010, 8675309):
        fail(path, 0, "identifier", f"{identifier}")
    description = data[8:108].split(b"\0")[0].decode("latin-1").rstrip(" ")
    source_flux, set_flux = struct.unpack_from("<ff", data, 108)
    for off, name, v in ((108, "source flux", source_flux), (112, "ray set flux", set_flux)):
        if not (math.isfinite(v) and v >= 0):
            fail(path, off, name, f"{v}")
    (units,) = struct.unpack_from("<I", data, 136)
    if units > 4:
        fail(path, 136, "dimension units", f"{units}")
    ray_format, flux_type = struct.unpack_from("<ii", data, 192)
    if ray_format not in (0, 2):
        fail(path, 192, "ray format type", f"{ray_format}")
    if flux_type not in (0, 1) or (ray_format == 2 and flux_type == 1):
        fail(path, 196, "flux type", f"{flux_type} with ray format type {ray_format}")
    columns = 8 if ray_format == 2 else 7
    if rays == 0 or len(data) - ZEMAX_HEADER != rays * 4 * columns:
        fail(path, 4, "number of rays", f"{rays} rays of {4 * columns} bytes, the file holds "
             f"{len(data) - ZEMAX_HEADER} bytes after the header")
    return {"format": "Zemax", "rays": rays, "ray_offset": ZEMAX_HEADER, "columns": columns,
            "description": description, "ray_set_flux": set_flux, "source_flux": source_flux,
            "units": units, "flux_type": "lm" if flux_type == 1 else "W", "flux_column": 6,
            "nonnegative": [6], "tristimulus_column": None, "wavelength_column": 7 if ray_format == 2 else None}


def read(path):
    data = Path(path).read_bytes()
    header = tm25_header(path, data) if data[:4] == b"TM25" else zemax_header(path, data)
    return header, data


def rays_of(header, data):
    """Yields every ray as a tuple of floats."""
    n, at = header["columns"], header["ray_offset"]
    fmt = struct.Struct(f"<{n}f")
    for first in range(0, header["rays"], CHUNK):
        count = min(CHUNK, header["rays"] - first)
        yield from fmt.iter_unpack(data[at + first * fmt.size:at + (first + count) * fmt.size])


def summary(path):
    header, data = read(path)
    n = header["columns"]
    sums, squares = [0.0] * n, [0.0] * n
    record = 4 * n
    for r, ray in enumerate(rays_of(header, data)):
        offset = header["ray_offset"] + r * record
        for i, v in enumerate(ray):
            if not math.isfinite(v):
                fail(path, offset + 4 * i, f"ray {r} column {i}", "not finite")
            sums[i] += v
            squares[i] += v * v
        if abs(math.sqrt(ray[3] ** 2 + ray[4] ** 2 + ray[5] ** 2) - 1) > UNIT_TOLERANCE:
            fail(path, offset + 12, f"ray {r} direction", "not a unit vector")
        for c in header["nonnegative"]:
            if ray[c] < 0:
                fail(path, offset + 4 * c, f"ray {r} column {c}", "negative flux")
        t = header["tristimulus_column"]
        if t is not None and (ray[t] < 0 or ray[t + 1] < 0):
            fail(path, offset + 4 * t, f"ray {r} tristimulus", "negative")
        w = header["wavelength_column"]
        if w is not None and not ray[w] > 0:
            fail(path, offset + 4 * w, f"ray {r} wavelength", "must be positive")
    total = header["luminous_flux_lm"] if header["format"] == "TM-25" else header["ray_set_flux"]
    c = header["flux_column"]
    if c is not None and not math.isnan(total) and abs(sums[c] - total) > SUM_TOLERANCE * max(total, 1e-30):
        fail(path, 12 if header["format"] == "TM-25" else 112, "total flux",
             f"header {total}, the rays sum to {sums[c]}")
    out = {k: v for k, v in header.items() if k not in ("nonnegative",)}
    out.update({"column_sums": sums, "column_squares": squares, "flux_sum": sums[c] if c is not None else None})
    return out


def same_rays(tm25_path, zemax_path):
    th, td = read(tm25_path)
    zh, zd = read(zemax_path)
    if th["format"] != "TM-25" or zh["format"] != "Zemax":
        raise Bad(f"same-rays: expected a TM-25 file and a Zemax file, got {th['format']} and {zh['format']}")
    if th["rays"] != zh["rays"]:
        raise Bad(f"same-rays: {th['rays']} rays against {zh['rays']}")
    for r, (a, b) in enumerate(zip(rays_of(th, td), rays_of(zh, zd))):
        if a[:7] != b[:7]:
            raise Bad(f"same-rays: ray {r} differs: {a[:7]} against {b[:7]}")
    return {"rays": th["rays"], "same": True}


def zemax_file(rays, description=b"seed", units=4, ray_format=0, flux_type=1, identifier=1010):
    flux = sum(r[6] for r in rays)
    head = struct.pack("<iI", identifier, len(rays)) + description.ljust(100, b"\0")
    head += struct.pack("<7f", flux, flux, 0.0, 0.0, 90.0, 0.0, 360.0)
    head += struct.pack("<I", units) + struct.pack("<13f", *([0.0] * 6 + [1.0] * 3 + [0.0] * 4))
    head += struct.pack("<iiii", ray_format, flux_type, 0, 0)
    assert len(head) == ZEMAX_HEADER
    n = 8 if ray_format == 2 else 7
    return head + b"".join(struct.pack(f"<{n}f", *r[:n]) for r in rays)


def write_zemax_seeds(directory):
    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    down = [(0.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.5), (10.0, -5.0, 0.0, 0.6, 0.0, -0.8, 0.25),
            (-3.0, 2.0, 1.0, 0.0, 0.8, -0.6, 0.25)]
    (d / "lumens_mm_3_rays.dat").write_bytes(zemax_file(down))
    (d / "old_identifier_metres.dat").write_bytes(
        zemax_file([(0.001, 0.0, 0.0, 0.0, 0.0, 1.0, 2.0)], description=b"Converted from SPEOS".ljust(100, b" "),
                   units=0, identifier=8675309))
    (d / "spectral_watts_2_rays.dat").write_bytes(
        zemax_file([(0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.1, 0.45), (1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.1, 0.63)],
                   ray_format=2, flux_type=0))


def main(argv):
    try:
        if len(argv) == 3 and argv[1] == "summary":
            print(json.dumps(summary(argv[2])))
        elif len(argv) == 4 and argv[1] == "same-rays":
            print(json.dumps(same_rays(argv[2], argv[3])))
        elif len(argv) == 3 and argv[1] == "write-zemax-seeds":
            write_zemax_seeds(argv[2])
        else:
            sys.exit(__doc__)
    except Bad as e:
        print(f"ray_file_check.py: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
