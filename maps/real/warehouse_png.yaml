# rrtrace bundled map: a small warehouse (made for rrtrace; licence in LICENSE.md)
image: warehouse.png
resolution: 0.05
origin: [-1.0, -0.5, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
mode: scale
