#!/usr/bin/python3
"""Draw a seampos evaluation (the JSON of `seampos eval --json` with "series")
as one SVG or PNG: trajectories (truth vs estimate per device, APs true and
estimated) above the horizontal error over time per module, with the zone the
device was in shaded along the time axis, like the thesis's Figures 5-17 to
5-19, 5-23, 5-30 and 5-31. docs/plot.md documents the input and the figure.

Exit status: 0 drawn, 1 bad input or output, 2 bad arguments, 3 matplotlib
missing. `seampos plot` runs this with /usr/bin/python3 (Debian's matplotlib).
"""

import argparse
import importlib.util
import json
import math
import os
import re
import sys

EXIT_BAD_INPUT = 1
EXIT_NO_MATPLOTLIB = 3

# Fixed colours per engine module (engine/core/fix.cpp to_string), so one module
# looks the same in every figure of every scenario.
MODULE_COLOURS = {
    "gnss": "#1f77b4",
    "wifi": "#ff7f0e",
    "sils": "#2ca02c",
    "sils+ap": "#d62728",
    "unils": "#9467bd",
}
OTHER_MODULE_COLOURS = ["#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"]

# Device colours (truth and estimate lines) kept apart from the module colours,
# which the fix markers use; many devices share a continuous colour map instead.
DEVICE_COLOURS = ["#000000", "#17becf", "#8c564b", "#e377c2", "#bcbd22", "#7f7f7f",
                  "#003f5c", "#b8860b", "#008080", "#ff00ff"]

# Zone shading by number of walls between the device and the outside (thesis
# §5.4.2: outdoors, 1 wall, 2 walls, 3 walls deep indoors).
WALL_COLOURS = {0: None, 1: "#fff3b0", 2: "#ffc98b", 3: "#ff9b9b"}
OTHER_ZONE_COLOURS = ["#c7e9c0", "#c6dbef", "#dadaeb", "#d9d9d9"]

# Devices drawn one by one in the error panel and the zone strip up to these counts;
# beyond them the panel pools devices per module (a 20-piconet scenario has 160).
MAX_DEVICES_PER_LINE = 4
MAX_DEVICES_IN_STRIP = 12
MAX_LEGEND_DEVICES = 10
MAX_AP_LABELS = 12


class InputError(Exception):
    """The evaluation JSON does not follow the schema of tools/eval/eval.hpp."""


# ---------------------------------------------------------------- input


def is_number(x):
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def check_row(row, where, min_len, numeric):
    if not isinstance(row, list) or len(row) < min_len:
        raise InputError(f"{where}: expected a list of at least {min_len} values, got {row!r}")
    for i in numeric:
        if not is_number(row[i]):
            raise InputError(f"{where}[{i}]: expected a finite number, got {row[i]!r}")


def parse_truth(rows, where):
    """[[t_s, east_m, north_m, zone], ...] -> list of (t, e, n, zone or None)."""
    if not isinstance(rows, list):
        raise InputError(f"{where}: expected a list")
    out = []
    for k, row in enumerate(rows):
        check_row(row, f"{where}[{k}]", 3, (0, 1, 2))
        zone = row[3] if len(row) > 3 else None
        if zone is not None and not isinstance(zone, (str, int)):
            raise InputError(f"{where}[{k}][3]: zone must be a string, got {zone!r}")
        # The evaluator writes "unknown" when truth.csv has no zone column: not a zone to shade.
        if zone is not None and str(zone).strip().lower() in ("", "unknown"):
            zone = None
        out.append((float(row[0]), float(row[1]), float(row[2]), None if zone is None else str(zone)))
    return out


def parse_fixes(rows, where):
    """[[t_s, east_m, north_m, source, error_m, eph_m], ...]; error_m may be null."""
    if not isinstance(rows, list):
        raise InputError(f"{where}: expected a list")
    out = []
    for k, row in enumerate(rows):
        check_row(row, f"{where}[{k}]", 5, (0, 1, 2))
        if not isinstance(row[3], str):
            raise InputError(f"{where}[{k}][3]: source must be a string, got {row[3]!r}")
        err = row[4]
        if err is not None and not is_number(err):
            raise InputError(f"{where}[{k}][4]: error_m must be a number or null, got {err!r}")
        out.append((float(row[0]), float(row[1]), float(row[2]), row[3],
                    None if err is None else float(err)))
    return out


def parse_enu(value, where, allow_null):
    if value is None and allow_null:
        return None
    if not isinstance(value, list) or len(value) < 2 or not all(is_number(v) for v in value[:2]):
        raise InputError(f"{where}: expected [east_m, north_m, up_m], got {value!r}")
    return (float(value[0]), float(value[1]))


def parse_aps(aps):
    if aps is None:
        return []
    if not isinstance(aps, list):
        raise InputError("series.aps: expected a list")
    out = []
    for k, ap in enumerate(aps):
        where = f"series.aps[{k}]"
        if not isinstance(ap, dict):
            raise InputError(f"{where}: expected an object")
        out.append({
            "bssid": str(ap.get("bssid", f"ap{k}")),
            "true": parse_enu(ap.get("true_enu_m"), where + ".true_enu_m", True),
            "est": parse_enu(ap.get("est_enu_m"), where + ".est_enu_m", True),
        })
    return out


def parse_evaluation(doc, wanted_devices):
    """The parts of the evaluation the figure draws; raises InputError on schema errors."""
    if not isinstance(doc, dict):
        raise InputError("the evaluation must be a JSON object")
    series = doc.get("series")
    if not isinstance(series, dict):
        raise InputError('no "series" object: run `seampos eval` with series (seampos plot DIR does)')
    devices_in = series.get("devices")
    if not isinstance(devices_in, list):
        raise InputError('series.devices: expected a list')
    devices = []
    for k, dev in enumerate(devices_in):
        where = f"series.devices[{k}]"
        if not isinstance(dev, dict) or not isinstance(dev.get("id"), str):
            raise InputError(f'{where}: expected an object with a string "id"')
        devices.append({
            "id": dev["id"],
            "truth": parse_truth(dev.get("truth", []), where + ".truth"),
            "fixes": parse_fixes(dev.get("fixes", []), where + ".fixes"),
        })
    if wanted_devices:
        known = [d["id"] for d in devices]
        missing = [w for w in wanted_devices if w not in known]
        if missing:
            raise InputError(f"no device {', '.join(missing)} in the evaluation (it has: {', '.join(known)})")
        devices = [d for d in devices if d["id"] in wanted_devices]
    if not any(d["truth"] or d["fixes"] for d in devices):
        raise InputError("nothing to draw: no device has truth or fixes")
    return {"title": scenario_title(doc.get("scenario")), "devices": devices,
            "aps": parse_aps(series.get("aps"))}


def scenario_title(scenario):
    if isinstance(scenario, str):
        return scenario
    if isinstance(scenario, dict):
        for key in ("name", "title", "id"):
            if isinstance(scenario.get(key), str):
                return scenario[key]
    return "seampos evaluation"


def load_json(path):
    try:
        if path == "-":
            return json.load(sys.stdin)
        with open(path, encoding="utf-8") as f:
            return json.load(f)
    except OSError as e:
        raise InputError(f"{path}: {e.strerror}") from e
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        raise InputError(f"{path}: not valid JSON: {e}") from e


# ---------------------------------------------------------------- helpers


def svg_id(prefix, device_id):
    """An XML-safe id for an artist, so tests and users find each device's path."""
    return prefix + "-" + re.sub(r"[^A-Za-z0-9_.-]", "_", device_id)


def wall_count(zone):
    """Walls from a zone label ('outdoor', 'outdoors', '1-wall', '2 walls', ...) or None."""
    if zone is None:
        return None
    z = zone.strip().lower()
    if z.startswith("outdoor"):
        return 0
    m = re.match(r"^(\d+)[\s_-]*walls?$", z)
    return int(m.group(1)) if m else None


def zone_colour(zone, others):
    walls = wall_count(zone)
    if walls is not None and walls in WALL_COLOURS:
        return WALL_COLOURS[walls]
    if walls is not None:  # deeper than 3 walls: the deepest colour
        return WALL_COLOURS[3]
    if zone not in others:
        others[zone] = OTHER_ZONE_COLOURS[len(others) % len(OTHER_ZONE_COLOURS)]
    return others[zone]


def zone_spans(truth):
    """[(t_start, t_end, zone)] for runs of equal zone; a run ends where the next begins."""
    spans = []
    for i, (t, _, _, zone) in enumerate(truth):
        if zone is None:
            continue
        t_next = truth[i + 1][0] if i + 1 < len(truth) else t
        if spans and spans[-1][2] == zone and math.isclose(spans[-1][1], t):
            spans[-1] = (spans[-1][0], t_next, zone)
        else:
            spans.append((t, t_next, zone))
    return spans


def with_gaps(ts, *columns):
    """Insert NaN where the time step is much longer than usual, so a line breaks
    where a module had no fix instead of joining across the outage."""
    if len(ts) < 3:
        return (ts,) + columns
    steps = sorted(b - a for a, b in zip(ts, ts[1:]))
    limit = 3.0 * max(steps[len(steps) // 2], 1e-9)
    out = [[ts[0]]] + [[c[0]] for c in columns]
    for i in range(1, len(ts)):
        if ts[i] - ts[i - 1] > limit:
            for col in out:
                col.append(float("nan"))
        out[0].append(ts[i])
        for col, src in zip(out[1:], columns):
            col.append(src[i])
    return tuple(out)


def module_colour(module, others):
    if module in MODULE_COLOURS:
        return MODULE_COLOURS[module]
    if module not in others:
        others[module] = OTHER_MODULE_COLOURS[len(others) % len(OTHER_MODULE_COLOURS)]
    return others[module]


def device_colours(plt, n):
    if n <= len(DEVICE_COLOURS):
        return DEVICE_COLOURS[:n]
    cmap = plt.get_cmap("turbo")
    return [cmap(i / max(n - 1, 1)) for i in range(n)]


def modules_in(devices):
    seen = []
    for d in devices:
        for f in d["fixes"]:
            if f[3] not in seen:
                seen.append(f[3])
    return seen


def zone_reference(devices):
    """The device whose zones shade the error panel: the first that goes indoors
    (the walker of the SILS/UNILS scenarios), else the first device."""
    for d in devices:
        if any(wall_count(z) not in (0, None) or (z is not None and wall_count(z) is None)
               for _, _, _, z in d["truth"]):
            return d
    return devices[0] if devices else None


# ---------------------------------------------------------------- drawing


def draw_trajectories(ax, plt, data, colours, mod_others):
    from matplotlib.lines import Line2D

    devices = data["devices"]
    for d, colour in zip(devices, colours):
        if d["truth"]:
            ts = [r[0] for r in d["truth"]]
            _, e, n = with_gaps(ts, [r[1] for r in d["truth"]], [r[2] for r in d["truth"]])
            ax.plot(e, n, "-", color=colour, linewidth=1.6, gid=svg_id("truth", d["id"]),
                    label=d["id"] if len(devices) <= MAX_LEGEND_DEVICES else None)
        if d["fixes"]:
            ts = [f[0] for f in d["fixes"]]
            _, e, n = with_gaps(ts, [f[1] for f in d["fixes"]], [f[2] for f in d["fixes"]])
            ax.plot(e, n, "--", color=colour, linewidth=0.7, alpha=0.7, gid=svg_id("estimate", d["id"]))
            ax.scatter([f[1] for f in d["fixes"]], [f[2] for f in d["fixes"]], s=9, zorder=3,
                       c=[module_colour(f[3], mod_others) for f in d["fixes"]],
                       edgecolors="none", gid=svg_id("fixes", d["id"]))
    handles = draw_aps(ax, data["aps"])
    handles += [Line2D([], [], color="k", linewidth=1.6, label="truth (solid)"),
                Line2D([], [], color="k", linestyle="--", linewidth=0.7, label="estimate (dashed)")]
    handles += [Line2D([], [], marker="o", linestyle="none", color=module_colour(m, mod_others),
                       label=f"fix: {m}") for m in modules_in(devices)]
    dev_handles, _ = ax.get_legend_handles_labels()
    ax.legend(handles=dev_handles + handles, fontsize=7, loc="best", ncol=2, framealpha=0.85)
    if len(devices) > MAX_LEGEND_DEVICES:
        ax.text(0.01, 0.01, f"{len(devices)} devices", transform=ax.transAxes, fontsize=8)
    ax.set_xlabel("east (m)")
    ax.set_ylabel("north (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, linewidth=0.3)
    ax.set_title("trajectories: truth vs estimate")


def draw_aps(ax, aps):
    """True APs as filled triangles, estimates as hollow ones joined to the truth."""
    from matplotlib.lines import Line2D

    handles = []
    true_pts = [a["true"] for a in aps if a["true"] is not None]
    est_pts = [a["est"] for a in aps if a["est"] is not None]
    if true_pts:
        ax.scatter([p[0] for p in true_pts], [p[1] for p in true_pts], marker="^", s=60,
                   color="k", zorder=4, gid="aps-true")
        handles.append(Line2D([], [], marker="^", linestyle="none", color="k", label="AP (true)"))
    if est_pts:
        ax.scatter([p[0] for p in est_pts], [p[1] for p in est_pts], marker="^", s=60,
                   facecolors="none", edgecolors="k", zorder=4, gid="aps-estimated")
        handles.append(Line2D([], [], marker="^", linestyle="none", markerfacecolor="none",
                              color="k", label="AP (estimated)"))
    for a in aps:
        if a["true"] is not None and a["est"] is not None:
            ax.plot([a["true"][0], a["est"][0]], [a["true"][1], a["est"][1]], ":", color="k", linewidth=0.8)
        anchor = a["true"] or a["est"]
        if anchor is not None and len(aps) <= MAX_AP_LABELS:
            ax.annotate(a["bssid"], anchor, fontsize=6, xytext=(4, 4), textcoords="offset points")
    return handles


def shade_zones(ax, device, zone_others):
    """Zone of `device` as vertical bands; returns legend handles, one per zone."""
    from matplotlib.patches import Patch

    handles, seen = [], set()
    for t0, t1, zone in zone_spans(device["truth"]):
        colour = zone_colour(zone, zone_others)
        if colour is None or t1 <= t0:
            continue
        ax.axvspan(t0, t1, color=colour, alpha=0.6, linewidth=0, zorder=0)
        if zone not in seen:
            seen.add(zone)
            handles.append(Patch(color=colour, alpha=0.6, label=f"{zone} ({device['id']})"))
    return handles


def draw_errors(ax, data, colours, mod_others, zone_others):
    from matplotlib.lines import Line2D

    devices = data["devices"]
    per_device = len(devices) <= MAX_DEVICES_PER_LINE
    styles = ["-", "--", ":", "-."]
    handles = []
    for rank, m in enumerate(modules_in(devices)):
        colour = module_colour(m, mod_others)
        for k, d in enumerate(devices):
            rows = [f for f in d["fixes"] if f[3] == m and f[4] is not None]
            if not rows:
                continue
            if per_device:
                t, err = with_gaps([r[0] for r in rows], [r[4] for r in rows])
                ax.plot(t, err, styles[k % len(styles)], color=colour, linewidth=1.0,
                        marker=".", markersize=3, gid=svg_id(f"error-{m}", d["id"]))
            else:
                # Later (indoor) modules on top: pooled GNSS dots would hide them.
                ax.scatter([r[0] for r in rows], [r[4] for r in rows], s=3, color=colour,
                           edgecolors="none", zorder=2 + rank, gid=svg_id(f"error-{m}", d["id"]))
        handles.append(Line2D([], [], color=colour, marker=".", label=m))
    if per_device and len(devices) > 1:
        handles += [Line2D([], [], color="k", linestyle=styles[k % len(styles)], label=d["id"])
                    for k, d in enumerate(devices)]
    ref = zone_reference(devices)
    if ref is not None:
        handles += shade_zones(ax, ref, zone_others)
    ax.set_ylim(bottom=0)
    ax.set_xlabel("time since the first truth row (s)")
    ax.set_ylabel("horizontal error (m)")
    ax.grid(True, linewidth=0.3)
    ax.set_title("horizontal error per module" + ("" if per_device else f" ({len(devices)} devices pooled)"))
    if handles:
        ax.legend(handles=handles, fontsize=7, loc="upper left", ncol=3, framealpha=0.85)


def draw_zone_strip(ax, devices, zone_others):
    """One row per device: the zone it was in over time (thesis scenarios' walk-in paths)."""
    for k, d in enumerate(devices):
        for t0, t1, zone in zone_spans(d["truth"]):
            colour = zone_colour(zone, zone_others) or "#ffffff"
            ax.broken_barh([(t0, max(t1 - t0, 0.0))], (k - 0.4, 0.8), facecolors=colour,
                           edgecolors="none")
    ax.set_yticks(range(len(devices)), [d["id"] for d in devices], fontsize=7)
    ax.set_ylim(-0.5, len(devices) - 0.5)
    ax.invert_yaxis()
    ax.set_xlabel("time since the first truth row (s)")
    ax.set_title("zone per device (white: outdoors)", fontsize=9)


def any_indoors(devices):
    return any(wall_count(z) != 0 for d in devices for _, _, _, z in d["truth"] if z is not None)


def render(data, out_path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    # Same evaluation, same bytes: fixed SVG ids and no creation date.
    matplotlib.rcParams["svg.hashsalt"] = "seampos"
    devices = data["devices"]
    strip = any_indoors(devices) and len(devices) <= MAX_DEVICES_IN_STRIP
    ratios = [3.0, 2.0] + ([0.25 + 0.12 * len(devices)] if strip else [])
    fig = plt.figure(figsize=(9.0, 12.0 if strip else 11.0), layout="constrained")
    grid = fig.add_gridspec(len(ratios), 1, height_ratios=ratios)
    colours = device_colours(plt, len(devices))
    mod_others, zone_others = {}, {}
    draw_trajectories(fig.add_subplot(grid[0]), plt, data, colours, mod_others)
    err_ax = fig.add_subplot(grid[1])
    draw_errors(err_ax, data, colours, mod_others, zone_others)
    if strip:
        draw_zone_strip(fig.add_subplot(grid[2], sharex=err_ax), devices, zone_others)
    fig.suptitle(data["title"])
    ext = os.path.splitext(out_path)[1].lower()
    metadata = {"Date": None} if ext == ".svg" else {"Software": None}
    fig.savefig(out_path, format=ext[1:], dpi=120, metadata=metadata)
    plt.close(fig)


# ---------------------------------------------------------------- main


def main(argv=None):
    parser = argparse.ArgumentParser(description="Draw a seampos evaluation (eval JSON with series).")
    parser.add_argument("--input", required=True, help="evaluation JSON file, or - for stdin")
    parser.add_argument("--out", required=True, help="output file, .svg or .png")
    parser.add_argument("--device", action="append", default=[], help="draw only this device (repeatable)")
    args = parser.parse_args(argv)
    ext = os.path.splitext(args.out)[1].lower()
    if ext not in (".svg", ".png"):
        print(f"seampos_plot: --out {args.out}: the extension must be .svg or .png", file=sys.stderr)
        return EXIT_BAD_INPUT
    try:
        data = parse_evaluation(load_json(args.input), args.device)
    except InputError as e:
        print(f"seampos_plot: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if importlib.util.find_spec("matplotlib") is None:
        print(f"seampos_plot: matplotlib is missing for {sys.executable} (Debian: apt install python3-matplotlib)",
              file=sys.stderr)
        return EXIT_NO_MATPLOTLIB
    try:
        render(data, args.out)
    except OSError as e:
        print(f"seampos_plot: {args.out}: {e.strerror or e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    return 0


if __name__ == "__main__":
    sys.exit(main())
