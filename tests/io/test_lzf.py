"""The LZF codec (pointparts.io._lzf)."""

from __future__ import annotations

import numpy as np
import pytest

from pointparts.io._lzf import compress, decompress, py_compress, py_decompress


@pytest.mark.parametrize(
    "data",
    [b"", b"a", b"ab", b"abc", bytes(5000), b"abcabcabcabcabcabc" * 50,
     np.random.default_rng(0).random(2000).astype(np.float32).tobytes(),
     np.random.default_rng(1).integers(0, 3, 9000).astype(np.uint8).tobytes()],
)
def test_round_trip(data):
    assert decompress(compress(data), len(data)) == data


def test_compresses_repetitive_data():
    assert len(compress(bytes(10000))) < 200


def test_known_stream():
    # liblzf encodes b"aaaaaaaaaa" as a 1-byte literal 'a' then a back reference of length 9 at
    # distance 1: ctrl (9 - 2) = 7 -> 0xE0 | 0, extra length byte 0, offset byte 0.
    assert decompress(b"\x00a\xe0\x00\x00", 10) == b"a" * 10
    # A short back reference: literal "ab", then length 4 at distance 2: (4 - 2) << 5 | 0, offset 1.
    assert decompress(b"\x01ab\x40\x01", 6) == b"ababab"


@pytest.mark.parametrize(
    ("stream", "size", "message"),
    [
        (b"\x05ab", 6, r"literal run at byte 0 goes past the end"),
        (b"\x00a\x40\x05", 4, r"back reference at byte 2 points before the start"),
        (b"\x00a\x40", 4, r"back reference at byte 2 is cut off"),
        (b"\x01ab", 1, r"decodes to more than 1 bytes"),
        (b"\x01ab", 5, r"data decodes to 2 bytes, expected 5"),
    ],
)
def test_corrupt_streams(stream, size, message):
    with pytest.raises(ValueError, match=message):
        decompress(stream, size)


_SAMPLES = [bytes(5000), b"abcabcabcabcabcabc" * 50,
            np.random.default_rng(0).random(2000).astype(np.float32).tobytes(),
            np.random.default_rng(1).integers(0, 3, 9000).astype(np.uint8).tobytes()]


@pytest.mark.parametrize("data", _SAMPLES)
def test_pure_python_codec_round_trip(data):
    assert py_decompress(py_compress(data), len(data)) == data


@pytest.mark.parametrize("data", _SAMPLES)
def test_binding_and_fallback_decode_each_other_to_the_same_bytes(data):
    lzf = pytest.importorskip("lzf", reason="python-neo-lzf (the pcd extra) is not installed")
    theirs = lzf.compress(data, len(data) * 2 + 16)
    assert py_decompress(theirs, len(data)) == data  # liblzf's stream, our decoder
    assert lzf.decompress(py_compress(data), len(data)) == data  # our stream, liblzf's decoder
    assert compress(data) == theirs  # the binding is used when installed
    assert decompress(theirs, len(data)) == data


def test_binding_failure_is_explained_by_offset():
    pytest.importorskip("lzf", reason="python-neo-lzf (the pcd extra) is not installed")
    with pytest.raises(ValueError, match=r"literal run at byte 0 goes past the end"):
        decompress(b"\x05ab", 6)
