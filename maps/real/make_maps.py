#!/usr/bin/env python3
"""Writes the bundled real-format maps (deterministic; standard library only).

    python3 maps/real/make_maps.py        # from the repository root; rewrites maps/real/

- warehouse.yaml + warehouse.pgm: a ROS map_server map (0.05 m cells, 10 x 6 m): outer walls,
  shelf rows, a doorway, an unknown (grey) region behind the wall, a few noise pixels.
- warehouse_png.yaml + warehouse.png: the same picture as an 8-bit grey PNG with alpha 255, read
  in `scale` mode (map_server averages alpha into the grey in `trinary` mode).
- maze.map + maze.map.scen: a MovingAI octile map (64 x 64) and its scenarios, whose optimal
  lengths come from the Dijkstra below (8-connected, diagonal sqrt 2, no corner cutting): an
  implementation independent of rrtrace's grid A*, which the tests compare against.
"""
import heapq
import math
import os
import random
import struct
import zlib

HERE = os.path.dirname(os.path.abspath(__file__))


def warehouse():
    w, h = 200, 120
    px = [[254] * w for _ in range(h)]  # free (white); rows top first

    def box(x0, y0, x1, y1, v):  # pixel rectangle, rows from the top
        for y in range(max(0, y0), min(h, y1)):
            for x in range(max(0, x0), min(w, x1)):
                px[y][x] = v

    box(0, 0, w, 4, 0)
    box(0, h - 4, w, h, 0)
    box(0, 0, 4, h, 0)
    box(w - 4, 0, w, h, 0)
    # An inner wall with a doorway, behind it an unknown (grey) store room.
    box(150, 0, 154, 70, 0)
    box(150, 86, 154, h, 0)
    box(154, 4, 196, 40, 205)
    # Shelf rows.
    for k in range(4):
        x = 24 + 30 * k
        box(x, 20, x + 8, 52, 0)
        box(x, 68, x + 8, 100, 0)
    rng = random.Random(11)
    for _ in range(40):  # sensor noise: isolated occupied pixels in the open floor
        x, y = rng.randrange(8, 145), rng.randrange(8, 112)
        if px[y][x] == 254 and not (100 <= y <= 110):
            px[y][x] = 0
    return w, h, px


def write_pgm(path, w, h, px):
    with open(path, "wb") as f:
        f.write(b"P5\n# rrtrace bundled map: warehouse\n%d %d\n255\n" % (w, h))
        f.write(bytes(v for row in px for v in row))


def write_png(path, w, h, px):
    raw = b"".join(b"\x00" + bytes(v for p in row for v in (p, 255)) for row in px)

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    ihdr = struct.pack(">IIBBBBB", w, h, 8, 4, 0, 0, 0)  # 8-bit grey + alpha
    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b""))


YAML = """# rrtrace bundled map: a small warehouse (made for rrtrace; licence in LICENSE.md)
image: {image}
resolution: 0.05
origin: [-1.0, -0.5, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
mode: {mode}
"""


def maze():
    w = h = 64
    rng = random.Random(7)
    g = [["."] * w for _ in range(h)]
    for x in range(w):
        g[0][x] = g[h - 1][x] = "@"
    for y in range(h):
        g[y][0] = g[y][w - 1] = "@"
    # Walls with gaps, and clumps of trees.
    for k in range(1, 6):
        y = 10 * k + 1
        gaps = {rng.randrange(2, w - 6) for _ in range(2)}
        for x in range(1, w - 1):
            if not any(gx <= x < gx + 4 for gx in gaps):
                g[y][x] = "@"
    for _ in range(30):
        cx, cy, r = rng.randrange(3, w - 3), rng.randrange(3, h - 3), rng.randrange(1, 3)
        for y in range(cy - r, cy + r + 1):
            for x in range(cx - r, cx + r + 1):
                if 0 < x < w - 1 and 0 < y < h - 1 and (x - cx) ** 2 + (y - cy) ** 2 <= r * r:
                    g[y][x] = "T"
    return w, h, g


def dijkstra(g, w, h, s):
    free = lambda x, y: 0 <= x < w and 0 <= y < h and g[y][x] in ".GS"
    dist = {s: 0.0}
    pq = [(0.0, s)]
    while pq:
        d, (x, y) = heapq.heappop(pq)
        if d > dist[(x, y)]:
            continue
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                if dx == 0 and dy == 0:
                    continue
                nx, ny = x + dx, y + dy
                if not free(nx, ny):
                    continue
                if dx and dy and not (free(x + dx, y) and free(x, y + dy)):
                    continue  # no corner cutting
                nd = d + (math.sqrt(2) if dx and dy else 1.0)
                if nd < dist.get((nx, ny), math.inf):
                    dist[(nx, ny)] = nd
                    heapq.heappush(pq, (nd, (nx, ny)))
    return dist


def main():
    w, h, px = warehouse()
    write_pgm(os.path.join(HERE, "warehouse.pgm"), w, h, px)
    write_png(os.path.join(HERE, "warehouse.png"), w, h, px)
    with open(os.path.join(HERE, "warehouse.yaml"), "w") as f:
        f.write(YAML.format(image="warehouse.pgm", mode="trinary"))
    with open(os.path.join(HERE, "warehouse_png.yaml"), "w") as f:
        # scale: map_server leaves alpha out of the average (in trinary mode it averages it in).
        f.write(YAML.format(image="warehouse.png", mode="scale"))

    w, h, g = maze()
    with open(os.path.join(HERE, "maze.map"), "w") as f:
        f.write("type octile\nheight %d\nwidth %d\nmap\n" % (h, w))
        for row in g:
            f.write("".join(row) + "\n")
    rng = random.Random(3)
    free_cells = [(x, y) for y in range(h) for x in range(w) if g[y][x] == "."]
    rows = []
    while len(rows) < 24:
        s, t = rng.choice(free_cells), rng.choice(free_cells)
        d = dijkstra(g, w, h, s).get(t)
        if d is None or d == 0.0:
            continue
        rows.append((int(d // 4), s, t, d))
    rows.sort(key=lambda r: (r[0], r[3]))
    with open(os.path.join(HERE, "maze.map.scen"), "w") as f:
        f.write("version 1\n")
        for bucket, s, t, d in rows:
            f.write("%d\tmaze.map\t%d\t%d\t%d\t%d\t%d\t%d\t%.8f\n" % (bucket, w, h, s[0], s[1], t[0], t[1], d))


if __name__ == "__main__":
    main()
