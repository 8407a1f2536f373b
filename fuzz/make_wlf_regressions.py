#!/usr/bin/env python3
"""Writes fuzz/regressions/: malformed .wlf files, one defect each, made from
a seed of fuzz/corpus/ by editing the fields docs/wlf-format.md lays out.

The .wlf fuzzer has found no crash so far (every run since the reader landed);
these are the defects its validators exist for, kept as inputs the fuzzer
starts from and codec_test's WlfRegressions replays: each must be rejected
with an nfp::Error, both as written and with its checksums repaired (so the
defect, not the checksum, is what the reader must catch). A crash the fuzzer
finds joins them under its artifact name.

Usage: fuzz/make_wlf_regressions.py   (run from anywhere; overwrites the files)
"""
import pathlib
import struct

ROOT = pathlib.Path(__file__).resolve().parent
SEED = (ROOT / "corpus" / "rgb_4x4x4x4_opponent_bits.wlf").read_bytes()
PREAMBLE, HEADER = 16, 32          # docs/wlf-format.md: File, Section
HEAD_AT = PREAMBLE + HEADER        # HEAD's payload: the first section's bytes


def put(data, offset, fmt, value):
    out = bytearray(data)
    struct.pack_into("<" + fmt, out, offset, value)
    return bytes(out)


def section_offsets(data):
    count = struct.unpack_from("<I", data, 12)[0]
    pos, out = PREAMBLE, []
    for _ in range(count):
        out.append(pos)
        pos += HEADER + struct.unpack_from("<Q", data, pos + 8)[0]
    return out


sections = section_offsets(SEED)
assert SEED[sections[0]:sections[0] + 4] == b"HEAD" and SEED[sections[1]:sections[1] + 4] == b"TOPO"

CASES = {
    "version_2.wlf": put(SEED, 8, "I", 2),
    "section_count_65.wlf": put(SEED, 12, "I", 65),
    "truncated_in_section_header.wlf": SEED[:PREAMBLE + 20],
    "truncated_in_head.wlf": SEED[:HEAD_AT + 10],
    "stored_size_past_the_end.wlf": put(SEED, sections[0] + 8, "Q", 1 << 62),
    "raw_size_not_stored_size.wlf": put(SEED, sections[0] + 16, "Q", 1 << 40),
    "unknown_flag_bit.wlf": put(SEED, sections[0] + 4, "I", 4),
    "topo_tag_unknown_not_optional.wlf": SEED[:sections[1]] + b"TOPX" + SEED[sections[1] + 4:],
    "head_grid_log2_13.wlf": put(SEED, HEAD_AT, "B", 13),
    "head_channels_0.wlf": put(SEED, HEAD_AT + 4, "B", 0),
    "head_colour_mode_3.wlf": put(SEED, HEAD_AT + 5, "B", 3),
    "head_basis_not_finite.wlf": put(SEED, HEAD_AT + 6, "d", float("nan")),
    "trailing_byte.wlf": SEED + b"\0",
}

out_dir = ROOT / "regressions"
for name, data in CASES.items():
    (out_dir / name).write_bytes(data)
print(f"wrote {len(CASES)} files to {out_dir}")
