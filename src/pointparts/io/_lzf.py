"""LZF compression (the liblzf format that PCL's ``binary_compressed`` PCD data uses).

:func:`compress` and :func:`decompress` use liblzf itself through the ``python-neo-lzf``
binding (module ``lzf``, the ``pcd`` extra) when it is installed: about a hundred times
faster. Without it, the small pure-Python codec below does the same work: its decoder is
exact and bounds-checked (and explains a corrupt stream by its byte offset, which the
binding does not, so it also reports the binding's failures); its encoder is a greedy
matcher whose streams liblzf decodes to the same bytes.
"""

from __future__ import annotations

try:
    import lzf as _binding
except ImportError:  # the optional binding is absent: the pure-Python codec does the work
    _binding = None

__all__ = ["compress", "decompress", "py_compress", "py_decompress"]

_MAX_OFF = 1 << 13  # back references reach 8192 bytes
_MAX_REF = (1 << 8) + (1 << 3)  # longest match: 264 bytes
_MAX_LIT = 1 << 5  # longest literal run: 32 bytes


def decompress(data: bytes, size: int) -> bytes:
    """Decode an LZF stream into exactly ``size`` bytes (liblzf when installed).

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
    if _binding is not None and size > 0 and data:
        try:
            out = _binding.decompress(bytes(data), size)
        except ValueError:
            out = None
        if out is not None and len(out) == size:
            return out
    return py_decompress(data, size)  # also the explanation of a stream the binding refused


def compress(data: bytes) -> bytes:
    """Encode ``data`` as an LZF stream (liblzf when installed).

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
    if _binding is not None and data:
        # liblzf's worst case: one control byte per 32 literals.
        out = _binding.compress(data, len(data) + len(data) // 32 + 16)
        if out is not None:
            return out
    return py_compress(data)


def py_decompress(data: bytes, size: int) -> bytes:
    """Decode an LZF stream into exactly ``size`` bytes, in pure Python.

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
    >>> py_decompress(py_compress(b"abcabcabcabc"), 12)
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


def py_compress(data: bytes) -> bytes:
    """Encode ``data`` as an LZF stream that :func:`py_decompress` and liblzf decode, in pure Python.

    Parameters
    ----------
    data : bytes

    Returns
    -------
    bytes

    Examples
    --------
    >>> len(py_compress(bytes(1000))) < 100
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
