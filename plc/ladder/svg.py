"""A network drawn as LAD in SVG, laid out the way TIA Portal lays it out.

The network title and comment on top; each rung from the left power rail, its
contacts in series left to right, parallel branches under each other joined by
vertical bars, coils and boxes to the right. Above every operand its symbolic
name in quotes and its absolute address, below it the tag's comment (the full
comment is the element's tooltip). Boxes show the instruction, the instance
above it, inputs on the left and outputs on the right.

With a `Status` (program status), wires and elements that carry power are drawn
solid green and the others dashed blue, as TIA shows them online; each box pin and
compare operand shows its value, and an operand that is forced has TIA's red "F"
mark. `highlight` frames the elements that decided a change (the "why" query).
"""
from __future__ import annotations

import html
from typing import Any, Iterable

from plc.ladder.elements import (
    CMP, IN_RANGE, NC, NOT, OUT_RANGE, Box, Coil, N, NCoil, P, Parallel, PCoil, R, S, Series, operand_kind,
    operand_text,
)

CELL_W = 124
ROW_H = 74
WIRE_Y = 38
"""Where the wire runs in an element's cell, from its top (labels above, comment below)."""
PIN_MARGIN = 88
"""Room left and right of a box for its pins' operands: the name, and the address under it."""
BOX_W = 112 + 2 * PIN_MARGIN
PIN_H = 30
RAIL_X = 14
ON, OFF, UNKNOWN = "#1a9c30", "#1f5fbf", "#444"
FONT = 'font-family="Arial,Helvetica,sans-serif"'
"""A presentation attribute, not a style: the HMI's content security policy allows no inline styles."""


class Layout:
    """Size of an element in pixels and where its wire runs."""

    __slots__ = ("w", "h", "wy")

    def __init__(self, w: int, h: int, wy: int) -> None:
        self.w, self.h, self.wy = w, h, wy


def layout(el) -> Layout:
    if isinstance(el, Series):
        parts = [layout(x) for x in el.items] or [Layout(30, ROW_H, WIRE_Y)]
        wy = max(p.wy for p in parts)
        return Layout(sum(p.w for p in parts), max(wy - p.wy + p.h for p in parts), wy)
    if isinstance(el, Parallel):
        parts = [layout(b) for b in el.branches]
        return Layout(max(p.w for p in parts) + 20, sum(p.h for p in parts), parts[0].wy)
    if isinstance(el, Box):
        rows = max(len(_box_inputs(el)), len(_box_outputs(el)))
        return Layout(BOX_W, 44 + rows * PIN_H + 22, WIRE_Y + 6)
    if isinstance(el, (CMP, IN_RANGE, OUT_RANGE)):
        return Layout(CELL_W, ROW_H + 18, WIRE_Y + 4)
    return Layout(CELL_W, ROW_H, WIRE_Y)


def _box_inputs(el: Box) -> list[str]:
    return [el.flow_pin, *el.inputs]


def _box_outputs(el: Box) -> list[str]:
    return [el.flow_out, *el.outputs] if el.flow_out not in el.outputs else list(el.outputs)


class _Painter:
    def __init__(self, tags, status, highlight: set, forced: set) -> None:
        self.tags, self.status, self.highlight, self.forced = tags, status, highlight, forced
        self.out: list[str] = []

    # -- helpers -------------------------------------------------------------------------------------

    def flow(self, el, side: int) -> bool | None:
        if self.status is None:
            return None
        f = self.status.flow.get(getattr(el, "id", None))
        return None if f is None else f[side]

    def wire(self, x1: float, y1: float, x2: float, y2: float, powered: bool | None) -> None:
        if x1 == x2 and y1 == y2:
            return
        colour = _colour(powered)
        dash = ' stroke-dasharray="5 3"' if powered is False else ""
        width = 2.5 if powered else 1.5
        self.out.append(f'<line x1="{x1}" y1="{y1}" x2="{x2}" y2="{y2}" stroke="{colour}" '
                        f'stroke-width="{width}"{dash}/>')

    def text(self, x: float, y: float, s: str, size: int = 11, anchor: str = "middle", colour: str = "#000",
             weight: str = "normal", cls: str = "") -> None:
        c = f' class="{cls}"' if cls else ""
        self.out.append(f'<text x="{x}" y="{y}" font-size="{size}" text-anchor="{anchor}" fill="{colour}" '
                        f'font-weight="{weight}" {FONT}{c}>{html.escape(s)}</text>')

    def tag(self, op):
        """The tag table's entry for `op`, or None (no table, or not a tag of it)."""
        return self.tags[op] if self.tags is not None and op in self.tags else None

    def tag_info(self, op) -> tuple[str, str, str]:
        """(name as TIA shows it, address, comment) of an operand."""
        kind = operand_kind(op)
        if kind == "tag" and not str(op).startswith("%"):
            tag = self.tag(op)
            return f'"{op}"', tag.address if tag else "", (tag.description or "") if tag else ""
        if kind == "const" and getattr(op, "label", ""):
            return operand_text(op), op.label, ""          # the constant's meaning where an address would be
        if kind == "indexed" and self.tags is not None:
            return operand_text(op), "", "indirect: the tag the index points at"
        return operand_text(op), "", ""

    def value_text(self, v: Any) -> str:
        if v is True or v is False:
            return "TRUE" if v else "FALSE"
        if isinstance(v, float):
            return f"{v:.4g}"
        return str(v)

    def values(self, el) -> dict:
        return self.status.values.get(el.id, {}) if self.status is not None else {}

    def is_forced(self, op) -> bool:
        if not isinstance(op, str) or not self.forced:
            return False
        if op in self.forced:
            return True
        tag = self.tag(op)
        return tag is not None and tag.address in self.forced

    def forced_mark(self, x: float, y: float) -> None:
        """TIA's mark of a forced operand: a red square with a white F."""
        self.out.append(f'<rect x="{x}" y="{y}" width="11" height="11" fill="#d01010"/>')
        self.text(x + 5.5, y + 9.5, "F", 9, colour="#fff", weight="bold")

    def operand_labels(self, op, cx: float, top: float, bottom: float) -> None:
        name, address, comment = self.tag_info(op)
        self.text(cx, top + 11, _short(name, 20), 10.5, weight="bold")
        if address:
            self.text(cx, top + 22, address, 9.5, colour="#555")
        if comment:
            self.text(cx, bottom, _short(comment, 22), 8.5, colour="#777")
        if self.is_forced(op):
            self.forced_mark(cx + 46, top + 2)

    def pin_labels(self, op, x: float, py: float, anchor: str) -> None:
        """A box pin's operand: its name over the wire and its address under it; the whole, with the
        comment, as the tooltip."""
        name, address, comment = self.tag_info(op)
        self.out.append("<g>")
        self.title(op, [name, address, comment])
        self.text(x, py - 3, _short(name, 17), 8.5, anchor=anchor, weight="bold")
        if address:
            self.text(x, py + 9, address, 8, anchor=anchor, colour="#555")
        if self.is_forced(op):
            self.forced_mark(x + (2 if anchor == "start" else -13), py + 1)
        self.out.append("</g>")

    def frame(self, el, x, y, w, h) -> None:
        if getattr(el, "id", None) in self.highlight:
            self.out.append(f'<rect x="{x + 3}" y="{y + 2}" width="{w - 6}" height="{h - 4}" rx="5" fill="#ffe66a" '
                            f'fill-opacity="0.45" stroke="#e0a800" stroke-width="2"/>')

    def title(self, el, lines: Iterable[str]) -> None:
        tip = "\n".join(x for x in lines if x)
        if tip:
            self.out.append(f"<title>{html.escape(tip)}</title>")

    # -- elements ------------------------------------------------------------------------------------

    def draw(self, el, x: float, y: float, lay: Layout) -> None:
        """Draw `el` with its top-left corner at (x, y)."""
        wy = y + lay.wy
        if isinstance(el, Series):
            cx = x
            for item in el.items:
                sub = layout(item)
                self.draw(item, cx, wy - sub.wy, sub)
                cx += sub.w
            return
        if isinstance(el, Parallel):
            self.parallel(el, x, y, lay)
            return
        self.out.append(f'<g data-id="{el.id}">')
        self.frame(el, x, y, lay.w, lay.h)
        if isinstance(el, Box):
            self.box(el, x, y, lay)
        elif isinstance(el, (CMP, IN_RANGE, OUT_RANGE)):
            self.compare(el, x, y, lay)
        else:
            self.simple(el, x, y, lay)
        self.out.append("</g>")

    def simple(self, el, x, y, lay) -> None:
        """Contacts, NOT and coils: a small symbol on the wire, the operand above."""
        wy, cx = y + lay.wy, x + lay.w / 2
        pin, pout = self.flow(el, 0), self.flow(el, 1)
        half = 11
        self.wire(x, wy, cx - half, wy, pin)
        self.wire(cx + half, wy, x + lay.w, wy, pout)
        # the symbol shows whether the element passes power (TIA colours the contact by its result)
        colour = _colour(pout)
        sw = 2.5 if pout else 1.5
        coil = isinstance(el, (Coil, S, R, PCoil, NCoil))
        if coil:
            self.out.append(f'<path d="M{cx - 5} {wy - 11} A 11 11 0 0 0 {cx - 5} {wy + 11}" fill="none" '
                            f'stroke="{colour}" stroke-width="{sw}"/>')
            self.out.append(f'<path d="M{cx + 5} {wy - 11} A 11 11 0 0 1 {cx + 5} {wy + 11}" fill="none" '
                            f'stroke="{colour}" stroke-width="{sw}"/>')
            mark = {S: "S", R: "R", PCoil: "P", NCoil: "N"}.get(type(el), "")
        elif isinstance(el, NOT):
            self.out.append(f'<rect x="{cx - half}" y="{wy - 9}" width="{2 * half}" height="18" fill="#fff" '
                            f'stroke="{colour}" stroke-width="{sw}"/>')
            mark = "NOT"
        else:
            for dx in (-half, half):
                self.out.append(f'<line x1="{cx + dx / 2}" y1="{wy - 12}" x2="{cx + dx / 2}" y2="{wy + 12}" '
                                f'stroke="{colour}" stroke-width="{sw + 0.5}"/>')
            mark = {NC: "/", P: "P", N: "N"}.get(type(el), "")
            if isinstance(el, NC):
                self.out.append(f'<line x1="{cx - 7}" y1="{wy + 10}" x2="{cx + 7}" y2="{wy - 10}" '
                                f'stroke="{colour}" stroke-width="{sw}"/>')
                mark = ""
        if mark:
            self.text(cx, wy + 4, mark, 10 if mark != "NOT" else 8, colour=colour, weight="bold")
        op = getattr(el, "op", None)
        if op is not None:
            self.operand_labels(op, cx, y, y + lay.h - 8)
            name, address, comment = self.tag_info(op)
            self.title(el, [name, address, comment])
        if isinstance(el, (P, N, PCoil, NCoil)):
            self.text(cx, wy + 24, operand_text(el.M), 8.5, colour="#555")

    def compare(self, el, x, y, lay) -> None:
        wy, cx = y + lay.wy, x + lay.w / 2
        pin, pout = self.flow(el, 0), self.flow(el, 1)
        half = 24 if isinstance(el, CMP) else 36
        self.wire(x, wy, cx - half, wy, pin)
        self.wire(cx + half, wy, x + lay.w, wy, pout)
        colour = _colour(pout)
        self.out.append(f'<rect x="{cx - half}" y="{wy - 14}" width="{2 * half}" height="28" fill="#fff" '
                        f'stroke="{colour}" stroke-width="{2 if pout else 1.2}"/>')
        vals = self.values(el)
        if isinstance(el, CMP):
            self.text(cx, wy - 2, "CMP", 8, colour="#333")
            self.text(cx, wy + 10, el.op, 11, weight="bold")
            top, bottom = (el.IN1, "IN1"), (el.IN2, "IN2")
        else:
            self.text(cx, wy - 2, type(el).__name__, 7.5, colour="#333")
            self.text(cx, wy + 10, f"{operand_text(el.MIN)} .. {operand_text(el.MAX)}", 7.5)
            top, bottom = (el.VAL, "VAL"), (None, "")
        name, address, comment = self.tag_info(top[0])
        self.text(cx, y + 11, _short(name, 20), 10.5, weight="bold")
        if "VAL" in vals or "IN1" in vals:
            self.value_box(cx + 30, y + 14, vals.get(top[1]))
        elif address:
            self.text(cx, y + 22, address, 9.5, colour="#555")
        if bottom[0] is not None:
            name2, address2, _ = self.tag_info(bottom[0])
            self.text(cx, wy + 27, _short(name2, 20), 10.5, weight="bold")
            if "IN2" in vals:
                self.value_box(cx + 30, wy + 30, vals.get("IN2"))
            elif address2:
                self.text(cx, wy + 38, address2, 9.5, colour="#555")
        if self.is_forced(top[0]):
            self.forced_mark(cx + 46, y + 2)
        self.title(el, [name, address, comment])

    def value_box(self, x, y, v) -> None:
        s = self.value_text(v)
        w = 7 + 6 * len(s)
        self.out.append(f'<rect x="{x}" y="{y - 9}" width="{w}" height="12" fill="#f3f3d0" stroke="#999" '
                        f'stroke-width="0.5"/>')
        self.text(x + 3, y, s, 9, anchor="start", colour="#202080")

    def box(self, el: Box, x, y, lay) -> None:
        wy = y + lay.wy
        bx, bw = x + PIN_MARGIN, BOX_W - 2 * PIN_MARGIN
        top = wy - 14
        rows = max(len(_box_inputs(el)), len(_box_outputs(el)))
        bh = 22 + rows * PIN_H
        pin, pout = self.flow(el, 0), self.flow(el, 1)
        colour = UNKNOWN if pout is None else ON if (pin or pout) else OFF
        self.wire(x, wy, bx, wy, pin)
        self.wire(bx + bw, wy, x + lay.w, wy, pout)
        self.out.append(f'<rect x="{bx}" y="{top - 6}" width="{bw}" height="{bh}" fill="#fff" stroke="{colour}" '
                        f'stroke-width="{2 if pin else 1.2}"/>')
        if el.name and el.stateful:
            self.text(bx + bw / 2, top - 10, f"#{el.name}", 9.5, colour="#555")
        self.text(bx + bw / 2, top + 6, _short(el.title, 16), 10, weight="bold")
        vals = self.values(el)
        for i, p in enumerate(_box_inputs(el)):
            py = wy + i * PIN_H
            self.text(bx + 3, py + 4, p, 8.5, anchor="start")
            op = el.pins.get(p)
            if op is not None:
                self.wire(x + 6, py, bx, py, None if self.status is None else True)
                self.pin_labels(op, bx - 4, py, "end")
            if p in vals and i:
                self.value_box(x + 2, py + 19, vals[p])
        for i, p in enumerate(_box_outputs(el)):
            py = wy + i * PIN_H
            self.text(bx + bw - 3, py + 4, p, 8.5, anchor="end")
            op = el.outs.get(p)
            if op is not None:
                self.wire(bx + bw, py, x + lay.w - 6, py, None if self.status is None else True)
                self.pin_labels(op, bx + bw + 4, py, "start")
            if p in vals and i:
                self.value_box(bx + bw + 4, py + 19, vals[p])
        doc = getattr(getattr(el, "fn", None), "__doc__", None) or el.__doc__ or ""
        self.title(el, [el.title, doc.strip().splitlines()[0] if doc.strip() else ""])

    def parallel(self, el: Parallel, x, y, lay) -> None:
        pin, pout = self.flow(el, 0), self.flow(el, 1)
        cy = y
        first_wy = None
        bar = []
        for b in el.branches:
            sub = layout(b)
            wy = cy + sub.wy
            first_wy = wy if first_wy is None else first_wy
            self.wire(x, wy, x + 10, wy, pin)
            self.draw(b, x + 10, cy, sub)
            bout = self.branch_out(b, pin)
            self.wire(x + 10 + sub.w, wy, x + lay.w - 10, wy, bout)
            bar.append((wy, bout))
            cy += sub.h
        xr = x + lay.w - 10
        self.wire(x, first_wy, x, bar[-1][0], pin)
        for i in range(len(bar) - 1):
            # the right bar carries power up to the output from any powered branch below
            powered = None if pout is None else any(p for _, p in bar[i + 1:])
            self.wire(xr, bar[i][0], xr, bar[i + 1][0], powered)
        self.wire(xr, first_wy, x + lay.w, first_wy, pout)

    def branch_out(self, b: Series, pin):
        if self.status is None:
            return None
        last = None
        for item in b.items:
            f = self.status.flow.get(getattr(item, "id", None))
            if f is not None:
                last = f[1]
        return pin if last is None else last


def _colour(powered: bool | None) -> str:
    """Green where power flows, blue where it does not, grey without a status."""
    return UNKNOWN if powered is None else ON if powered else OFF


def _short(s: str, n: int) -> str:
    return s if len(s) <= n else s[: n - 1] + "…"


def render_network(net, tags=None, status=None, highlight: Iterable[str] = (), forced: Iterable[str] = (),
                   width: int | None = None) -> str:
    """The network as an SVG document (a string). See the module docstring."""
    p = _Painter(tags, status, set(highlight), set(forced))
    y = 8
    head = []
    p.text(RAIL_X, y + 14, f"Network {net.number}: {net.title}", 14, anchor="start", weight="bold")
    y += 22
    for line in _comment_lines(getattr(net, "comment", "")):
        head.append(line)
        p.text(RAIL_X, y + 12, line, 10, anchor="start", colour="#555")
        y += 14
    y += 8
    widest = 300
    for k, rung in enumerate(net.rungs, start=1):
        lay = layout(rung)
        if rung.comment:
            p.text(RAIL_X + 8, y + 11, rung.comment, 10, anchor="start", colour="#2a6a2a")
            y += 16
        p.out.append(f'<g class="rung" data-rung="{k}">')
        p.draw(rung, RAIL_X + 8, y, lay)
        p.out.append("</g>")
        p.wire(RAIL_X, y + lay.wy, RAIL_X + 8, y + lay.wy, None if status is None else True)
        p.out.append(f'<line x1="{RAIL_X}" y1="{y - 4}" x2="{RAIL_X}" y2="{y + lay.h}" stroke="#000" '
                     f'stroke-width="3"/>')
        widest = max(widest, RAIL_X + 8 + lay.w + 10)
        y += lay.h + 10
    if status is not None and status.error:
        p.text(RAIL_X, y + 12, f"status: {status.error}", 10, anchor="start", colour="#c00000")
        y += 18
    w = max(width or 0, widest, max((len(h) * 6 for h in head), default=0) + 20)
    return (f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{y + 6}" viewBox="0 0 {w} {y + 6}" '
            f'class="lad">\n<rect width="100%" height="100%" fill="#fff"/>\n' + "\n".join(p.out) + "\n</svg>\n")


def _comment_lines(comment: str, width: int = 120, most: int = 7) -> list[str]:
    """The network comment wrapped, paragraph by paragraph, up to `most` lines (the rest is in the docs)."""
    import textwrap

    lines: list[str] = []
    for para in (comment or "").strip().split("\n\n"):
        lines += textwrap.wrap(" ".join(x.strip() for x in para.splitlines()), width)
    return lines[:most - 1] + ["…"] if len(lines) > most else lines
