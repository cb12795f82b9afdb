"""Strict readers of the text and binary mesh formats: OBJ, PLY, OFF, STL.

Each reader returns the file's own vertex list and its faces (polygons
fan-triangulated) and raises :class:`~spherical.mesh.errors.MeshReadError`
naming the file, the place (line, element or byte offset) and what is wrong
whenever the file is not what its format says:

- element counts must match the data: a PLY or OFF header that declares more
  (or fewer) elements than the file holds is refused, and so are values left
  after the last declared element;
- face indices must be integers (``1.5`` is not a vertex) within the vertex
  list; OBJ indices start at 1, so ``0`` is an error, and negative ones count
  back from the last vertex read;
- whitespace is what the formats allow (OBJ: any run of blanks or tabs, a
  backslash continues a line; PLY and OFF: any whitespace between values);
- no header is trusted before the data is there: a count is compared with
  the bytes or values present before anything is allocated for it.

:func:`check_gltf` checks the container of GLB and glTF files (magic,
lengths, JSON, external buffers) before trimesh reads them.  These readers
are what :func:`spherical.mesh.io.read_mesh` uses.
"""

from __future__ import annotations

import json
import os
import re
from pathlib import Path
from urllib.parse import unquote

import numpy as np

from .errors import MeshReadError

__all__ = ["read_obj", "read_ply", "read_off", "read_stl", "check_gltf",
           "MAX_HEADER_BYTES"]

#: The longest PLY header read (a header that does not end within it is not a
#: PLY header).
MAX_HEADER_BYTES = 1 << 20

_INT = re.compile(rb"[+-]?\d+\Z")
_INT_TEXT = re.compile(r"[+-]?\d+\Z")


def _fail(path, what):
    return MeshReadError(f"cannot read {path}: {what}")


def _show(token, k=40):
    text = token.decode("latin-1") if isinstance(token, bytes) else str(token)
    return repr(text[:k])


def _fan(polygons):
    """Triangles of polygons given as lists of indices (fan from the first)."""
    tris = []
    for poly in polygons:
        for k in range(1, len(poly) - 1):
            tris.append((poly[0], poly[k], poly[k + 1]))
    return tris


def _face_array(path, faces, n, where, base=0):
    """``faces`` as an (m, 3) int64 array, every index checked against ``n``.

    ``where(i)`` says where face ``i`` comes from and ``base`` is how the
    file counts (1 for OBJ), for the message.
    """
    if not faces:
        return np.zeros((0, 3), dtype=np.int64)
    try:
        F = np.array(faces, dtype=np.int64).reshape(-1, 3)
        ok = F.min() >= 0 and F.max() < n
    except OverflowError:  # an index past int64 is past any vertex list
        ok = False
    if not ok:
        for i, f in enumerate(faces):
            bad = [j for j in f if j < 0 or j >= n]
            if bad:
                raise _fail(path, f"{where(i)} refers to vertex {bad[0] + base}, "
                            f"past the vertex list ({n} vertices, indices {base} "
                            f"to {n - 1 + base}); the file is truncated or corrupt")
    return F


def _point(path, lineno, values):
    """The first three of ``values`` (bytes tokens) as a vertex of line
    ``lineno``, or a MeshReadError saying why they are not one."""
    if len(values) < 3:
        raise _fail(path, f"line {lineno} has a vertex with {len(values)} "
                    "coordinates, expected 3")
    try:
        return float(values[0]), float(values[1]), float(values[2])
    except ValueError:
        raise _fail(path, f"line {lineno} is not a vertex: "
                    f"{_show(b' '.join(values[:3]))} holds a value that is not a "
                    "number") from None


def _line_faces(path, polys, lines, n, base=0):
    """The triangles of the polygons ``polys`` read from ``lines``, checked
    against ``n`` vertices (messages name the line and count from ``base``)."""
    if all(len(p) == 3 for p in polys):
        tris, tri_line = polys, lines
    else:
        tris = _fan(polys)
        tri_line = [ln for ln, p in zip(lines, polys) for _ in range(len(p) - 2)]
    return _face_array(path, tris, n, lambda i: f"the face at line {tri_line[i]}",
                       base=base)


# --- OBJ ---------------------------------------------------------------------------


def _obj_lines(data):
    """Logical lines of an OBJ file: continuations joined; yields
    ``(line number, line)`` with the number of the line's first physical
    line."""
    if b"\\" not in data:
        yield from enumerate(data.splitlines(), 1)
        return
    pending, start = [], None
    for lineno, line in enumerate(data.splitlines(), 1):
        if start is None:
            start = lineno
        body = line.split(b"#", 1)[0].rstrip()
        if body.endswith(b"\\"):
            pending.append(body[:-1])
            continue
        pending.append(line)
        yield start, b" ".join(pending)
        pending, start = [], None
    if pending:
        yield start, b" ".join(pending)


def _obj_corner(path, lineno, tok, n_before):
    """The 0-based vertex index of one face corner token (``i``, ``i/t``,
    ``i//n``, ``i/t/n``)."""
    head = tok.split(b"/", 1)[0]
    if not _INT.match(head):
        raise _fail(path, f"line {lineno} is not a face: corner {_show(tok)} does "
                    "not start with an integer vertex index")
    i = int(head)
    if i == 0:
        raise _fail(path, f"line {lineno}: face corner {_show(tok)} has vertex index "
                    "0; OBJ indices start at 1 (negative ones count back from the "
                    "last vertex)")
    if i > 0:
        return i - 1
    if n_before + i < 0:
        raise _fail(path, f"line {lineno}: face corner {_show(tok)} counts back {-i} "
                    f"vertices, but only {n_before} are defined before it")
    return n_before + i


_CORNER_TAIL = re.compile(rb"/[^ ]*")
_FACE_CHARS = re.compile(rb"[^0-9 \n]")


def _obj_fast(data):
    """``(V, F)`` of the common OBJ file read in bulk, or None when anything
    in it needs the line-by-line reader (continuations, comments in data
    lines, vertices with other than 3 or 4 values, polygons, relative or
    malformed indices, an index out of range): that reader then finds and
    words the problem, or reads what this one does not."""
    if b"\\" in data or b"\f" in data or b"\v" in data:
        return None
    text = data.replace(b"\t", b" ") if b"\t" in data else data
    lines = [ln.lstrip(b" ") for ln in text.splitlines()]
    vl = [ln for ln in lines if ln[:2] == b"v "]
    fl = [ln for ln in lines if ln[:2] == b"f "]
    if not vl or not fl:
        return None
    try:
        vt = np.array(b" ".join(vl).split())
        k = len(vt) // len(vl)
        if k not in (4, 5) or len(vt) != k * len(vl):
            return None
        vt = vt.reshape(-1, k)
        if not np.all(vt[:, 0] == b"v"):
            return None
        V = vt[:, 1:4].astype(np.float64)
        block = b"\n".join(ln[2:] for ln in fl)
        if b"/" in block:
            block = _CORNER_TAIL.sub(b"", block)
        if _FACE_CHARS.search(block):  # signs, '_', '#' ...: read line by line
            return None
        ft = np.array(block.split())
        if len(ft) != 3 * len(fl):
            return None
        F = ft.astype(np.int64).reshape(-1, 3) - 1
    except (ValueError, OverflowError):
        return None
    if F.min() < 0 or F.max() >= len(V):
        return None
    return V, F


def read_obj(path):
    """Read the positions and faces of a Wavefront OBJ file.

    Faces keep the file's position indices (texture and normal indices are
    ignored, so texture seams never split a vertex); polygons are
    fan-triangulated; lines, points, groups and materials are skipped.
    Values are separated by any run of blanks or tabs, ``#`` starts a
    comment and a backslash at the end of a line continues it.

    Parameters
    ----------
    path : str or os.PathLike

    Returns
    -------
    V : (n, 3) numpy float64 array
    F : (m, 3) numpy int64 array
        0-based.

    Raises
    ------
    MeshReadError
        A vertex with fewer than 3 numbers, a face with fewer than 3 corners
        or a corner that is not an integer, index 0 (OBJ counts from 1), or an
        index past the vertex list; the message gives the line.
    """
    path = Path(os.fspath(path))
    data = path.read_bytes()
    fast = _obj_fast(data)
    if fast is not None:
        return fast
    verts, polys, where = [], [], []
    for lineno, line in _obj_lines(data):
        if b"#" in line:
            line = line.split(b"#", 1)[0]
        tokens = line.split()
        if not tokens:
            continue
        key = tokens[0]
        if key == b"v":
            verts.append(_point(path, lineno, tokens[1:]))
        elif key == b"f":
            if len(tokens) < 4:
                raise _fail(path, f"line {lineno} has a face with {len(tokens) - 1} "
                            "vertices, expected at least 3")
            n_before = len(verts)
            polys.append([_obj_corner(path, lineno, t, n_before) for t in tokens[1:]])
            where.append(lineno)
    V = np.asarray(verts, dtype=np.float64).reshape(-1, 3)
    return V, _line_faces(path, polys, where, len(V), base=1)


# --- PLY ---------------------------------------------------------------------------

_PLY_TYPES = {
    "char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1",
    "short": "i2", "int16": "i2", "ushort": "u2", "uint16": "u2",
    "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
    "float": "f4", "float32": "f4", "double": "f8", "float64": "f8",
}


class _Element:
    def __init__(self, name, count):
        self.name, self.count, self.props = name, count, []

    def fixed(self):
        return all(p[0] == "scalar" for p in self.props)


def _ply_header(path, data):
    """``(format, elements, offset of the data)`` of a PLY file's bytes."""
    if not (data.startswith(b"ply\n") or data.startswith(b"ply\r\n")):
        raise _fail(path, "not a PLY file (it does not start with the line 'ply')")
    end = re.search(rb"(^|\n)end_header[ \t]*\r?\n", data[:MAX_HEADER_BYTES])
    if end is None:
        if re.search(rb"(^|\n)end_header[ \t]*\r?\Z", data[:MAX_HEADER_BYTES]):
            offset = len(data)
        else:
            raise _fail(path, "the PLY header has no end_header line (the file is "
                        "truncated or not a PLY file)")
    else:
        offset = end.end()
    try:
        header = data[:offset].decode("ascii")
    except UnicodeDecodeError:
        raise _fail(path, "the PLY header holds bytes that are not ASCII") from None
    fmt, elements = None, []
    for no, line in enumerate(header.splitlines(), 1):
        words = line.split()
        if not words or words[0] in ("ply", "comment", "obj_info", "end_header"):
            continue
        if words[0] == "format":
            if len(words) != 3 or words[1] not in (
                    "ascii", "binary_little_endian", "binary_big_endian"):
                raise _fail(path, f"PLY header line {no}: unknown format "
                            f"{line.strip()[:60]!r}")
            fmt = words[1]
        elif words[0] == "element":
            if len(words) != 3 or not _INT_TEXT.match(words[2]) or int(words[2]) < 0:
                raise _fail(path, f"PLY header line {no}: {line.strip()[:60]!r} is "
                            "not 'element NAME COUNT' with a count >= 0")
            elements.append(_Element(words[1], int(words[2])))
        elif words[0] == "property":
            if not elements:
                raise _fail(path, f"PLY header line {no}: a property before any "
                            "element")
            if len(words) == 5 and words[1] == "list":
                ctype, itype = _PLY_TYPES.get(words[2]), _PLY_TYPES.get(words[3])
                if ctype is None or itype is None or ctype[0] == "f":
                    raise _fail(path, f"PLY header line {no}: {line.strip()[:60]!r}"
                                " is not 'property list COUNT_TYPE ITEM_TYPE NAME' "
                                "with an integer count type")
                elements[-1].props.append(("list", words[4], ctype, itype))
            elif len(words) == 3 and words[1] in _PLY_TYPES:
                elements[-1].props.append(("scalar", words[2], _PLY_TYPES[words[1]]))
            else:
                raise _fail(path, f"PLY header line {no}: unknown property "
                            f"{line.strip()[:60]!r}")
        else:
            raise _fail(path, f"PLY header line {no}: unknown keyword "
                        f"{words[0][:30]!r}")
    if fmt is None:
        raise _fail(path, "the PLY header has no format line")
    return fmt, elements, offset


def _ply_targets(path, elements):
    """The vertex element and its x, y, z; the face element and its list."""
    by_name = {e.name: e for e in elements}
    vert, face = by_name.get("vertex"), by_name.get("face")
    if vert is None or face is None:
        raise _fail(path, "the PLY file has no "
                    + ("vertex" if vert is None else "face") + " element; a "
                    "triangle mesh needs both")
    names = [p[1] for p in vert.props]
    for axis in "xyz":
        if axis not in names:
            raise _fail(path, f"the PLY vertex element has no property {axis!r}")
    lists = [p for p in face.props
             if p[0] == "list" and p[1] in ("vertex_indices", "vertex_index")]
    if not lists:
        raise _fail(path, "the PLY face element has no list property "
                    "'vertex_indices'")
    if lists[0][3][0] == "f":
        raise _fail(path, f"PLY face indices are declared as floating-point "
                    f"({lists[0][3]}); vertex indices must be integers")
    return vert, face, lists[0][1]


def _ply_ascii(path, text, elements, vert, face, list_name):
    tokens = text.split()
    pos = 0
    V = F = None
    for el in elements:
        if el.fixed():
            k = len(el.props)
            need = el.count * k
            if len(tokens) - pos < need:
                raise _truncated(path, el, (len(tokens) - pos) // max(k, 1))
            block = tokens[pos:pos + need]
            pos += need
            if el is vert:
                try:
                    arr = np.array(block, dtype=np.float64).reshape(el.count, k)
                except ValueError:
                    bad = next(i for i, t in enumerate(block) if not _is_float(t))
                    raise _fail(path, f"PLY vertex {bad // k}: {_show(block[bad])} "
                                "is not a number") from None
                cols = [p[1] for p in el.props]
                V = arr[:, [cols.index(a) for a in "xyz"]]
            continue
        if el is face and len(el.props) == 1 and len(tokens) - pos >= 4 * el.count:
            # the common case: triangles only, each "3 i j k"
            block = tokens[pos:pos + 4 * el.count]
            if all(c == b"3" for c in block[0::4]):
                try:
                    F = np.array(block, dtype=np.int64).reshape(-1, 4)[:, 1:]
                except (ValueError, OverflowError):
                    pass  # the element-by-element pass says where and why
                else:
                    pos += 4 * el.count
                    continue
        # a list property: element by element
        rows = []
        for i in range(el.count):
            row = []
            for p in el.props:
                if pos >= len(tokens):
                    raise _truncated(path, el, i)
                if p[0] == "scalar":
                    pos += 1
                    continue
                c = tokens[pos]
                if not _INT.match(c) or int(c) < 0:
                    raise _fail(path, f"PLY {el.name} {i}: the list length "
                                f"{_show(c)} is not a whole number")
                c = int(c)
                if len(tokens) - pos - 1 < c:
                    raise _truncated(path, el, i)
                items = tokens[pos + 1:pos + 1 + c]
                pos += 1 + c
                if el is face and p[1] == list_name:
                    for t in items:
                        if not _INT.match(t):
                            raise _fail(path, f"PLY face {i}: vertex index "
                                        f"{_show(t)} is not an integer")
                    row = [int(t) for t in items]
            if el is face:
                rows.append(row)
        if el is face:
            F = _ply_faces(path, rows)
    if pos != len(tokens):
        raise _fail(path, f"{len(tokens) - pos} values follow the last element "
                    "the PLY header declares: the header's counts do not match "
                    "the data")
    return V, F


def _is_float(token):
    try:
        float(token)
    except ValueError:
        return False
    return True


def _ply_faces(path, rows):
    if isinstance(rows, np.ndarray):  # read as triangles already
        return rows
    for i, r in enumerate(rows):
        if len(r) < 3:
            raise _fail(path, f"PLY face {i} has {len(r)} vertices, expected at "
                        "least 3")
    return rows


def _ply_binary(path, data, offset, fmt, elements, vert, face, list_name):
    order = "<" if fmt == "binary_little_endian" else ">"
    pos = offset
    V = F = None
    for el in elements:
        remaining = len(data) - pos
        if el.fixed():
            dt = np.dtype([(f"p{j}", order + p[2]) for j, p in enumerate(el.props)])
            need = el.count * dt.itemsize
            if need > remaining:
                have = remaining // max(dt.itemsize, 1)
                raise _fail(path, f"the PLY header declares {el.count} "
                            f"{el.name} elements ({need} bytes), the file holds "
                            f"{have} ({remaining} bytes): it is truncated or the "
                            "header is wrong")
            rec = np.frombuffer(data, dtype=dt, count=el.count, offset=pos)
            pos += need
            if el is vert:
                cols = [p[1] for p in el.props]
                V = np.stack([rec[f"p{cols.index(a)}"].astype(np.float64)
                              for a in "xyz"], axis=1)
            continue
        rows, pos = _ply_binary_lists(path, data, pos, order, el,
                                      list_name if el is face else None)
        if el is face:
            F = _ply_faces(path, rows)
    extra = data[pos:]
    if extra.strip(b" \t\r\n\0"):
        raise _fail(path, f"{len(extra)} bytes follow the last element the PLY "
                    "header declares: the header's counts do not match the data")
    return V, F


def _ply_binary_lists(path, data, pos, order, el, list_name):
    """Rows of the list property ``list_name`` of a binary element with lists
    (None: only skipped), and the offset after the element."""
    remaining = len(data) - pos
    # the common case: every list has three entries, so each element is a
    # fixed record; checked on the counts before it is taken
    fields = []
    for j, p in enumerate(el.props):
        if p[0] == "scalar":
            fields.append((f"p{j}", order + p[2]))
        else:
            fields += [(f"c{j}", order + p[2]), (f"p{j}", order + p[3], (3,))]
    dt = np.dtype(fields)
    if el.count * dt.itemsize <= remaining:
        rec = np.frombuffer(data, dtype=dt, count=el.count, offset=pos)
        if all(np.all(rec[f"c{j}"] == 3) for j, p in enumerate(el.props)
               if p[0] == "list"):
            rows = None
            if list_name is not None:
                j = next(j for j, p in enumerate(el.props) if p[1] == list_name)
                rows = rec[f"p{j}"].astype(np.int64)
            return rows, pos + el.count * dt.itemsize
    rows = [] if list_name is not None else None
    sizes = [np.dtype(p[2]).itemsize if p[0] == "scalar" else None for p in el.props]
    for i in range(el.count):
        row = None
        for j, p in enumerate(el.props):
            if p[0] == "scalar":
                pos += sizes[j]
                continue
            cdt = np.dtype(order + p[2])
            idt = np.dtype(order + p[3])
            if pos + cdt.itemsize > len(data):
                raise _truncated(path, el, i)
            c = int(np.frombuffer(data, dtype=cdt, count=1, offset=pos)[0])
            pos += cdt.itemsize
            if c < 0:
                raise _fail(path, f"PLY {el.name} {i}: negative list length {c}")
            if pos + c * idt.itemsize > len(data):
                raise _truncated(path, el, i)
            if p[1] == list_name:
                row = np.frombuffer(data, dtype=idt, count=c, offset=pos).astype(
                    np.int64).tolist()
            pos += c * idt.itemsize
        if pos > len(data):
            raise _truncated(path, el, i)
        if rows is not None:
            rows.append(row if row is not None else [])
    return rows, pos


def _truncated(path, el, i):
    return _fail(path, f"the PLY header declares {el.count} {el.name} elements, "
                 f"the file holds {i}: it is truncated or the header is wrong")


def read_ply(path):
    """Read the vertices and faces of a PLY file (ASCII or binary).

    Parameters
    ----------
    path : str or os.PathLike

    Returns
    -------
    V : (n, 3) numpy float64 array
        The ``x``, ``y``, ``z`` properties of the ``vertex`` element.
    F : (m, 3) numpy int64 array
        The ``vertex_indices`` (or ``vertex_index``) lists of the ``face``
        element, polygons fan-triangulated.

    Raises
    ------
    MeshReadError
        A malformed header; element counts that do not match the data (fewer
        or more values than declared); face indices declared or written as
        non-integers, or past the vertex list.
    """
    path = Path(os.fspath(path))
    data = path.read_bytes()
    fmt, elements, offset = _ply_header(path, data)
    vert, face, list_name = _ply_targets(path, elements)
    if fmt == "ascii":
        V, rows = _ply_ascii(path, data[offset:], elements, vert, face, list_name)
    else:
        V, rows = _ply_binary(path, data, offset, fmt, elements, vert, face,
                              list_name)
    if isinstance(rows, np.ndarray):
        F = rows
        bad = np.flatnonzero(((F < 0) | (F >= len(V))).any(axis=1))
        if len(bad):
            j = int(bad[0])
            raise _fail(path, f"{len(bad)} faces refer to vertices past the vertex "
                        f"list ({len(V)} vertices), first PLY face {j} = "
                        f"{F[j].tolist()}; the file is truncated or corrupt")
        return V, F
    F = _face_array(path, _fan(rows), len(V),
                    lambda i: "a PLY face")
    return V, F


# --- OFF ---------------------------------------------------------------------------

_OFF_KEY = re.compile(r"(ST)?(C)?(N)?(4)?(n)?OFF\Z")


def read_off(path):
    """Read an OFF file (``OFF``, ``COFF``, ``NOFF``, ``STOFF`` ... in text).

    Parameters
    ----------
    path : str or os.PathLike

    Returns
    -------
    V : (n, 3) numpy float64 array
    F : (m, 3) numpy int64 array
        Polygons fan-triangulated; colours after a face's indices ignored.

    Raises
    ------
    MeshReadError
        No ``OFF`` keyword or counts; a count that does not match the lines
        that follow (fewer, or lines left over); a vertex that is not three
        numbers; a face whose indices are not integers or are past the vertex
        list; binary OFF or a dimension other than 3.
    """
    path = Path(os.fspath(path))
    lines = []
    with open(path, "rb") as fh:
        for lineno, raw in enumerate(fh, 1):
            words = raw.split(b"#", 1)[0].split()
            if words:
                lines.append((lineno, words))
    if not lines:
        raise _fail(path, "the OFF file holds no data")
    lineno, words = lines[0]
    key = words[0].decode("latin-1")
    m = _OFF_KEY.match(key)
    if m is None:
        raise _fail(path, f"not an OFF file: the first word is {key[:20]!r}, "
                    "expected OFF (or COFF, NOFF, STOFF, ...)")
    if m.group(4) or m.group(5):
        raise _fail(path, f"{key} files (points not in 3 dimensions) are not "
                    "supported")
    rest = words[1:]
    body = lines[1:]
    if rest and rest[0].upper() == b"BINARY":
        raise _fail(path, "binary OFF files are not supported; save it as text OFF "
                    "or PLY")
    if not rest:
        if not body:
            raise _fail(path, "the OFF file ends after its keyword (no counts)")
        lineno, rest = body[0]
        body = body[1:]
    if len(rest) not in (2, 3) or not all(w.isdigit() for w in rest):
        raise _fail(path, f"line {lineno}: expected the counts 'VERTICES FACES "
                    f"EDGES', found {_show(b' '.join(rest))}")
    nv, nf = int(rest[0]), int(rest[1])
    if len(body) < nv + nf:
        have_v = min(nv, len(body))
        have_f = max(0, len(body) - nv)
        raise _fail(path, f"the OFF header declares {nv} vertices and {nf} faces, "
                    f"the file holds {have_v} vertex and {have_f} face lines: it "
                    "is truncated or the counts are wrong")
    if len(body) > nv + nf:
        ln = body[nv + nf][0]
        raise _fail(path, f"{len(body) - nv - nf} lines follow the {nf} faces the "
                    f"OFF header declares, first at line {ln}: the counts do not "
                    "match the data")
    verts = [_point(path, ln, w) for ln, w in body[:nv]]
    polys, where = [], []
    for ln, w in body[nv:]:
        if not _INT.match(w[0]):
            raise _fail(path, f"line {ln} is not a face: its vertex count "
                        f"{_show(w[0])} is not a whole number")
        k = int(w[0])
        if k < 3:
            raise _fail(path, f"line {ln} has a face with {k} vertices, expected "
                        "at least 3")
        if len(w) < k + 1:
            raise _fail(path, f"line {ln} has a face of {k} vertices with only "
                        f"{len(w) - 1} indices")
        for t in w[1:k + 1]:
            if not _INT.match(t):
                raise _fail(path, f"line {ln}: vertex index {_show(t)} is not an "
                            "integer")
        polys.append([int(t) for t in w[1:k + 1]])
        where.append(ln)
    V = np.asarray(verts, dtype=np.float64).reshape(-1, 3)
    return V, _line_faces(path, polys, where, len(V))


# --- STL ---------------------------------------------------------------------------


def read_stl(path):
    """Read the triangles of an STL file (binary or ASCII) as corner positions.

    Parameters
    ----------
    path : str or os.PathLike

    Returns
    -------
    P : (3 m, 3) numpy float64 array
        The corners, three per triangle, in file order (STL has no vertex
        list: :func:`spherical.mesh.io.read_mesh` merges equal positions).

    Raises
    ------
    MeshReadError
        Neither a binary STL whose size matches its triangle count nor an
        ASCII STL (``solid`` ... ``facet`` ... three ``vertex`` lines per
        facet ... ``endsolid``).
    """
    path = Path(os.fspath(path))
    data = path.read_bytes()
    if len(data) >= 84:
        count = int(np.frombuffer(data, dtype="<u4", count=1, offset=80)[0])
        if len(data) == 84 + 50 * count:
            rec = np.frombuffer(data, dtype=np.dtype([
                ("normal", "<f4", (3,)), ("corners", "<f4", (3, 3)),
                ("attr", "<u2")]), count=count, offset=84)
            return rec["corners"].reshape(-1, 3).astype(np.float64)
    head = data[:512].lstrip()
    if not head.startswith(b"solid") or b"\0" in data[:4096]:
        if len(data) < 84:
            raise _fail(path, f"not an STL file: {len(data)} bytes are too few for "
                        "a binary STL (84 bytes of header) and it does not start "
                        "with 'solid' as an ASCII STL does")
        raise _fail(path, f"not a complete STL file: as a binary STL its header "
                    f"declares {count} triangles ({84 + 50 * count} bytes), the file "
                    f"has {len(data)} bytes (truncated, or not an STL file); it "
                    "does not start with 'solid' as an ASCII STL does")
    return _stl_ascii(path, data)


def _stl_ascii(path, data):
    corners, in_facet, k, start = [], False, 0, 0
    for lineno, raw in enumerate(data.splitlines(), 1):
        w = raw.split()
        if not w:
            continue
        key = w[0].lower()
        if key == b"facet":
            if in_facet:
                raise _fail(path, f"line {lineno}: a facet begins before the facet "
                            f"of line {start} ends")
            in_facet, k, start = True, 0, lineno
        elif key == b"vertex":
            if not in_facet:
                raise _fail(path, f"line {lineno}: a vertex outside any facet")
            if len(w) != 4:
                raise _fail(path, f"line {lineno}: a vertex needs 3 coordinates, "
                            f"found {len(w) - 1}")
            corners.append(_point(path, lineno, w[1:]))
            k += 1
        elif key == b"endfacet":
            if not in_facet or k != 3:
                raise _fail(path, f"the facet of line {start} has {k} vertices, "
                            "expected 3")
            in_facet = False
        elif key in (b"solid", b"endsolid", b"outer", b"endloop"):
            continue
        else:
            raise _fail(path, f"line {lineno}: unexpected {_show(w[0])} in an ASCII "
                        "STL file")
    if in_facet:
        raise _fail(path, f"the facet of line {start} never ends: the file is "
                    "truncated")
    return np.asarray(corners, dtype=np.float64).reshape(-1, 3)


# --- GLB / glTF --------------------------------------------------------------------


def check_gltf(path):
    """Check the container of a GLB or glTF file before a loader reads it.

    Parameters
    ----------
    path : str or os.PathLike
        A ``.glb`` (binary: the magic ``glTF``, version 2, a total length
        equal to the file's, a JSON chunk first) or ``.gltf`` (a JSON object
        with an ``asset``; every buffer ``uri`` that is a file must exist
        beside it).

    Raises
    ------
    MeshReadError
        What is wrong with the container.
    """
    path = Path(os.fspath(path))
    if path.suffix.lower() == ".glb":
        # the header and the JSON chunk only: the loader reads the binary buffer
        size = path.stat().st_size
        with open(path, "rb") as fh:
            head = fh.read(20)
            if len(head) < 20 or head[:4] != b"glTF":
                raise _fail(path, "not a GLB file (it does not start with the "
                            "bytes 'glTF')")
            version, length = np.frombuffer(head, dtype="<u4", count=2, offset=4)
            if int(version) != 2:
                raise _fail(path, f"GLB version {int(version)}; only glTF 2 is read")
            if int(length) != size:
                raise _fail(path, f"the GLB header declares {int(length)} bytes, "
                            f"the file has {size}: it is truncated or corrupt")
            chunk_len, _ = np.frombuffer(head, dtype="<u4", count=2, offset=12)
            if head[16:20] != b"JSON" or 20 + int(chunk_len) > size:
                raise _fail(path, "the GLB file's first chunk is not a complete "
                            "JSON chunk")
            text = fh.read(int(chunk_len))
    else:
        text = path.read_bytes()
    try:
        doc = json.loads(text.decode("utf-8"))
    except (UnicodeDecodeError, ValueError) as exc:
        raise _fail(path, f"not a glTF file: its JSON does not parse ({exc})") from None
    if not isinstance(doc, dict) or "asset" not in doc:
        raise _fail(path, "not a glTF file: its JSON has no 'asset' object")
    if path.suffix.lower() == ".gltf":
        buffers = doc.get("buffers") or []
        for i, buf in enumerate(buffers if isinstance(buffers, list) else []):
            uri = buf.get("uri") if isinstance(buf, dict) else None
            if isinstance(uri, str) and not uri.startswith("data:"):
                target = path.parent / unquote(uri)
                if not target.is_file():
                    raise _fail(path, f"buffer {i} is the file {uri!r}, which does "
                                f"not exist beside it")
