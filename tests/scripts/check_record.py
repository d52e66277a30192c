"""Reads a fleetlab recording with the `mcap` package (an independent reader) and
prints, as JSON: every channel (encoding, schema, message count), and one depth
cloud checked against the world: each of its returns, taken to the world frame by
the sensor pose it was sent with, must lie on a surface of the scenario (an
obstacle or the floor) or on another vehicle (its recorded true position).

usage: check_record.py RECORD.MCAP SCENARIO.TOML CLOUD_SERVICE
"""

import json
import math
import struct
import sys
import tomllib

from mcap.reader import make_reader

# CloudHeader (ipc-schema): Header (source u64, seq u64, incarnation u32 + 4 pad,
# stamp_ns u64), Pose (position 3 f64, orientation w x y z f64), width, height u32.
CLOUD_HEADER = struct.Struct("<QQI4xQ3d4dII")
POINT = struct.Struct("<4f")
# TruthState: Header, then Pose.
TRUTH = struct.Struct("<QQI4xQ3d")


def rotate(q, v):
    w, x, y, z = q
    # v + 2 w (u × v) + 2 u × (u × v), u = (x, y, z)
    ux = (y * v[2] - z * v[1], z * v[0] - x * v[2], x * v[1] - y * v[0])
    uux = (y * ux[2] - z * ux[1], z * ux[0] - x * ux[2], x * ux[1] - y * ux[0])
    return tuple(v[i] + 2 * w * ux[i] + 2 * uux[i] for i in range(3))


def box_distance(d, half):
    q = [abs(d[i]) - half[i] for i in range(len(d))]
    outside = math.sqrt(sum(max(c, 0.0) ** 2 for c in q))
    return outside + min(max(q), 0.0)


def surface_distance(p, obstacle):
    kind = obstacle["kind"]
    if kind == "box":
        c, s = obstacle["center"], obstacle["size"]
        yaw = math.radians(obstacle.get("yaw_deg", 0.0))
        dx, dy = p[0] - c[0], p[1] - c[1]
        local = (
            math.cos(yaw) * dx + math.sin(yaw) * dy,
            -math.sin(yaw) * dx + math.cos(yaw) * dy,
            p[2] - c[2],
        )
        return abs(box_distance(local, [x / 2 for x in s]))
    if kind == "cylinder":
        (x, y), r, h = obstacle["base"], obstacle["radius"], obstacle["height"]
        radial = math.hypot(p[0] - x, p[1] - y)
        return abs(box_distance((radial, p[2] - h / 2), (r, h / 2)))
    if kind == "wall":
        (x0, y0), (x1, y1) = obstacle["from"], obstacle["to"]
        h, t = obstacle["height"], obstacle.get("thickness", 0.1)
        yaw = math.atan2(y1 - y0, x1 - x0)
        box = {
            "kind": "box",
            "center": [(x0 + x1) / 2, (y0 + y1) / 2, h / 2],
            "size": [math.hypot(x1 - x0, y1 - y0), t, h],
            "yaw_deg": math.degrees(yaw),
        }
        return surface_distance(p, box)
    if kind == "sphere":
        return abs(math.dist(p, obstacle["center"]) - obstacle["radius"])
    raise ValueError(kind)


def read(record, cloud_service):
    """The channels (topic → encoding, schema, count), the clouds of
    `cloud_service` and, per stamp, each vehicle's true position."""
    channels = {}
    clouds = []
    truths = {}
    with open(record, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        counts = summary.statistics.channel_message_counts
        for cid, channel in summary.channels.items():
            schema = summary.schemas.get(channel.schema_id)
            channels[channel.topic] = {
                "encoding": channel.message_encoding,
                "schema": schema.name if schema else None,
                "count": counts.get(cid, 0),
            }
        for _, channel, message in reader.iter_messages():
            if channel.topic == cloud_service:
                clouds.append(message)
            elif channel.topic.startswith("fleetlab/world/truth/"):
                vehicle = channel.topic.rsplit("/", 1)[1]
                stamp = TRUTH.unpack_from(message.data)[3]
                truths.setdefault(stamp, {})[vehicle] = TRUTH.unpack_from(message.data)[4:7]
    return channels, clouds, truths


def returns(message):
    """A recorded cloud's header fields and its returns (non-NaN points)."""
    data = message.data
    head = CLOUD_HEADER.unpack_from(data)
    points = [
        POINT.unpack_from(data, CLOUD_HEADER.size + i * POINT.size)
        for i in range((len(data) - CLOUD_HEADER.size) // POINT.size)
    ]
    return head, [p for p in points if not math.isnan(p[0])]


def in_world(head, point):
    """A cloud point in the world frame, by the sensor pose the cloud was sent with."""
    position, orientation = head[4:7], head[7:11]
    r = rotate(orientation, point[:3])
    return tuple(position[i] + r[i] for i in range(3))


def fullest(clouds):
    """The cloud with the most returns: (message, header, returns)."""
    message = max(clouds, key=lambda m: len(returns(m)[1]))
    return (message, *returns(message))


def main():
    record, scenario_path, cloud_service = sys.argv[1:4]
    with open(scenario_path, "rb") as f:
        scenario = tomllib.load(f)
    obstacles = scenario.get("world", {}).get("obstacles", [])
    channels, clouds, truths = read(record, cloud_service)
    message, head, points = fullest(clouds)
    stamp = head[3]
    vehicles = truths.get(stamp, {})
    worst = 0.0
    for point in points:
        p = in_world(head, point)
        d = min([abs(p[2])] + [surface_distance(p, o) for o in obstacles])
        # A return on another vehicle: within its bounding sphere.
        near_vehicle = min((math.dist(p, v) for v in vehicles.values()), default=math.inf)
        if near_vehicle < 0.5:
            d = 0.0
        worst = max(worst, d)
    print(
        json.dumps(
            {
                "channels": channels,
                "cloud": {
                    "stamp_ns": stamp,
                    "log_time_ns": message.log_time,
                    "points": (len(message.data) - CLOUD_HEADER.size) // POINT.size,
                    "returns": len(points),
                    "max_surface_distance_m": worst,
                },
            }
        )
    )


if __name__ == "__main__":
    main()
