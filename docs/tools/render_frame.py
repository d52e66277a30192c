"""Renders one frame of a fleetlab recording as an SVG, seen from above: the
scenario's obstacles, every vehicle at its true position, and the depth cloud of
that moment taken to the world frame (coloured by height). The frame is the one of
the cloud with the most returns. Reads the file with the `mcap` package.

usage: render_frame.py RECORD.MCAP SCENARIO.TOML CLOUD_SERVICE OUT.SVG
e.g.   render_frame.py runs/qf/record.mcap runs/qf/scenario.resolved.toml \\
           fleetlab/vehicle/leader/depth_cloud docs/img/record-frame.svg
"""

import math
import pathlib
import sys
import tomllib

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "tests" / "scripts"))
from check_record import fullest, in_world, read  # noqa: E402

SCALE = 24  # px per m
MARGIN = 30


def colour(z, top):
    """Blue (floor) to red (`top` and above)."""
    f = max(0.0, min(1.0, z / top))
    return f"rgb({int(255 * f)},{int(80 + 100 * (1 - abs(2 * f - 1)))},{int(255 * (1 - f))})"


def main():
    record, scenario_path, cloud_service, out = sys.argv[1:5]
    with open(scenario_path, "rb") as f:
        scenario = tomllib.load(f)
    bounds = scenario["world"]["bounds"]
    (x0, y0, _), (x1, y1, z1) = bounds["min"], bounds["max"]
    width = (x1 - x0) * SCALE + 2 * MARGIN
    height = (y1 - y0) * SCALE + 2 * MARGIN

    def px(x, y):
        # x to the right, y up.
        return MARGIN + (x - x0) * SCALE, MARGIN + (y1 - y) * SCALE

    _, clouds, truths = read(record, cloud_service)
    message, head, points = fullest(clouds)
    stamp = head[3]
    svg = [
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{width:.0f}" height="{height:.0f}" '
        f'font-family="sans-serif" font-size="12">',
        f'<rect width="{width:.0f}" height="{height:.0f}" fill="white"/>',
    ]
    ax, ay = px(x0, y1)
    bx, by = px(x1, y0)
    svg.append(f'<rect x="{ax}" y="{ay}" width="{bx - ax}" height="{by - ay}" fill="none" stroke="#999"/>')
    for o in scenario["world"].get("obstacles", []):
        style = 'fill="#bbb" stroke="#555"'
        if o["kind"] == "cylinder":
            cx, cy = px(*o["base"])
            svg.append(f'<circle cx="{cx}" cy="{cy}" r="{o["radius"] * SCALE}" {style}/>')
        elif o["kind"] == "sphere":
            cx, cy = px(*o["center"][:2])
            svg.append(f'<circle cx="{cx}" cy="{cy}" r="{o["radius"] * SCALE}" {style}/>')
        elif o["kind"] == "wall":
            (ax, ay), (bx, by) = px(*o["from"]), px(*o["to"])
            t = o.get("thickness", 0.1) * SCALE
            svg.append(f'<line x1="{ax}" y1="{ay}" x2="{bx}" y2="{by}" stroke="#555" stroke-width="{t}"/>')
        elif o["kind"] == "box":
            (cx, cy, _), (sx, sy, _) = o["center"], o["size"]
            yaw = o.get("yaw_deg", 0.0)
            x, y = px(cx, cy)
            svg.append(
                f'<rect x="{-sx * SCALE / 2}" y="{-sy * SCALE / 2}" width="{sx * SCALE}" '
                f'height="{sy * SCALE}" transform="translate({x},{y}) rotate({-yaw})" {style}/>'
            )
    for point in points[::6]:
        x, y, z = in_world(head, point)
        cx, cy = px(x, y)
        svg.append(f'<circle cx="{cx:.1f}" cy="{cy:.1f}" r="0.9" fill="{colour(z, z1 / 2)}"/>')
    for name, (x, y, z) in sorted(truths.get(stamp, {}).items()):
        cx, cy = px(x, y)
        svg.append(f'<circle cx="{cx}" cy="{cy}" r="6" fill="black"/>')
        svg.append(f'<text x="{cx + 8}" y="{cy - 8}">{name} ({z:.1f} m)</text>')
    svg.append(
        f'<text x="{MARGIN}" y="{MARGIN - 10}">{scenario["name"]}, t = {stamp * 1e-9:.2f} s: '
        f'{len(points)} returns of {cloud_service} in the world frame (colour: height), '
        f"the fleet at its true positions, seen from above</text>"
    )
    svg.append("</svg>")
    pathlib.Path(out).write_text("\n".join(svg) + "\n")


main()
