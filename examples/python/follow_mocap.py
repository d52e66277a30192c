#!/usr/bin/env python3
"""Follows a running lab's drones from motion capture and prints their poses.

    eval "$(target/debug/lab env RUN_DIR)"
    python3 examples/python/follow_mocap.py [--count N] [--body NAME ...]

Needs the `iceoryx2` package at the Rust crate's version (`pip install
'iceoryx2==0.10.*'`). The script joins the run's iceoryx2 namespace with the run's
own configuration (`RUN_DIR/iceoryx2.toml`: its prefix and root path), opens each
drone's `fleetlab/mocap/<body>` service with the schema version required, and
sleeps on the paired event service, which the world notifies after each send.

It only ever *opens* services: one created here would get this client's QoS,
smaller than the lab's (`ipc-schema/src/services.rs`), and the lab's processes
could not open it. Opening asks for no QoS, so it accepts the lab's; iceoryx2
refuses the open if `MocapPose`'s type name or size differ from the service's.
"""

import argparse
import ctypes
import json
import math
import os
import pathlib
import sys
import time

import iceoryx2 as iox2

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "ipc-schema" / "bindings"))
import fleetlab_types as fl  # noqa: E402


def parse_args():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--run-dir",
        default=os.environ.get("FLEETLAB_RUN_DIR"),
        help="the run directory (default: $FLEETLAB_RUN_DIR, from `lab env`)",
    )
    parser.add_argument(
        "--body", action="append", help="a body to follow (default: every drone)"
    )
    parser.add_argument(
        "--count", type=int, default=0, help="exit after N poses of each body (0: never)"
    )
    parser.add_argument(
        "--timeout", type=float, default=30.0, help="give up after this many seconds"
    )
    return parser.parse_args()


def open_mocap(node, body, deadline):
    """The subscriber and the listener of one body's mocap service, once the world
    has created it."""
    name = iox2.ServiceName.new(fl.SERVICES["mocap"]["pattern"].format(body=body))
    schema = iox2.AttributeVerifier.new().require(
        iox2.AttributeKey.new(fl.SCHEMA_ATTRIBUTE), iox2.AttributeValue.new(str(fl.SCHEMA_VERSION))
    )
    while True:
        try:
            service = node.service_builder(name).publish_subscribe(fl.MocapPose).open_with_attributes(schema)
            event = node.service_builder(name).event().open_with_attributes(schema)
            return service.subscriber_builder().create(), event.listener_builder().create()
        except (iox2.PublishSubscribeOpenError, iox2.EventOpenError) as error:
            if "DoesNotExist" not in str(error) or time.monotonic() > deadline:
                raise SystemExit(f"cannot open the mocap service of {body}: {error}")
            node.wait(iox2.Duration.from_millis(50))


def line(pose):
    """One sample as a line: body, sim time, position, yaw, tracked."""
    w, x, y, z = pose.pose.orientation
    yaw = math.degrees(math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)))
    px, py, pz = pose.pose.position
    body = bytes(pose.body.bytes[: pose.body.len]).decode("utf-8", "replace")
    tracked = {1: "tracked", 0: "untracked"}.get(pose.valid, f"invalid({pose.valid})")
    return (
        f"{body} t={pose.header.stamp_ns * 1e-9:.3f}s "
        f"x={px:.3f} y={py:.3f} z={pz:.3f} yaw={yaw:.1f}deg {tracked}"
    )


def main():
    args = parse_args()
    if not args.run_dir:
        raise SystemExit("no run directory: pass --run-dir or eval \"$(lab env RUN_DIR)\"")
    run_dir = pathlib.Path(args.run_dir)
    run = json.loads((run_dir / "run.json").read_text())
    if run["schema_version"] != fl.SCHEMA_VERSION:
        raise SystemExit(
            f"the run speaks schema {run['schema_version']}, these bindings {fl.SCHEMA_VERSION}"
        )
    bodies = args.body or [v["name"] for v in run["vehicles"] if v["aerial"] and v["mocap"]]
    config = iox2.config.from_file(iox2.FilePath.new(run["iceoryx2"]["config"]))
    node = iox2.NodeBuilder.new().config(config).create(iox2.ServiceType.Ipc)
    deadline = time.monotonic() + args.timeout
    waitset = iox2.WaitSetBuilder.new().create(iox2.ServiceType.Ipc)
    followed = {}
    guards = []
    for body in bodies:
        subscriber, listener = open_mocap(node, body, deadline)
        guard = waitset.attach_notification(listener)
        guards.append(guard)
        followed[iox2.WaitSetAttachmentId.from_guard(guard)] = (body, subscriber, listener)
    print(f"following {', '.join(bodies)} in run {run['run_id']}", flush=True)
    seen = {body: 0 for body in bodies}
    pose = fl.MocapPose()
    while not args.count or min(seen.values()) < args.count:
        remaining = deadline - time.monotonic()
        if remaining <= 0:
            raise SystemExit(f"timed out: poses seen {seen}")
        woken, result = waitset.wait_and_process_with_timeout(
            iox2.Duration.from_millis(max(1, int(remaining * 1000)))
        )
        if result in (iox2.WaitSetRunResult.Interrupt, iox2.WaitSetRunResult.TerminationRequest):
            break
        for attachment in woken:
            body, subscriber, listener = followed[attachment]
            listener.try_wait()
            while (sample := subscriber.receive()) is not None:
                ctypes.memmove(ctypes.byref(pose), sample.payload_ptr, ctypes.sizeof(pose))
                sample.delete()
                print(line(pose), flush=True)
                seen[body] += 1


if __name__ == "__main__":
    main()
