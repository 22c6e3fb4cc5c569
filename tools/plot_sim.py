#!/usr/bin/env python3
"""Plot columns of an ffr-sim CSV against time into a PNG.

Pure numpy: a small line rasteriser, a 5x7 bitmap font and a PNG writer
(zlib + struct), so no plotting library is needed.

    python tools/plot_sim.py out.csv -o out.png                 # every column, one panel each
    python tools/plot_sim.py out.csv -o out.png -c beam.tip.x,beam.tip.z -c kinetic,potential,total

Each -c gives one panel (comma-separated column names, or shell-style
patterns such as 'beam.q*'). The x axis is the first column (t) unless --x.
"""

import argparse
import fnmatch
import struct
import sys
import zlib

import numpy as np

_GLYPHS = {
    "0": [" ### ", "#   #", "#  ##", "# # #", "##  #", "#   #", " ### "],
    "1": ["  #  ", " ##  ", "  #  ", "  #  ", "  #  ", "  #  ", " ### "],
    "2": [" ### ", "#   #", "    #", "   # ", "  #  ", " #   ", "#####"],
    "3": ["#####", "   # ", "  #  ", "   # ", "    #", "#   #", " ### "],
    "4": ["   # ", "  ## ", " # # ", "#  # ", "#####", "   # ", "   # "],
    "5": ["#####", "#    ", "#### ", "    #", "    #", "#   #", " ### "],
    "6": ["  ## ", " #   ", "#    ", "#### ", "#   #", "#   #", " ### "],
    "7": ["#####", "    #", "   # ", "  #  ", " #   ", " #   ", " #   "],
    "8": [" ### ", "#   #", "#   #", " ### ", "#   #", "#   #", " ### "],
    "9": [" ### ", "#   #", "#   #", " ####", "    #", "   # ", " ##  "],
    "a": ["     ", "     ", " ### ", "    #", " ####", "#   #", " ####"],
    "b": ["#    ", "#    ", "# ## ", "##  #", "#   #", "#   #", "#### "],
    "c": ["     ", "     ", " ### ", "#    ", "#    ", "#   #", " ### "],
    "d": ["    #", "    #", " ## #", "#  ##", "#   #", "#   #", " ####"],
    "e": ["     ", "     ", " ### ", "#   #", "#####", "#    ", " ### "],
    "f": ["  ## ", " #  #", " #   ", "###  ", " #   ", " #   ", " #   "],
    "g": ["     ", " ####", "#   #", "#   #", " ####", "    #", " ### "],
    "h": ["#    ", "#    ", "# ## ", "##  #", "#   #", "#   #", "#   #"],
    "i": ["  #  ", "     ", " ##  ", "  #  ", "  #  ", "  #  ", " ### "],
    "j": ["   # ", "     ", "  ## ", "   # ", "   # ", "#  # ", " ##  "],
    "k": ["#    ", "#    ", "#  # ", "# #  ", "##   ", "# #  ", "#  # "],
    "l": [" ##  ", "  #  ", "  #  ", "  #  ", "  #  ", "  #  ", " ### "],
    "m": ["     ", "     ", "## # ", "# # #", "# # #", "#   #", "#   #"],
    "n": ["     ", "     ", "# ## ", "##  #", "#   #", "#   #", "#   #"],
    "o": ["     ", "     ", " ### ", "#   #", "#   #", "#   #", " ### "],
    "p": ["     ", "     ", "#### ", "#   #", "#### ", "#    ", "#    "],
    "q": ["     ", "     ", " ## #", "#  ##", " ####", "    #", "    #"],
    "r": ["     ", "     ", "# ## ", "##  #", "#    ", "#    ", "#    "],
    "s": ["     ", "     ", " ####", "#    ", " ### ", "    #", "#### "],
    "t": [" #   ", " #   ", "###  ", " #   ", " #   ", " #  #", "  ## "],
    "u": ["     ", "     ", "#   #", "#   #", "#   #", "#  ##", " ## #"],
    "v": ["     ", "     ", "#   #", "#   #", "#   #", " # # ", "  #  "],
    "w": ["     ", "     ", "#   #", "#   #", "# # #", "# # #", " # # "],
    "x": ["     ", "     ", "#   #", " # # ", "  #  ", " # # ", "#   #"],
    "y": ["     ", "     ", "#   #", "#   #", " ####", "    #", " ### "],
    "z": ["     ", "     ", "#####", "   # ", "  #  ", " #   ", "#####"],
    ".": ["     ", "     ", "     ", "     ", "     ", " ##  ", " ##  "],
    "-": ["     ", "     ", "     ", "#####", "     ", "     ", "     "],
    "+": ["     ", "  #  ", "  #  ", "#####", "  #  ", "  #  ", "     "],
    "_": ["     ", "     ", "     ", "     ", "     ", "     ", "#####"],
    "(": ["   # ", "  #  ", " #   ", " #   ", " #   ", "  #  ", "   # "],
    ")": [" #   ", "  #  ", "   # ", "   # ", "   # ", "  #  ", " #   "],
    "[": [" ### ", " #   ", " #   ", " #   ", " #   ", " #   ", " ### "],
    "]": [" ### ", "   # ", "   # ", "   # ", "   # ", "   # ", " ### "],
    "/": ["     ", "    #", "   # ", "  #  ", " #   ", "#    ", "     "],
    ":": ["     ", " ##  ", " ##  ", "     ", " ##  ", " ##  ", "     "],
    ",": ["     ", "     ", "     ", "     ", " ##  ", "  #  ", " #   "],
    "=": ["     ", "     ", "#####", "     ", "#####", "     ", "     "],
    " ": ["     "] * 7,
}
_FONT = {k: np.array([[c == "#" for c in row] for row in v], dtype=bool) for k, v in _GLYPHS.items()}
_UNKNOWN = np.ones((7, 5), dtype=bool)

COLORS = [(31, 119, 180), (214, 39, 40), (44, 160, 44), (255, 127, 14), (148, 103, 189), (140, 86, 75), (227, 119, 194), (23, 190, 207)]


def write_png(path, img):
    """Writes an H x W x 3 uint8 array as an 8-bit RGB PNG."""
    h, w, _ = img.shape
    raw = b"".join(b"\x00" + img[y].tobytes() for y in range(h))

    def chunk(tag, data):
        return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF)

    png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
    png += chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b"")
    with open(path, "wb") as f:
        f.write(png)


class Canvas:
    def __init__(self, w, h):
        self.img = np.full((h, w, 3), 255, dtype=np.uint8)
        self.w, self.h = w, h

    def rect(self, x0, y0, x1, y1, color):
        x0, x1 = sorted((int(round(x0)), int(round(x1))))
        y0, y1 = sorted((int(round(y0)), int(round(y1))))
        x0, y0 = max(x0, 0), max(y0, 0)
        x1, y1 = min(x1, self.w - 1), min(y1, self.h - 1)
        if x0 <= x1 and y0 <= y1:
            self.img[y0 : y1 + 1, x0 : x1 + 1] = color

    def polyline(self, xs, ys, color, width=2, clip=None):
        """Draws connected segments by dense sampling (width in pixels)."""
        xs, ys = np.asarray(xs, float), np.asarray(ys, float)
        ok = np.isfinite(xs) & np.isfinite(ys)
        pts_x, pts_y = [], []
        for i in range(len(xs) - 1):
            if not (ok[i] and ok[i + 1]):
                continue
            n = int(max(abs(xs[i + 1] - xs[i]), abs(ys[i + 1] - ys[i]))) + 1
            s = np.linspace(0.0, 1.0, n + 1)
            pts_x.append(xs[i] + s * (xs[i + 1] - xs[i]))
            pts_y.append(ys[i] + s * (ys[i + 1] - ys[i]))
        if not pts_x:
            return
        px = np.concatenate(pts_x)
        py = np.concatenate(pts_y)
        r = width / 2.0
        for dx in np.arange(-r + 0.5, r, 1.0):
            for dy in np.arange(-r + 0.5, r, 1.0):
                x = np.round(px + dx).astype(int)
                y = np.round(py + dy).astype(int)
                m = (x >= 0) & (x < self.w) & (y >= 0) & (y < self.h)
                if clip is not None:
                    cx0, cy0, cx1, cy1 = clip
                    m &= (x >= cx0) & (x <= cx1) & (y >= cy0) & (y <= cy1)
                self.img[y[m], x[m]] = color

    def text(self, x, y, s, color=(0, 0, 0), scale=2, anchor="left"):
        """Draws text with its top at y; anchor left, right or center."""
        width = len(s) * 6 * scale
        if anchor == "right":
            x -= width
        elif anchor == "center":
            x -= width // 2
        x, y = int(x), int(y)
        for i, ch in enumerate(s):
            g = _FONT.get(ch, _FONT.get(ch.lower(), _UNKNOWN))
            big = np.kron(g, np.ones((scale, scale), dtype=bool))
            gx = x + i * 6 * scale
            h, w = big.shape
            x0, y0 = max(gx, 0), max(y, 0)
            x1, y1 = min(gx + w, self.w), min(y + h, self.h)
            if x0 >= x1 or y0 >= y1:
                continue
            sub = big[y0 - y : y1 - y, x0 - gx : x1 - gx]
            region = self.img[y0:y1, x0:x1]
            region[sub] = color


def nice_ticks(lo, hi, n=6):
    if not np.isfinite(lo) or not np.isfinite(hi):
        return np.array([0.0])
    if hi <= lo:
        lo, hi = lo - 0.5, hi + 0.5
    raw = (hi - lo) / max(n - 1, 1)
    mag = 10.0 ** np.floor(np.log10(raw))
    step = min((m * mag for m in (1, 2, 2.5, 5, 10) if m * mag >= raw), default=10 * mag)
    start = np.ceil(lo / step - 1e-9) * step
    ticks = np.arange(start, hi + step * 1e-9, step)
    return ticks


def fmt(v, step):
    if v == 0 or abs(v) < step * 1e-6:
        return "0"
    a = abs(v)
    if a >= 1e5 or a < 1e-3:
        return "%.3g" % v
    decimals = max(0, int(-np.floor(np.log10(step) + 1e-9)))
    return "%.*f" % (min(decimals, 6), v)


def read_csv(path):
    with open(path) as f:
        header = f.readline().strip().split(",")
        rows = [line.strip().split(",") for line in f if line.strip()]
    if not rows:
        raise SystemExit(f"{path}: no data rows")
    data = np.array([[float(x) for x in r] for r in rows])
    return header, data


def select(header, pattern):
    cols = []
    for p in pattern.split(","):
        p = p.strip()
        hits = [h for h in header if fnmatch.fnmatchcase(h, p)]
        if not hits:
            raise SystemExit(f"no column matches '{p}' (columns: {', '.join(header)})")
        cols += [h for h in hits if h not in cols]
    return cols


def plot(header, data, panels, xname, out, title, width=1000, panel_height=300):
    xi = header.index(xname)
    x = data[:, xi]
    margin_l, margin_r, margin_t, margin_b, gap = 120, 30, 50, 60, 40
    h = margin_t + len(panels) * panel_height + (len(panels) - 1) * gap + margin_b
    cv = Canvas(width, h)
    cv.text(width // 2, 12, title, scale=2, anchor="center")
    for p, cols in enumerate(panels):
        top = margin_t + p * (panel_height + gap)
        x0, x1 = margin_l, width - margin_r
        y0, y1 = top, top + panel_height
        ys = np.column_stack([data[:, header.index(c)] for c in cols])
        finite = ys[np.isfinite(ys)]
        lo, hi = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
        if hi - lo < 1e-300 or hi - lo < 1e-12 * max(abs(lo), abs(hi)):
            pad = max(abs(lo), 1.0) * 0.05
            lo, hi = lo - pad, hi + pad
        else:
            pad = 0.06 * (hi - lo)
            lo, hi = lo - pad, hi + pad
        xl, xh = float(np.min(x)), float(np.max(x))
        if xh <= xl:
            xh = xl + 1.0
        sx = lambda v: x0 + (v - xl) / (xh - xl) * (x1 - x0)
        sy = lambda v: y1 - (v - lo) / (hi - lo) * (y1 - y0)
        yt = nice_ticks(lo, hi)
        ystep = yt[1] - yt[0] if len(yt) > 1 else 1.0
        for t in yt:
            if lo <= t <= hi:
                cv.rect(x0, sy(t), x1, sy(t), (225, 225, 225))
                cv.text(x0 - 8, sy(t) - 7, fmt(t, ystep), scale=2, anchor="right")
        xt = nice_ticks(xl, xh)
        xstep = xt[1] - xt[0] if len(xt) > 1 else 1.0
        for t in xt:
            if xl <= t <= xh:
                cv.rect(sx(t), y0, sx(t), y1, (225, 225, 225))
                cv.text(sx(t), y1 + 8, fmt(t, xstep), scale=2, anchor="center")
        for k, c in enumerate(cols):
            cv.polyline(sx(x), sy(ys[:, k]), COLORS[k % len(COLORS)], width=2, clip=(x0, y0, x1, y1))
        cv.rect(x0, y0, x1, y0, (0, 0, 0))
        cv.rect(x0, y1, x1, y1, (0, 0, 0))
        cv.rect(x0, y0, x0, y1, (0, 0, 0))
        cv.rect(x1, y0, x1, y1, (0, 0, 0))
        # Legend, top right inside the panel.
        lw = max(len(c) for c in cols) * 12 + 50
        lx, ly = x1 - lw - 8, y0 + 8
        cv.rect(lx, ly, x1 - 8, ly + 20 * len(cols) + 6, (250, 250, 250))
        for k, c in enumerate(cols):
            yy = ly + 6 + 20 * k
            cv.rect(lx + 6, yy + 6, lx + 36, yy + 8, COLORS[k % len(COLORS)])
            cv.text(lx + 44, yy, c, scale=2)
    cv.text(width // 2, h - 28, xname + " [s]" if xname == "t" else xname, scale=2, anchor="center")
    write_png(out, cv.img)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("csv")
    ap.add_argument("-o", "--output", help="PNG file (default: the CSV name with .png)")
    ap.add_argument("-c", "--columns", action="append", help="one panel: comma-separated column names or patterns (repeatable)")
    ap.add_argument("--x", default=None, help="x column (default: the first, t)")
    ap.add_argument("--title", default=None)
    ap.add_argument("--width", type=int, default=1000)
    a = ap.parse_args(argv)
    header, data = read_csv(a.csv)
    xname = a.x or header[0]
    if xname not in header:
        raise SystemExit(f"no column '{xname}'")
    panels = [select(header, c) for c in a.columns] if a.columns else [[h] for h in header if h != xname]
    out = a.output or (a.csv[:-4] if a.csv.endswith(".csv") else a.csv) + ".png"
    plot(header, data, panels, xname, out, a.title or a.csv.split("/")[-1], width=a.width)
    print(f"wrote {out}")


if __name__ == "__main__":
    sys.exit(main())
