#!/usr/bin/env python3
"""Writes host/examples/field.geojson, the example field of host/FORMATS.md ("Targets from
GeoJSON"), and prints the scenario lines that use it.

The field is made up (no real parcel of land): a 4-sided plot of about 3.8 ha, a pond
(a 24-gon of 18 m radius) cut out of it as a hole, a second, separate strip (a MultiPolygon
with the plot), and three single trees as Point targets. The vertices are placed in metres
east/north of the reference point and converted to longitude/latitude with the WGS84 radii of
curvature at the reference (meridional M, prime vertical N) and rounded to 1e-9 degrees
(0.1 mm): a first-order conversion, off by a few millimetres over these few hundred metres.
The reader converts back with the exact ECEF/NED formulas, so the field's shape in the model
frame is the one written here to that accuracy.

Run from the repository root:  python3 host/examples/make_field.py
"""
import json
import math
import os

LAT0, LON0, ALT0 = 52.0, 5.0, 0.0  # reference point ([reference] in field.toml)
A, F = 6378137.0, 1 / 298.257223563
E2 = F * (2 - F)


def lonlat(east, north):
    """Longitude, latitude (degrees) of a point `east`, `north` metres from the reference."""
    p = math.radians(LAT0)
    w = math.sqrt(1 - E2 * math.sin(p) ** 2)
    m = A * (1 - E2) / w**3  # meridional radius of curvature
    n = A / w  # prime-vertical radius of curvature
    lat = LAT0 + math.degrees(north / (m + ALT0))
    lon = LON0 + math.degrees(east / ((n + ALT0) * math.cos(p)))
    return [round(lon, 9), round(lat, 9)]


def ring(pts):
    r = [lonlat(e, n) for e, n in pts]
    return r + [r[0]]


# The plot: x east, y north, m (counter-clockwise, as RFC 7946 asks of outer rings).
plot = [(20.0, 30.0), (250.0, 45.0), (235.0, 210.0), (5.0, 190.0)]
# The pond, a hole (clockwise).
pond = [
    (140.0 + 18.0 * math.cos(-2 * math.pi * k / 24), 120.0 + 18.0 * math.sin(-2 * math.pi * k / 24))
    for k in range(24)
]
# A strip along the plot's south side.
strip = [(20.0, 0.0), (250.0, 10.0), (249.0, 25.0), (19.0, 15.0)]
trees = [(-20.0, 100.0), (-25.0, 140.0), (-18.0, 180.0)]

field = {
    "type": "FeatureCollection",
    "features": [
        {
            "type": "Feature",
            "properties": {"name": "plot with pond, and the south strip"},
            "geometry": {
                "type": "MultiPolygon",
                "coordinates": [[ring(plot), ring(pond)], [ring(strip)]],
            },
        },
        {
            "type": "Feature",
            "properties": {"name": "trees"},
            "geometry": {"type": "MultiPoint", "coordinates": [lonlat(e, n) for e, n in trees]},
        },
    ],
}

out = os.path.join(os.path.dirname(os.path.abspath(__file__)), "field.geojson")
with open(out, "w") as f:
    json.dump(field, f, separators=(",", ":"))
    f.write("\n")
print(f"wrote {out}")
