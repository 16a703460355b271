#!/usr/bin/env python3
"""Reads a tandem recording with the `mcap` package (an MCAP reader independent of tandem's)
and checks it the way a visualiser would see it:

- every message of every channel validates against its channel's JSON Schema (`jsonschema`);
- the derived channels exist with their well-known schemas: /tf (foxglove.FrameTransforms),
  /joint_states (sensor_msgs/msg/JointState), /robot_description (std_msgs/msg/String);
- the robot description is a URDF whose every link but `world` is a child frame on /tf, and
  /tf names no frame the URDF lacks;
- every --frame FRAME given is on /tf.

Prints a JSON report on stdout (per topic: schema, messages; per /tf child frame: parent,
samples, distinct poses; the URDF's links and joints; the /joint_states names) and exits 1 with
the reasons on stderr if a check fails.

usage: validate_mcap.py FILE.mcap [--frame FRAME ...]
"""

import argparse
import json
import sys
import xml.etree.ElementTree as ET

import jsonschema
from mcap.reader import make_reader

DERIVED = {
    "/tf": "foxglove.FrameTransforms",
    "/joint_states": "sensor_msgs/msg/JointState",
    "/robot_description": "std_msgs/msg/String",
}


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("file")
    ap.add_argument("--frame", action="append", default=[])
    args = ap.parse_args()

    errors = []
    validators = {}
    topics = {}
    frames = {}
    joint_names = set()
    urdf = None
    with open(args.file, "rb") as f:
        reader = make_reader(f)
        for schema, channel, message in reader.iter_messages():
            t = topics.setdefault(
                channel.topic,
                {"schema": schema.name if schema else None, "messages": 0, "invalid": 0},
            )
            t["messages"] += 1
            if schema is None or schema.encoding != "jsonschema":
                errors.append(f"{channel.topic}: no JSON schema")
                continue
            if channel.message_encoding != "json":
                errors.append(f"{channel.topic}: message encoding {channel.message_encoding}")
                continue
            v = validators.get(schema.id)
            if v is None:
                s = json.loads(schema.data)
                cls = jsonschema.validators.validator_for(s)
                cls.check_schema(s)
                v = validators[schema.id] = cls(s)
            try:
                msg = json.loads(message.data)
            except ValueError as e:
                errors.append(f"{channel.topic}: not JSON: {e}")
                continue
            problems = list(v.iter_errors(msg))
            if problems:
                t["invalid"] += 1
                if t["invalid"] <= 3:
                    errors.append(f"{channel.topic} @ {message.log_time}: {problems[0].message}")
                continue
            if channel.topic == "/tf":
                for tr in msg["transforms"]:
                    fr = frames.setdefault(
                        tr["child_frame_id"],
                        {"parent": tr["parent_frame_id"], "samples": 0, "poses": set()},
                    )
                    fr["samples"] += 1
                    p = tr["translation"]
                    r = tr["rotation"]
                    fr["poses"].add(
                        tuple(round(x, 6) for x in (p["x"], p["y"], p["z"], r["x"], r["y"], r["z"], r["w"]))
                    )
            elif channel.topic == "/joint_states":
                joint_names.update(msg["name"])
                if len(msg["name"]) != len(msg["position"]):
                    errors.append("/joint_states: names and positions differ in length")
            elif channel.topic == "/robot_description":
                urdf = msg["data"]

    for topic, schema in DERIVED.items():
        got = topics.get(topic)
        if got is None:
            errors.append(f"{topic}: missing")
        elif got["schema"] != schema:
            errors.append(f"{topic}: schema {got['schema']}, expected {schema}")
        elif got["messages"] == 0:
            errors.append(f"{topic}: no messages")

    links, joints = [], []
    if urdf is not None:
        try:
            root = ET.fromstring(urdf)
            links = [l.get("name") for l in root.findall("link")]
            joints = [j.get("name") for j in root.findall("joint")]
        except ET.ParseError as e:
            errors.append(f"/robot_description: not XML: {e}")
        for l in links:
            if l != "world" and l not in frames:
                errors.append(f"URDF link {l} has no transform on /tf")
        for c in frames:
            if c not in links:
                errors.append(f"/tf frame {c} is not a URDF link")
    for fr in args.frame:
        if fr not in frames:
            errors.append(f"frame {fr} is not on /tf")

    report = {
        "topics": topics,
        "messages": sum(t["messages"] for t in topics.values()),
        "frames": {
            k: {"parent": v["parent"], "samples": v["samples"], "distinct": len(v["poses"])}
            for k, v in frames.items()
        },
        "urdf_links": links,
        "urdf_joints": joints,
        "joint_names": sorted(joint_names),
        "errors": errors,
    }
    json.dump(report, sys.stdout, indent=1)
    print()
    for e in errors:
        print(e, file=sys.stderr)
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
