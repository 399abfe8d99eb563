"""LZF compression (the liblzf format that PCL's ``binary_compressed`` PCD data uses).

No maintained PyPI package provides LZF as a wheel for current Pythons (``python-lzf`` is
a source-only C extension), so the small codec is written here: the decoder is exact and
bounds-checked; the encoder is a greedy hash-chain-free matcher that produces valid,
reasonably compact streams.
"""

from __future__ import annotations

__all__ = ["compress", "decompress"]

_MAX_OFF = 1 << 13  # back references reach 8192 bytes
_MAX_REF = (1 << 8) + (1 << 3)  # longest match: 264 bytes
_MAX_LIT = 1 << 5  # longest literal run: 32 bytes


def decompress(data: bytes, size: int) -> bytes:
    """Decode an LZF stream into exactly ``size`` bytes.

    Parameters
    ----------
    data : bytes
        Compressed stream.
    size : int
        Size of the decoded data.

    Returns
    -------
    bytes

    Raises
    ------
    ValueError
        If the stream is corrupt (the message gives the input byte offset) or does not
        decode to ``size`` bytes.

    Examples
    --------
    >>> decompress(compress(b"abcabcabcabc"), 12)
    b'abcabcabcabc'
    """
    out = bytearray(size)
    ip = op = 0
    n = len(data)
    while ip < n:
        start = ip
        ctrl = data[ip]
        ip += 1
        if ctrl < 32:
            run = ctrl + 1
            if ip + run > n:
                msg = f"literal run at byte {start} goes past the end of the data"
                raise ValueError(msg)
            if op + run > size:
                msg = f"data at byte {start} decodes to more than {size} bytes"
                raise ValueError(msg)
            out[op:op + run] = data[ip:ip + run]
            ip += run
            op += run
            continue
        length = ctrl >> 5
        if length == 7:
            if ip >= n:
                msg = f"back reference at byte {start} is cut off"
                raise ValueError(msg)
            length += data[ip]
            ip += 1
        if ip >= n:
            msg = f"back reference at byte {start} is cut off"
            raise ValueError(msg)
        ref = op - ((ctrl & 0x1F) << 8) - 1 - data[ip]
        ip += 1
        length += 2
        if ref < 0:
            msg = f"back reference at byte {start} points before the start of the output"
            raise ValueError(msg)
        if op + length > size:
            msg = f"data at byte {start} decodes to more than {size} bytes"
            raise ValueError(msg)
        if ref + length <= op:
            out[op:op + length] = out[ref:ref + length]
        else:  # overlapping copy: the period op - ref repeats
            period = bytes(out[ref:op])
            reps = -(-length // len(period))
            out[op:op + length] = (period * reps)[:length]
        op += length
    if op != size:
        msg = f"data decodes to {op} bytes, expected {size}"
        raise ValueError(msg)
    return bytes(out)


def _literals(out: bytearray, data: bytes, start: int, stop: int) -> None:
    while start < stop:
        run = min(_MAX_LIT, stop - start)
        out.append(run - 1)
        out += data[start:start + run]
        start += run


def compress(data: bytes) -> bytes:
    """Encode ``data`` as an LZF stream that :func:`decompress` (and liblzf) decode.

    Parameters
    ----------
    data : bytes

    Returns
    -------
    bytes

    Examples
    --------
    >>> len(compress(bytes(1000))) < 100
    True
    """
    data = bytes(data)
    n = len(data)
    out = bytearray()
    table: dict[bytes, int] = {}
    i = lit = 0
    while i < n - 2:
        key = data[i:i + 3]
        ref = table.get(key)
        table[key] = i
        if ref is not None and i - ref - 1 < _MAX_OFF:
            limit = min(_MAX_REF, n - i)
            length = 3
            while length < limit and data[ref + length] == data[i + length]:
                length += 1
            _literals(out, data, lit, i)
            off = i - ref - 1
            code = length - 2
            if code < 7:
                out.append((code << 5) | (off >> 8))
            else:
                out.append((7 << 5) | (off >> 8))
                out.append(code - 7)
            out.append(off & 0xFF)
            i += length
            lit = i
        else:
            i += 1
    _literals(out, data, lit, n)
    return bytes(out)
