"""Mutation fuzz loop for `mfrt convert` through the binary (no instrumentation needed): takes
the seeds of tests/fuzz/corpus/convert (the libFuzzer harness's format: byte 0 even = NIfTI,
odd = raw with its layout in bytes 1..6), mutates them (byte flips, interesting values in the
NIfTI header fields, truncation, extension, gzip), and runs the converter with --max-memory
256M. Exit 0 or 1 (a located error) is expected; exit 2 (internal error), a signal or a
timeout is a finding, saved under --findings.

  python3 tests/fuzz/convert_cli_fuzz.py --binary build/tools/mfrt --seconds 600
"""
import argparse
import gzip
import json
import os
import random
import struct
import subprocess
import sys
import tempfile
import time

TYPES = ["int8", "uint8", "int16", "uint16", "int32", "uint32", "float32", "float64"]
# NIfTI-1 header fields worth aiming at: (offset, struct format).
FIELDS = [(0, "i"), (40, "h"), (42, "h"), (44, "h"), (46, "h"), (48, "h"), (70, "h"), (72, "h"),
          (76, "f"), (80, "f"), (84, "f"), (88, "f"), (108, "f"), (112, "f"), (116, "f"),
          (252, "h"), (254, "h"), (256, "f"), (260, "f"), (264, "f"), (280, "f"), (300, "f"),
          (344, "4s")]
INTERESTING = [0, 1, -1, 2, 3, 7, 255, 256, 348, 352, 540, 32767, -32768, 2 ** 31 - 1, -2 ** 31,
               float("nan"), float("inf"), -float("inf"), 1e38, -0.0, 1e-45, 0.5, -2.0]


def mutate(rng, data):
    b = bytearray(data)
    for _ in range(rng.randrange(1, 5)):
        r = rng.random()
        if r < 0.35 and len(b) > 1:
            i = rng.randrange(1, len(b))
            b[i] = rng.randrange(256)
        elif r < 0.65 and b[0] % 2 == 0 and len(b) > 349:
            off, fmt = rng.choice(FIELDS)
            v = rng.choice(INTERESTING)
            try:
                if fmt == "4s":
                    struct.pack_into(fmt, b, 1 + off, rng.choice([b"n+1\0", b"ni1\0", b"n+2\0", b"xxxx"]))
                elif fmt in "ih":
                    struct.pack_into("<" + fmt, b, 1 + off, int(v) if v == v and abs(v) != float("inf") else 0)
                else:
                    struct.pack_into("<" + fmt, b, 1 + off, float(v))
            except struct.error:
                pass
        elif r < 0.8:
            del b[rng.randrange(1, len(b) + 1):]
        elif r < 0.9:
            b += bytes(rng.randrange(256) for _ in range(rng.randrange(1, 64)))
        else:
            b[0] = rng.randrange(256)
    return bytes(b)


def run_case(binary, folder, data, rng):
    out = os.path.join(folder, "out.vdb")
    if data[0] % 2 == 0:
        gz = rng.random() < 0.2
        path = os.path.join(folder, "in.nii.gz" if gz else "in.nii")
        with open(path, "wb") as f:
            f.write(gzip.compress(data[1:]) if gz else data[1:])
        args = [binary, "convert", "-q", "--max-memory", "256M", "-o", out, "d=" + path]
        if data[0] & 2:
            args.append("--float")
    else:
        if len(data) < 7:
            return 1
        path = os.path.join(folder, "in.raw")
        with open(path, "wb") as f:
            f.write(data[7:])
        dims = f"{1 + (data[1] & 15)}x{1 + (data[1] >> 4)}x{1 + (data[2] & 15)}"
        args = [binary, "convert", "-q", "--max-memory", "256M", "--dims", dims,
                "--type", TYPES[(data[2] >> 4) % 8], "--endian", "big" if data[3] & 1 else "little",
                "--header-bytes", str(data[3] >> 4), "--background", str(data[6] - 128),
                "-o", out, "d=" + path]
        if data[4]:
            args += ["--spacing", str(256.0 / data[4])]
        if data[5] & 1:
            args.append("--float")
    try:
        p = subprocess.run(args, capture_output=True, timeout=20)
        return p.returncode
    except subprocess.TimeoutExpired:
        return "timeout"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--binary", required=True)
    ap.add_argument("--seconds", type=float, default=60)
    ap.add_argument("--seed", type=int, default=int(time.time()))
    ap.add_argument("--corpus", default=os.path.join(os.path.dirname(__file__), "corpus", "convert"))
    ap.add_argument("--findings", default=os.path.join(tempfile.gettempdir(), "mfrt_convert_findings"))
    args = ap.parse_args()
    seeds = [open(os.path.join(args.corpus, n), "rb").read() for n in sorted(os.listdir(args.corpus))]
    folder = tempfile.mkdtemp(prefix="mfrt_convfuzz_", dir="/dev/shm" if os.path.isdir("/dev/shm") else None)
    os.makedirs(args.findings, exist_ok=True)
    rng = random.Random(args.seed)
    counts = {"executions": 0, "exit0": 0, "exit1": 0, "findings": 0}
    start = time.time()
    while time.time() - start < args.seconds:
        data = mutate(rng, rng.choice(seeds))
        code = run_case(args.binary, folder, data, rng)
        counts["executions"] += 1
        if code in (0, 1):
            counts["exit%d" % code] += 1
        else:
            counts["findings"] += 1
            name = os.path.join(args.findings, "finding-%d-%s.bin" % (counts["executions"], code))
            with open(name, "wb") as f:
                f.write(data)
            print("FINDING exit %s: %s" % (code, name), file=sys.stderr)
    counts["seconds"] = round(time.time() - start, 1)
    counts["seed"] = args.seed
    print(json.dumps(counts))
    return 1 if counts["findings"] else 0


if __name__ == "__main__":
    sys.exit(main())
