"""A :class:`rasterlab.grading.trace.Trace` as text (``rasterlab trace``, ``Trace.format``)
and as an HTML fragment (:func:`trace_html`: explain's page and card, ``_repr_html_`` in
Jupyter). Both show the same rows, in the lab's terms; numbers are printed as Python
prints a float (the shortest text that reads back to the same float64), so that a student
can compare them with the prints of their own program."""

from __future__ import annotations

import html
import math


def num(value) -> str:
    """A float as Python's print() shows it (inf, nan as such); an int as it is."""
    if value is None:
        return "-"
    if isinstance(value, int):
        return str(value)
    value = float(value)
    return repr(value) if math.isfinite(value) else str(value)


def vec(values) -> str:
    return "(" + ", ".join(num(v) for v in values) + ")"


def rows(t) -> list[tuple[str, str]]:
    """(label, value) rows of the trace ``t``, in the pipeline's order."""
    out: list[tuple[str, str]] = [("pixel", f"x={t.x}, y={t.y} of the {t.width}x{t.height} "
                                   "picture (x from the left, y from the top)")]
    if t.conventions != "course":
        out.append(("conventions", f"{t.conventions}: {'; '.join(t.notes)}"))
        if t.drawn:
            out += [("object", str(t.object)), ("depth", num(t.depth)),
                    ("normal", vec(t.normal) if t.normal else "-")]
        else:
            out.append(("drawn", "nothing: the background"))
        out.append(("color", vec(t.color)))
        return out
    out.append(("lab pixel", f"img[v, u] with u={t.u}, v={t.v} (v = H - 1 - y, from the "
                "bottom: the labs flip the image at the end)"))
    if t.mode != "fill":
        out.append(("mode", f"{t.mode}: {'; '.join(t.notes)}"))
        for c in t.corners:
            out.append(("vertex", f"{c.vertex} (v line {c.vertex + 1}): u={num(c.u)}, "
                        f"v={num(c.v)}, z={num(c.z)}"))
        out.append(("color", vec(t.color)))
        return out
    if not t.drawn:
        out.append(("drawn", f"nothing: the background {vec(t.background)}"))
        out += _rival_rows(t)
        return out
    where = f" ({t.obj_file}:{t.obj_line}, f line #{t.f_index + 1})" if t.obj_line else ""
    obj = f"object {t.object}, " if t.object else ""
    out.append(("face", f"{obj}triangle {t.face} (0-based){where}"))
    for i, c in enumerate(t.corners):
        out.append((f"corner {i}", f"vertex {c.vertex} (v line {c.vertex + 1}): "
                    f"u={num(c.u)}, v={num(c.v)}, z={num(c.z)}"))
    l0, l1, l2 = t.barycentric
    out.append(("barycentric", f"l0={num(l0)}, l1={num(l1)}, l2={num(l2)} (all >= 0: inside)"))
    out.append(("z", f"{num(t.z)} = l0 z0 + l1 z1 + l2 z2; the z-buffer keeps "
                f"{num(t.zbuffer)} (the smallest z, the first face on a tie)"))
    out += _rival_rows(t)
    out.append(("light", f"l = {vec(t.light)}"))
    if t.shading == "flat":
        out.append(("normal", f"n = (v1 - v2) x (v1 - v0) = {vec(t.face_normal)}"))
        out.append(("cos", f"cos(n, l) = {num(t.cos)}"))
    elif t.shading == "gouraud":
        for i, c in enumerate(t.corners):
            out.append((f"n{i}", f"{vec(c.normal)}, cos(n{i}, l) = {num(c.cos)}"))
        out.append(("cos", f"l0 cos0 + l1 cos1 + l2 cos2 = {num(t.cos)}"))
    else:
        for i, c in enumerate(t.corners):
            out.append((f"n{i}", vec(c.normal)))
        out.append(("normal", f"n = l0 n0 + l1 n1 + l2 n2 = {vec(t.normal)}"))
        out.append(("cos", f"cos(n, l) = {num(t.cos)}"))
    out.append(("intensity", f"I = -cos = {num(t.intensity)} ({t.shading})"))
    if t.texel is not None:
        tx = t.texel
        out.append(("uv", f"u={num(tx.uv[0])}, v={num(tx.uv[1])} = l0 uv0 + l1 uv1 + l2 uv2"))
        out.append(("texel", f"tex[int(h v), int(w u)] = tex[{tx.row}, {tx.col}] of the "
                    f"flipped {tx.width}x{tx.height} texture (row {tx.file_row} of the "
                    f"file from the top) = {vec(tx.rgb)}"))
        out.append(("color", f"clip(texel * I * color / 255, 0, 255).astype(uint8) = "
                    f"{vec(t.color)}"))
    else:
        out.append(("color", f"clip(I * {vec(t.object_color)}, 0, 255).astype(uint8) = "
                    f"{vec(t.color)}"))
    out.append(("check", "the render's pixel is the same"))
    return out


def _rival_rows(t) -> list[tuple[str, str]]:
    out = []
    for r in t.rivals:
        obj = f"object {r.object}, " if r.object else ""
        lam = f", l = {vec(r.barycentric)}" if r.barycentric is not None else ""
        out.append(("other face", f"{obj}triangle {r.face}: {r.why}, z={num(r.z)}{lam}"))
    return out


def format_trace(t) -> str:
    """The trace as text: one ``label: value`` line per row."""
    return "\n".join(f"{label}: {value}" for label, value in rows(t))


def trace_html(t) -> str:
    """The trace as an HTML fragment (a small table, no images), for explain's page and
    card and for Jupyter."""
    body = "".join(f"<tr><th style=\"text-align:left;padding-right:1em\">"
                   f"{html.escape(label)}</th><td><code>{html.escape(value)}</code></td></tr>"
                   for label, value in rows(t))
    return (f"<table class=\"rasterlab-trace\"><caption style=\"text-align:left\">"
            f"The numbers behind the pixel ({t.x}, {t.y})</caption>{body}</table>")
