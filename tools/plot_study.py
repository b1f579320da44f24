#!/usr/bin/env python3
"""Plots and summarises `mfrt study` results (DIR/study.csv, columns: scenes/study.h).

  plot_study.py DIR/study.csv -o DIR/study.png        error (RMSE RGBA) against time, log axes,
                                                      one series per varied key (and --set list),
                                                      the Pareto front over all rows marked
  plot_study.py --summary DIR/study.csv -o DIR        DIR/crossings.csv, DIR/speedup.csv
  plot_study.py --report docs/studies -o docs/studies.md
                                                      the report of tools/make-studies.sh

Plotting needs matplotlib (Debian: python3-matplotlib, for /usr/bin/python3); without it the
script says so and exits with status 3. --summary and --report need only the standard library.

Definitions used by --summary (and stated in the report):
  * a series is the rows of one varied key with one --set list (e.g. fixed steps, or
    integrator.transparencyThreshold at a given base step and maxSubdivisionDepth);
  * "first below E" is the cheapest measured setting of the series (fewest samples per ray,
    which unlike time is free of machine noise) whose rmse_rgba < E;
  * the series' curve is its lower envelope in (time, error): the rows in order of time,
    keeping each one whose error is below every cheaper one's. "Time at error E" interpolates
    linearly in (log error, log time) between the two envelope points that bracket E; the same
    is done for samples per ray (a cost that does not depend on machine load);
  * speed-up of adaptive at equal error E = fixed-step time at E / adaptive time at E (and
    the same for samples per ray), both interpolated.
"""
import argparse
import csv
import json
import math
import os
import sys

THRESHOLDS = [("1/255", 1.0 / 255.0), ("1/1000", 1.0 / 1000.0)]


def read_rows(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    # A rerun into the same folder appends: keep the last row of each setting.
    latest = {}
    for r in rows:
        latest[(r["scene"], r["key"], r["value"], r.get("settings", ""), r.get("width", ""),
                r.get("height", ""))] = r
    out = []
    for r in latest.values():
        for k in ("seconds_median", "seconds_min", "seconds_max", "rmse_rgba", "max_rgba", "rmse_t",
                  "max_t", "psnr", "samples_per_ray", "subdivisions_per_ray"):
            r[k] = float(r[k])
        out.append(r)
    return out


def series_of(rows):
    """{(key, settings): [rows in CSV order]}"""
    groups = {}
    for r in rows:
        groups.setdefault((r["key"], r.get("settings", "")), []).append(r)
    return groups


def series_label(key, settings):
    short = lambda k: k.replace("integrator.", "")
    label = short(key)
    if settings:
        label += " (" + ", ".join(short(s) for s in settings.split(";")) + ")"
    return label


def is_adaptive(settings):
    for s in settings.split(";") if settings else []:
        k, _, v = s.partition("=")
        if k == "integrator.maxSubdivisionDepth":
            try:
                return int(v) > 0
            except ValueError:
                return False
    return False


def pareto(rows):
    """Rows not dominated in (time, error), in order of time."""
    front, best = [], math.inf
    for r in sorted(rows, key=lambda r: (r["seconds_median"], r["rmse_rgba"])):
        if r["rmse_rgba"] < best:
            front.append(r)
            best = r["rmse_rgba"]
    return front


def envelope(rows, cost):
    front, best = [], math.inf
    for r in sorted(rows, key=lambda r: (r[cost], r["rmse_rgba"])):
        if r["rmse_rgba"] < best:
            front.append(r)
            best = r["rmse_rgba"]
    return front


def at_error(rows, cost, target):
    """(value, how): cost at rmse = target on the series' envelope, interpolated in log-log."""
    env = envelope(rows, cost)
    if not env:
        return None, "no rows"
    if env[0]["rmse_rgba"] < target:
        return env[0][cost], "bound: below E at the cheapest setting"
    for a, b in zip(env, env[1:]):
        if a["rmse_rgba"] >= target > b["rmse_rgba"]:
            la, lb = math.log(a["rmse_rgba"]), math.log(b["rmse_rgba"])
            ca, cb = math.log(max(a[cost], 1e-12)), math.log(max(b[cost], 1e-12))
            f = (math.log(target) - la) / (lb - la)
            return math.exp(ca + f * (cb - ca)), "interpolated between %s=%s and %s=%s" % (
                a["key"].replace("integrator.", ""), a["value"], b["key"].replace("integrator.", ""), b["value"])
    return None, "not reached"


def fmt(x, digits=4):
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return ""
    return "%.*g" % (digits, x)


def summarise(csv_path, out_dir):
    rows = read_rows(csv_path)
    groups = series_of(rows)
    crossings, speedups = [], []
    for (key, settings), rs in groups.items():
        for name, e in THRESHOLDS:
            below = [r for r in rs if r["rmse_rgba"] < e]
            # Cheapest by samples per ray (deterministic; times are noisy on a shared machine).
            first = min(below, key=lambda r: (r["samples_per_ray"], r["seconds_median"])) if below else None
            t, how_t = at_error(rs, "seconds_median", e)
            s, _ = at_error(rs, "samples_per_ray", e)
            crossings.append({
                "series": series_label(key, settings), "key": key, "settings": settings,
                "mode": "adaptive" if is_adaptive(settings) else "fixed", "threshold": name,
                "threshold_value": "%.9g" % e,
                "first_value": first["value"] if first else "",
                "first_seconds": fmt(first["seconds_median"], 6) if first else "",
                "first_rmse_rgba": fmt(first["rmse_rgba"], 6) if first else "",
                "first_samples_per_ray": fmt(first["samples_per_ray"], 6) if first else "",
                "seconds_at_threshold": fmt(t, 6), "samples_per_ray_at_threshold": fmt(s, 6),
                "how": how_t})
    fixed = [c for c in crossings if c["mode"] == "fixed"]
    adaptive = [c for c in crossings if c["mode"] == "adaptive"]
    for name, _ in THRESHOLDS:
        for f in (c for c in fixed if c["threshold"] == name):
            for a in (c for c in adaptive if c["threshold"] == name):
                def ratio(k):
                    try:
                        return fmt(float(f[k]) / float(a[k]), 4)
                    except (ValueError, ZeroDivisionError):
                        return ""
                fb, ab = "bound" in f["how"], "bound" in a["how"]
                note = ("both below E at their cheapest settings: no crossing to compare" if fb and ab else
                        "adaptive below E at its cheapest setting: its time is an upper bound, the speed-up a lower bound"
                        if ab else "fixed below E at its cheapest setting: the speed-up is an upper bound" if fb else "")
                speedups.append({
                    "threshold": name, "fixed_series": f["series"], "adaptive_series": a["series"],
                    "fixed_seconds": f["seconds_at_threshold"], "adaptive_seconds": a["seconds_at_threshold"],
                    "speedup_time": ratio("seconds_at_threshold"),
                    "fixed_samples_per_ray": f["samples_per_ray_at_threshold"],
                    "adaptive_samples_per_ray": a["samples_per_ray_at_threshold"],
                    "speedup_samples": ratio("samples_per_ray_at_threshold"),
                    "note": note})
    os.makedirs(out_dir, exist_ok=True)
    for name, table in (("crossings.csv", crossings), ("speedup.csv", speedups)):
        with open(os.path.join(out_dir, name), "w", newline="") as f:
            if table:
                w = csv.DictWriter(f, fieldnames=list(table[0].keys()))
                w.writeheader()
                w.writerows(table)
    return rows, crossings, speedups


def plot(csv_path, png_path, title=None):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        sys.stderr.write("plot_study.py: matplotlib is not installed for %s (Debian: apt-get install "
                         "python3-matplotlib, then use /usr/bin/python3); no plot written, %s is complete\n"
                         % (sys.executable, csv_path))
        return 3
    rows = read_rows(csv_path)
    if not rows:
        sys.stderr.write("plot_study.py: %s has no rows; no plot written\n" % csv_path)
        return 1
    fig, ax = plt.subplots(figsize=(7.5, 5.0), dpi=110)
    markers = "osD^v<>ph*"
    # A joint search (`mfrt study --pareto`, key "settings", value "k1=v1;k2=v2"): its rows are
    # no series to connect; they are drawn as points by family (fixed step, error-controlled,
    # the paper's rule), unlabelled, and only the front below is labelled.
    joint = [r for r in rows if r["key"] == "settings"]
    rows_by_series = {k: v for k, v in series_of(rows).items() if k[0] != "settings"}
    families = {}
    for r in joint:
        v = r["value"]
        family = ("error-controlled rule" if "adaptive=errorEstimate" in v else
                  "paper's rule (section 5)" if "adaptive=transparencyDifference" in v else "fixed step")
        families.setdefault(family, []).append(r)
    for i, (family, rs) in enumerate(sorted(families.items())):
        ax.scatter([r["seconds_median"] for r in rs], [max(r["rmse_rgba"], 1e-9) for r in rs], s=14,
                   marker=markers[i % len(markers)], label=family, alpha=0.8)
    for i, ((key, settings), rs) in enumerate(sorted(rows_by_series.items())):
        rs = sorted(rs, key=lambda r: r["seconds_median"])
        xs = [r["seconds_median"] for r in rs]
        ys = [max(r["rmse_rgba"], 1e-9) for r in rs]
        lo = [r["seconds_median"] - r["seconds_min"] for r in rs]
        hi = [r["seconds_max"] - r["seconds_median"] for r in rs]
        line = ax.errorbar(xs, ys, xerr=[lo, hi], marker=markers[i % len(markers)], ms=5, capsize=2,
                           lw=1.2, label=series_label(key, settings))
        for r in rs:
            ax.annotate(r["value"], (r["seconds_median"], max(r["rmse_rgba"], 1e-9)), fontsize=6,
                        xytext=(3, 3), textcoords="offset points", color=line[0].get_color())
    front = pareto(rows)
    ax.plot([r["seconds_median"] for r in front], [max(r["rmse_rgba"], 1e-9) for r in front],
            drawstyle="steps-post", color="k", lw=0.8, ls="--", zorder=0)
    ax.scatter([r["seconds_median"] for r in front], [max(r["rmse_rgba"], 1e-9) for r in front],
               s=110, facecolors="none", edgecolors="k", lw=1.0, label="Pareto front (all rows)", zorder=5)
    if joint:
        short = lambda v: (v.replace("integrator.", "").replace("maxSubdivisionDepth", "depth")
                           .replace("adaptive=errorEstimate;", "").replace("adaptive=transparencyDifference;", "paper;")
                           .replace("errorTolerance", "tol").replace("featureVoxels", "feature")
                           .replace("transparencyThreshold", "eps").replace(";", " "))
        for r in front:
            if r["key"] == "settings":
                ax.annotate(short(r["value"]), (r["seconds_median"], max(r["rmse_rgba"], 1e-9)), fontsize=5.5,
                            xytext=(6, 0), textcoords="offset points", va="center", color="0.25")
    for name, e in THRESHOLDS:
        ax.axhline(e, color="0.6", lw=0.7, ls=":")
        ax.annotate("RMSE " + name, (1, e), xycoords=("axes fraction", "data"), ha="right", va="bottom",
                    fontsize=7, color="0.4")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("render time, median of repeats (s; bars: min-max)")
    ax.set_ylabel("RMSE of premultiplied RGBA vs continuum reference")
    r0 = rows[0]
    ax.set_title(title or "%s, %sx%s, threads %s" % (os.path.basename(r0["scene"]), r0.get("width", "?"),
                                                      r0.get("height", "?"), r0.get("threads", "?")), fontsize=9)
    ax.grid(True, which="both", lw=0.3, alpha=0.5)
    ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    tmp = png_path + ".tmp.png"
    fig.savefig(tmp)
    os.replace(tmp, png_path)
    return 0


# ---------------------------------------------------------------------------- report

def md_table(header, rows):
    out = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(out)


def report(studies_dir, out_path):
    root = os.path.dirname(os.path.abspath(out_path))
    rel = lambda p: os.path.relpath(p, root)
    meta_path = os.path.join(studies_dir, "meta.json")
    meta = json.load(open(meta_path)) if os.path.exists(meta_path) else {}
    lines = ["# Studies: what accuracy costs in time", "",
             "Generated by `%s` — do not edit by hand. Every number below is in the CSV linked next to it."
             % meta.get("command", "tools/make-studies.sh"), ""]
    lines += ["Set-up: %s. %s" % (meta.get("setup", ""), meta.get("threads_note", "")), ""]
    lines += [
        "Method. `mfrt study` renders each setting %s times (median render time kept, min-max recorded) "
        "and compares the last film with the continuum-limit reference (eq. 18, every interval "
        "integrated by step halving until T and C change by less than the reference tolerance twice in a "
        "row, starting at half a voxel; cached per scene and optics). Error is the RMSE over all pixels "
        "and the four premultiplied RGBA channels. Steps are in voxels. *First below E* is the cheapest "
        "measured setting of a series (fewest samples per ray: times are noisy) with RMSE < E. *Time at E* interpolates linearly in (log RMSE, "
        "log time) between the two points of the series' lower envelope (rows by increasing time, each "
        "kept if its error is below every cheaper one's) that bracket E; *samples/ray at E* likewise. "
        "The speed-up of adaptive sampling at equal error is fixed-step time at E over adaptive time at "
        "E (and the same ratio of samples per ray, which does not depend on machine load). Where a "
        "series is below E already at its cheapest setting the value is a bound, marked so."
        % meta.get("repeat", "N"), ""]
    summary, head = [], len(lines)
    for scene in meta.get("scenes", []):
        d = os.path.join(studies_dir, scene["name"])
        lines += ["## %s — `%s`" % (scene["title"], scene["scene"]), ""]
        csv_path = os.path.join(d, "study.csv")
        if not os.path.exists(csv_path):
            lines += ["Not run: %s" % scene.get("skipped", "no study.csv"), ""]
            continue
        rows, crossings, speedups = summarise(csv_path, d)
        for name, _ in THRESHOLDS:
            fx = [c for c in crossings if c["mode"] == "fixed" and c["threshold"] == name]
            sp = [x for x in speedups if x["threshold"] == name and x["speedup_samples"]]
            best = max(sp, key=lambda x: float(x["speedup_samples"])) if sp else None
            # The paper's rule (section 5) keeps its own column, wherever it lands.
            paper = [x for x in sp if "transparencyThreshold" in x["adaptive_series"]]
            paper_best = max(paper, key=lambda x: float(x["speedup_samples"])) if paper else None
            summary.append([scene["name"], name,
                            "step %s, %s s" % (fx[0]["first_value"], fx[0]["first_seconds"]) if fx and fx[0]["first_value"] else "not reached",
                            "%s s, %s samples/ray" % (fx[0]["seconds_at_threshold"] or "-", fx[0]["samples_per_ray_at_threshold"] or "-") if fx else "-",
                            best["adaptive_series"] if best else "-",
                            best["speedup_time"] if best else "-", best["speedup_samples"] if best else "-",
                            ("%s / %s" % (paper_best["speedup_time"], paper_best["speedup_samples"])) if paper_best else "-",
                            ("[speedup.csv](%s)" % rel(os.path.join(d, "speedup.csv"))) + (" (%s)" % best["note"] if best and best["note"] else "")])
        lines += [scene.get("about", ""), ""]
        lines += ["Commands: " + "; ".join("`%s`" % c for c in scene.get("commands", [])), ""]
        if os.path.exists(os.path.join(d, "study.png")):
            lines += ["![%s](%s)" % (scene["name"], rel(os.path.join(d, "study.png"))), ""]
        lines += ["Data: [study.csv](%s) (all rows), [crossings.csv](%s), [speedup.csv](%s)."
                  % (rel(csv_path), rel(os.path.join(d, "crossings.csv")), rel(os.path.join(d, "speedup.csv"))), ""]
        groups = series_of(rows)
        for (key, settings), rs in groups.items():
            lines += ["**%s**" % series_label(key, settings), ""]
            lines += [md_table(["value", "time s (median)", "min-max s", "RMSE RGBA", "max RGBA", "RMSE T",
                                "PSNR dB", "samples/ray", "subdiv/ray", "depth-cap rays"],
                               [[r["value"], fmt(r["seconds_median"]), "%s-%s" % (fmt(r["seconds_min"], 3),
                                 fmt(r["seconds_max"], 3)), fmt(r["rmse_rgba"]), fmt(r["max_rgba"], 3),
                                 fmt(r["rmse_t"]), fmt(r["psnr"], 4), fmt(r["samples_per_ray"]),
                                 fmt(r["subdivisions_per_ray"], 3), r["depth_cap_hits"]] for r in rs]), ""]
        lines += ["Where RMSE first falls below 1/255 and 1/1000 ([crossings.csv](%s)):"
                  % rel(os.path.join(d, "crossings.csv")), ""]
        lines += [md_table(["series", "E", "first setting below E", "its time s", "its RMSE",
                            "time at E s", "samples/ray at E", "how"],
                           [[c["series"], c["threshold"], c["first_value"] or "not reached", c["first_seconds"],
                             c["first_rmse_rgba"], c["seconds_at_threshold"] or "-",
                             c["samples_per_ray_at_threshold"] or "-", c["how"]] for c in crossings]), ""]
        if speedups:
            lines += ["Speed-up of adaptive sampling at equal error ([speedup.csv](%s)):"
                      % rel(os.path.join(d, "speedup.csv")), ""]
            lines += [md_table(["E", "fixed series", "adaptive series", "fixed s", "adaptive s", "speed-up (time)",
                                "fixed samples/ray", "adaptive samples/ray", "speed-up (samples)", "note"],
                               [[s["threshold"], s["fixed_series"], s["adaptive_series"], s["fixed_seconds"] or "-",
                                 s["adaptive_seconds"] or "-", s["speedup_time"] or "-",
                                 s["fixed_samples_per_ray"] or "-", s["adaptive_samples_per_ray"] or "-",
                                 s["speedup_samples"] or "-", s["note"]] for s in speedups]), ""]
    if summary:
        lines[head:head] = ["## Headline numbers", "",
                            "Fixed steps: the first (cheapest) step with RMSE below E, and the interpolated time and "
                            "samples per ray at E. Adaptive: the series with the largest speed-up in samples per ray "
                            "at equal error (speed-up > 1: adaptive is cheaper; < 1: fixed steps are); the paper's "
                            "transparency-difference rule's best series beside it.", "",
                            md_table(["scene", "E", "fixed: first step below E", "fixed at E", "best adaptive series",
                                      "speed-up (time)", "speed-up (samples/ray)", "paper's rule, best (time / samples)", "source"], summary), ""]
    # tools/accuracy-goal.sh's section (mfrt render --max-error), when it has been run.
    accuracy = os.path.join(studies_dir, "accuracy.md")
    if os.path.exists(accuracy):
        lines += [open(accuracy).read().rstrip(), ""]
    # tools/accuracy-parts.sh's section (--error-includes shadows / image-plane), when run.
    parts = os.path.join(studies_dir, "accuracy-parts.md")
    if os.path.exists(parts):
        lines += ["### The shadows and the image plane (`--error-includes`)", "",
                  open(parts).read().rstrip(), ""]
    rerun = os.path.join(studies_dir, "rerun.csv")
    lines += ["## Reproducibility", ""]
    if os.path.exists(rerun):
        with open(rerun, newline="") as f:
            rr = list(csv.DictReader(f))
        worst = max((abs(float(r["rmse_rgba_diff"])) for r in rr), default=float("nan"))
        worst_t = max((abs(float(r["rmse_t_diff"])) for r in rr), default=float("nan"))
        spread = max((float(r["rmse_rgba_spread_now"]) for r in rr), default=float("nan"))
        tchange = [abs(float(r["seconds_now"]) / float(r["seconds_prev"]) - 1) for r in rr
                   if float(r["seconds_prev"]) > 0]
        lines += ["This run was compared row by row with the previous run of the same command "
                  "([rerun.csv](%s), %d rows matched): the largest difference in RMSE RGBA is %s and in "
                  "RMSE T %s (0 means bit-identical errors); the repeats inside this run differ in RMSE RGBA by "
                  "at most %s (column rmse_rgba_spread). Render times vary: the median time changed by up to "
                  "%s %% between the runs (median change %s %%)."
                  % (rel(rerun), len(rr), fmt(worst), fmt(worst_t), fmt(spread),
                     fmt(100 * max(tchange), 3) if tchange else "-",
                     fmt(100 * sorted(tchange)[len(tchange) // 2], 3) if tchange else "-"), ""]
        if meta.get("rerun_note"):
            lines += [meta["rerun_note"], ""]
    else:
        lines += ["No previous run to compare with (run the command again: it compares errors row by "
                  "row and writes docs/studies/rerun.csv).", ""]
    if os.path.exists(os.path.join(studies_dir, "cell_table.txt")):
        lines += ["## Section 5 cell table", "",
                  "`mfrt study --cell-table` (eq. 23 against the paper's printed bounds): [cell_table.txt](%s)."
                  % rel(os.path.join(studies_dir, "cell_table.txt")), "", "```",
                  open(os.path.join(studies_dir, "cell_table.txt")).read().rstrip(), "```", ""]
    tmp = out_path + ".tmp"
    with open(tmp, "w") as f:
        f.write("\n".join(lines).rstrip() + "\n")
    os.replace(tmp, out_path)
    return 0


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("input", help="study.csv, or with --report the studies folder")
    p.add_argument("-o", "--output", required=True)
    p.add_argument("--summary", action="store_true", help="write crossings.csv and speedup.csv into -o")
    p.add_argument("--report", action="store_true", help="write the markdown report to -o")
    p.add_argument("--title")
    a = p.parse_args()
    if a.report:
        return report(a.input, a.output)
    if a.summary:
        summarise(a.input, a.output)
        return 0
    return plot(a.input, a.output, a.title)


if __name__ == "__main__":
    sys.exit(main())
