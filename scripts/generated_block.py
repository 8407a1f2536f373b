"""The generated block of a doc, rewritten the same way by every script that
writes one: between its BEGIN and END markers (both kept), through a
temporary file renamed into place, so that a run that fails leaves the doc
as it was (CONTRIBUTING.md, "Regenerate the generated docs")."""
import os
from pathlib import Path


def replace_block(doc, begin, end, block, append=None):
    """Writes `doc` with its text from `begin` to the next `end` (markers
    included) replaced by `block`, which carries the markers itself. Where
    the doc has no such block: with `append` (a heading, or "") the block is
    added at its end after it; without, the script stops naming the doc and
    the markers it needs."""
    doc = Path(doc)
    text = doc.read_text() if doc.exists() else ""
    if begin in text and end in text.split(begin, 1)[1]:
        head, rest = text.split(begin, 1)
        text = head + block + rest.split(end, 1)[1]
    elif append is not None:
        text = text.rstrip("\n") + ("\n\n" if text else "") + append + block + "\n"
    else:
        raise SystemExit(f"{doc} has no generated block: add the markers\n{begin}\n{end}\nwhere it goes")
    tmp = doc.with_name(f".{doc.name}.tmp")
    tmp.write_text(text)
    os.replace(tmp, doc)
