#!/usr/bin/python3
"""Compares two folders written by bench/eval-snapshot.sh, figure by figure.

Prints every JSON path whose value differs (numbers compared exactly: the
evaluator prints doubles round-trip), a summary line per file, and exits 1
when anything differs or a file is missing on one side.
    bench/eval-compare.py BEFORE_DIR AFTER_DIR [--max-lines N] [--ignore KEY]...
--ignore KEY leaves out every object key named KEY (a field one side adds).
"""
import json
import os
import sys


IGNORED = set()


def diff(a, b, path, out):
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted((set(a) | set(b)) - IGNORED):
            if k not in a or k not in b:
                out.append(f"{path}/{k}: only in {'after' if k not in a else 'before'}")
            else:
                diff(a[k], b[k], f"{path}/{k}", out)
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            out.append(f"{path}: {len(a)} items before, {len(b)} after")
        for i, (x, y) in enumerate(zip(a, b)):
            diff(x, y, f"{path}[{i}]", out)
    elif a != b:
        out.append(f"{path}: {a!r} -> {b!r}")


def main():
    args, max_lines, it = [], 20, iter(sys.argv[1:])
    for a in it:
        if a == "--max-lines":
            max_lines = int(next(it))
        elif a == "--ignore":
            IGNORED.add(next(it))
        else:
            args.append(a)
    before, after = args
    names = sorted(set(os.listdir(before)) | set(os.listdir(after)))
    failed = 0
    for name in names:
        pa, pb = os.path.join(before, name), os.path.join(after, name)
        if not (os.path.exists(pa) and os.path.exists(pb)):
            print(f"{name}: missing {'after' if os.path.exists(pa) else 'before'}")
            failed += 1
            continue
        try:
            before_json, after_json = json.load(open(pa)), json.load(open(pb))
        except json.JSONDecodeError as e:
            print(f"{name}: not valid JSON ({e})")
            failed += 1
            continue
        out = []
        diff(before_json, after_json, "", out)
        if out:
            failed += 1
            print(f"{name}: {len(out)} figures differ")
            for line in out[:max_lines]:
                print("   ", line)
        else:
            print(f"{name}: identical")
    print(f"{len(names) - failed} identical, {failed} differ")
    sys.exit(1 if failed else 0)


main()
