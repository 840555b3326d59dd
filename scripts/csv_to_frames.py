#!/usr/bin/env python3
"""Convert a leader-arm joint trace (CSV) into teleopbench's frames JSON-lines format, or synthesise one.

CSV input: a header row `t_s,<joint>[rad],<joint>[rad],...` (time in seconds, one column per joint, each in radians,
the gripper included; `[deg]` columns are converted and a column without a unit is taken as radians), then one row per
sample. Lines starting with '#' are metadata and skipped. Sample times may be uneven; they are kept as recorded.

Output: one JSON object per CSV row (per synthetic frame), e.g.
  {"t_ns": 0, "reset": true, "state": "running", "inputs": {"leader": {"deviceio_joint_state":
   {"device_id": "so101_leader", "sample_time_ns": 0, "joints": [{"name": "shoulder_pan", "position": 0.738025}]}}}}
"reset" is true on the first line only, so a replay starts from a clean graph state.

Examples (the exact commands that made recordings/, see recordings/README.md):
  scripts/csv_to_frames.py recordings/so101_bipu_startled.csv -o recordings/so101_bipu_startled.frames.jsonl
  scripts/csv_to_frames.py --synthetic 10 -o recordings/so101_synthetic_90hz.frames.jsonl

Standard library only, so it runs anywhere python3 does.
"""

import argparse
import csv
import json
import math
import sys

# The SO-101 leader's DOF order and names (IsaacTeleop plugin, so101_new_calib.urdf); used for --synthetic.
SO101_JOINTS = ("shoulder_pan", "shoulder_lift", "elbow_flex", "wrist_flex", "wrist_roll", "gripper")


class ConversionError(Exception):
    pass


def frame(t_ns, first, joints, args):
    """One frames-format line as an ordered dict (dicts keep insertion order, so the key order is stable)."""
    return {
        "t_ns": t_ns,
        "reset": first,
        "state": "running",
        "inputs": {
            args.leaf: {
                args.input: {
                    "device_id": args.device_id,
                    "sample_time_ns": t_ns,
                    "joints": [{"name": name, "position": pos} for name, pos in joints],
                }
            }
        },
    }


def parse_number(text, where):
    try:
        value = float(text)
    except ValueError:
        raise ConversionError(f"{where}: not a number: {text!r}") from None
    # JSON has no NaN or infinity (json.dumps would write the non-standard NaN/Infinity tokens).
    if not math.isfinite(value):
        raise ConversionError(f"{where}: not finite: {text!r}")
    return value


def joint_column(header, path):
    """A joint column's name and the factor taking its values to radians: 'gripper[rad]', 'wrist_flex [deg]'."""
    if "[" not in header:
        return header, 1.0
    name, _, unit = header.partition("[")
    if not unit.endswith("]") or not name.strip():
        raise ConversionError(f"{path}: header column {header!r}: expected NAME[UNIT], as in 'gripper[rad]'")
    unit = unit[:-1].strip()
    if unit == "rad":
        return name.strip(), 1.0
    if unit == "deg":
        return name.strip(), math.pi / 180.0
    raise ConversionError(f"{path}: header column {header!r}: unknown unit {unit!r}; expected rad or deg")


def csv_frames(stream, path, args):
    """Yields frames from a CSV trace, checking it as it goes."""
    rows = csv.reader(line for line in stream if not line.lstrip().startswith("#"))
    header = next(rows, None)
    if header is None:
        raise ConversionError(f"{path}: empty file (no header)")
    header = [h.strip() for h in header]
    if len(header) < 2 or header[0] != args.time_column:
        raise ConversionError(f"{path}: header must be '{args.time_column},<joint>,...', got {','.join(header)!r}")
    names, factors = [], []
    for column in header[1:]:
        name, factor = joint_column(column, path)
        names.append(name)
        factors.append(factor * (args.gripper_scale if name == args.gripper_joint else 1.0))
    if len(set(names)) != len(names):
        raise ConversionError(f"{path}: duplicate joint column in {names}")

    last_t_ns = None
    count = 0
    # Errors name the data row (1 = first row after the header), since skipped '#' lines make file lines differ.
    for row_index, row in enumerate(rows, start=1):
        if not row or all(not cell.strip() for cell in row):
            continue  # tolerate a trailing blank line
        where = f"{path}: data row {row_index}"
        if len(row) != len(header):
            raise ConversionError(f"{where}: {len(row)} fields, header has {len(header)}")
        t_s = parse_number(row[0], where)
        t_ns = round(t_s * 1e9)
        # A replay whose clock stands still or runs backwards would give dt <= 0 to every time-aware node.
        if last_t_ns is not None and t_ns <= last_t_ns:
            raise ConversionError(f"{where}: time {t_s} s is not after the previous row")
        last_t_ns = t_ns
        joints = []
        for name, factor, cell in zip(names, factors, row[1:]):
            value = parse_number(cell, f"{where}, column {name}")
            joints.append((name, value * factor if factor != 1.0 else value))
        yield frame(t_ns, count == 0, joints, args)
        count += 1
    if count == 0:
        raise ConversionError(f"{path}: no data rows")


def synthetic_frames(seconds, args):
    """IsaacTeleop's SO-101 synthetic leader (NVIDIA/IsaacTeleop@eb2cbd57:src/plugins/so101_leader/): frame counter f from 0 at 90 Hz,
    arm joint i: 0.6 sin(2 pi f/90 + 0.5 i) rad; gripper 0.5 (1 + sin(2 pi f/90)) in [0, 1], published in the field
    that carries radians on hardware, and so read as radians."""
    rate = args.synthetic_hz
    n = round(seconds * rate)
    if n <= 0:
        raise ConversionError(f"--synthetic {seconds} at {rate} Hz gives no frames")
    for f in range(n):
        phase = 2.0 * math.pi * f / rate
        joints = [(name, 0.6 * math.sin(phase + 0.5 * i)) for i, name in enumerate(SO101_JOINTS[:5])]
        joints.append((SO101_JOINTS[5], 0.5 * (1.0 + math.sin(phase))))
        yield frame(round(f * 1e9 / rate), f == 0, joints, args)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    source = parser.add_mutually_exclusive_group(required=True)
    source.add_argument("csv", nargs="?", help="input CSV ('-' for stdin)")
    source.add_argument("--synthetic", type=float, metavar="SECONDS",
                        help="write the upstream synthetic SO-101 leader for SECONDS instead of reading a CSV")
    parser.add_argument("-o", "--out", default="-", help="output .frames.jsonl ('-', the default, for stdout)")
    parser.add_argument("--leaf", default="leader", help="graph leaf (source node) name [leader]")
    parser.add_argument("--input", default="deviceio_joint_state",
                        help="input of that leaf the frame goes to [deviceio_joint_state]")
    parser.add_argument("--device-id", default="so101_leader", help="device_id in each frame [so101_leader]")
    parser.add_argument("--gripper-joint", default="gripper", help="the column --gripper-scale applies to [gripper]")
    parser.add_argument("--gripper-scale", type=float, default=1.0,
                        help="multiplies the gripper column (CSV input only), for a file whose gripper is not in "
                             "radians [1]")
    parser.add_argument("--time-column", default="t_s", help="name of the time column, in seconds [t_s]")
    parser.add_argument("--synthetic-hz", type=float, default=90.0, help="frame rate of --synthetic [90]")
    args = parser.parse_args(argv)

    if args.synthetic is None and args.csv is None:
        parser.error("give a CSV path or --synthetic SECONDS")
    if not math.isfinite(args.gripper_scale):
        parser.error("--gripper-scale must be finite")
    if not (args.synthetic_hz > 0 and math.isfinite(args.synthetic_hz)):
        parser.error("--synthetic-hz must be a positive number")

    # Write to a list first: a conversion error must not leave a half-written output file behind.
    try:
        if args.synthetic is not None:
            frames = list(synthetic_frames(args.synthetic, args))
        elif args.csv == "-":
            frames = list(csv_frames(sys.stdin, "<stdin>", args))
        else:
            with open(args.csv, newline="", encoding="utf-8") as stream:
                frames = list(csv_frames(stream, args.csv, args))
    except (ConversionError, OSError) as error:
        print(f"csv_to_frames: {error}", file=sys.stderr)
        return 1

    # json.dumps writes floats with repr(): the shortest text that reads back as the same double.
    text = "".join(json.dumps(f, allow_nan=False) + "\n" for f in frames)
    if args.out == "-":
        sys.stdout.write(text)
    else:
        with open(args.out, "w", encoding="utf-8", newline="\n") as out:
            out.write(text)
        print(f"csv_to_frames: wrote {len(frames)} frames to {args.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
