"""The regression corpus of the file fuzzer (bench/fuzz_files.py --write-corpus
tests/python/corpus/files): malformed state files and meshes, each with the outcome it
must have. A file either loads into a valid complex with the recorded counts, or its
reader raises the recorded exception (OSError: what load, read_mesh and read_mesh_text
document) with a message naming the file and the recorded dataset, attribute or line."""

import json
import re
from pathlib import Path

import numpy as np
import pytest
import topocoll as tc

CORPUS = Path(__file__).parent / "corpus" / "files"
MANIFEST = json.loads((CORPUS / "manifest.json").read_text())
READERS = {"load": tc.load, "read_mesh": tc.read_mesh, "read_mesh_text": tc.io.read_mesh_text}


def cases():
    for entry in MANIFEST:
        for reader, expect in sorted(entry["expect"].items()):
            yield pytest.param(entry["file"], reader, expect, id=f"{entry['file']}-{reader}")


def named_place(reader, message, path):
    """The place an error names, as the fuzzer judges it (a dataset, attribute, line or the file)."""
    p = re.escape(str(path))
    if reader == "load":
        m = re.search(rf"'{p}': (/[^:]*):", message)
        if m:
            return m.group(1)
        return "file" if re.search(rf"cannot open '{p}'", message) else None
    m = re.search(rf"{p}:(\d+):", message)
    if m:
        return f"line {m.group(1)}"
    return "file" if str(path) in message else None


def test_the_corpus_covers_both_outcomes_and_every_reader():
    outcomes = {(r, e["outcome"]) for entry in MANIFEST for r, e in entry["expect"].items()}
    assert {
        ("load", "loaded"),
        ("load", "refused"),
        ("read_mesh_text", "refused"),
        ("read_mesh", "refused"),
    } <= outcomes
    assert len(MANIFEST) >= 200
    assert len({entry["mutation"] for entry in MANIFEST}) >= 30


@pytest.mark.parametrize("name, reader, expect", list(cases()))
def test_malformed_file(name, reader, expect):
    path = CORPUS / name
    if expect["outcome"] == "loaded":
        c = READERS[reader](path)
        assert c.is_valid(), c.validation_report()
        assert list(c.counts) == expect["counts"]
        for d in range(c.dimension + 1):
            for field in c.fields(d):
                np.asarray(c.field(d, field))
        return
    with pytest.raises(OSError) as raised:
        READERS[reader](path)
    assert type(raised.value).__name__ == expect["error"]
    assert named_place(reader, str(raised.value), path) == expect["names"], str(raised.value)
