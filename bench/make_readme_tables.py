"""make_readme_tables.py -- render the benchmark results as the README's Markdown block.

usage: make_readme_tables.py [--readme README.md]
Prints the block (between <!-- BENCH:BEGIN --> and <!-- BENCH:END -->) built only from
bench/results/*.json; with --readme, replaces that block in the file in place (the markers must
exist). Every number comes from the JSON files written by bench/run_all.sh."""

import argparse
import json
import os
import sys

import bench_common as bc

BEGIN, END = "<!-- BENCH:BEGIN -->", "<!-- BENCH:END -->"
LABELS = {"ours": "**ours**", "ours_norandom": "ours, no randomness", "random": "random by density",
          "lloyd": "Lloyd CVT (weights 0)", "blender_random": "Blender GN random",
          "blender_poisson": "Blender GN Poisson disk"}
ORDER = list(LABELS)


def load(name):
    p = os.path.join(bc.RESULTS, name)
    if not os.path.exists(p):
        return None
    with open(p) as f:
        return json.load(f)


def fmt_time(t):
    if t < 0.01:
        return f"{t * 1e3:.1f} ms"
    return f"{t * 1e3:.0f} ms" if t < 1 else f"{t:.2f} s"


def headline(q, mesh="bunny00", n=10000):
    """Side by side on one mesh and count: worst cell, time, blue-noise measures."""
    recs = [r for r in q["records"] if r["mesh"] == mesh and r["n"] == n and "metrics" in r]
    if not recs:
        return []
    out = [f"**{mesh}, n = {n}** (the full table below has every mesh and count):", "",
           "| method | density | worst cell rel. capacity error | time | delta_min | valence 6 |",
           "|---|---|---:|---:|---:|---:|"]
    for density in ("uniform", "painted"):
        for m in ORDER:
            r = next((r for r in recs if r["method"] == m and r["density"] == density), None)
            if r:
                x = r["metrics"]
                out.append(f"| {LABELS[m]} | {density} | {x['max_rel_capacity_error']:.1e} | {fmt_time(r['time'])} | "
                           f"{x['delta_min']:.3f} | {x['valence_percent'].get('6', 0.0):.1f}% |")
    ours = [r for r in recs if r["method"] == "ours"]
    peers = [r for r in recs if not r["method"].startswith("ours")]
    if ours and peers:
        worst_ours = max(r["metrics"]["max_rel_capacity_error"] for r in ours)
        best_peer = min(r["metrics"]["max_rel_capacity_error"] for r in peers)
        out += ["", f"Our worst cell over both densities: {worst_ours:.1e}; the best peer's worst cell: "
                f"{best_peer:.1e} ({best_peer / max(worst_ours, 1e-300):.0e} times larger)."]
    out.append("")
    return out


def quality_tables(recs, runs):
    out = []
    q = {"records": recs}
    parts = []
    for run in runs:
        mine = [r for r in recs if r.get("_file") == run["file"]]
        if not mine:
            continue
        meshes = sorted({r["mesh"] for r in mine})
        counts = sorted({r["n"] for r in mine})
        commits = sorted({r.get("commit") or run["commit"] for r in mine})
        if run["file"] == "quality_full.json":
            cmd = f"bench/run_all.sh --full --meshes {','.join(meshes)} --counts {','.join(str(c) for c in counts)}"
        else:
            cmd = "bench/run_all.sh"
        parts.append(f"{', '.join(meshes)} with n = {', '.join(str(c) for c in counts)}: "
                     f"`{cmd}`, commit {', '.join('`' + c + '`' for c in commits)}")
    src = "; ".join(parts)
    out.append(f"Quality and speed against peers ({src}; seed {recs[0]['seed'] if recs else '?'}; Lloyd: "
               f"{runs[0].get('lloyd_iterations', '?')} iterations). Capacity errors are those of the "
               "restricted power cells (weights of our samples; Voronoi cells for the peers) against "
               "equal targets; time is the method's own computation (ours: the whole `capscatter "
               "sample` process; Blender: one node-tree evaluation, after tuning its parameter to "
               "the same count); peak memory is the process's maximum resident set.")
    loads = [r["load_average"] for r in recs if "load_average" in r]
    if loads:
        out.append("")
        out.append(f"The machine was shared while measuring: 1-minute load average {min(loads):.1f} to "
                   f"{max(loads):.1f} on {os.cpu_count()} cores at the start of the runs (times of a "
                   "quiet machine are lower).")
    out.append("")
    out += headline(q)
    out += ["<details><summary>All meshes, densities and counts</summary>", ""]
    cases = []
    for r in recs:
        key = (r["mesh"], r["density"], r["n"])
        if key not in cases:
            cases.append(key)
    out.append("| mesh | density | n | method | time | peak MB | max rel. cap. error | cap. variance | "
               "empty | delta_min | delta_avg | valence 6 |")
    out.append("|---|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for mesh, density, n in cases:
        rs = {r["method"]: r for r in recs if (r["mesh"], r["density"], r["n"]) == (mesh, density, n)}
        for m in ORDER:
            if m not in rs:
                continue
            r = rs[m]
            if "metrics" not in r:
                out.append(f"| {mesh} | {density} | {n} | {LABELS[m]} | failed: {r.get('error', '?')[:80]} "
                           "| | | | | | | |")
                continue
            x = r["metrics"]
            out.append(
                f"| {mesh} | {density} | {n} | {LABELS[m]} | {fmt_time(r['time'])} | {r['peak_rss_mb']:.0f} | "
                f"{x['max_rel_capacity_error']:.1e} | {x['capacity_variance']:.1e} | {x['empty_cells']} | "
                f"{x['delta_min']:.3f} | {x['delta_avg']:.3f} | {x['valence_percent'].get('6', 0.0):.1f}% |")
    out += ["", "</details>", ""]
    return out


def rpd_table(r):
    out = ["One restricted power diagram evaluation by the engine on bunny00 "
           f"({r['triangles']} triangles), random sites, C call only via ctypes (`bench/rpd_bench.py`, "
           f"median of {r['repeats']}):", "",
           "| sites | threads | masses + centroids + valences | full, with Hessian couplings |",
           "|---:|---:|---:|---:|"]
    for h in r["headline"]:
        out.append(f"| {h['n']} | {h['threads']} | {fmt_time(h['evaluate'])} | {fmt_time(h['full'])} |")
    loads = [h["load_average"] for h in r["headline"] if "load_average" in h]
    if loads:
        out.append("")
        out.append(f"(1-minute load average of the shared machine: {min(loads):.1f} to {max(loads):.1f}.)")
    out.append("")
    out.append("Scaling (all cores): " + ", ".join(f"{s['n']} sites {fmt_time(s['full'])}" for s in r["scaling_sites"])
               + "; 10K sites on " + ", ".join(f"{t['triangles']} triangles {fmt_time(t['full'])}"
                                             for t in r["scaling_triangles"]) + ".")
    out.append("")
    return out


def spectral_table(s):
    out = [f"Spectral analysis on the unit square (`bench/spectral.py`), n = {s['n']}, {s['seeds']} seeds "
           "(white noise has radial power 1 everywhere; blue noise has little power below the peak):", "",
           "| method | mean power below 0.5 sqrt(n) | peak power | peak at | delta_min | valence 6 |",
           "|---|---:|---:|---:|---:|---:|"]
    import math
    for m in ORDER:
        if m not in s["methods"]:
            continue
        d = s["methods"][m]
        out.append(f"| {LABELS[m]} | {d['low_frequency_power']:.3f} | {d['peak_power']:.2f} | "
                   f"{d['peak_radius'] / math.sqrt(s['n']):.2f} sqrt(n) | {d['delta_min']:.3f} | "
                   f"{d['valence6_percent']:.1f}% |")
    out.append("")
    return out


def sampler_tables(sm):
    """Full-pipeline timings, warm start and blue noise from bench/sampler_bench.py."""
    lines = ["Full sampler pipeline (`bench/sampler_bench.py`: wall time of `capscatter sample`, default "
             "tolerance 1e-4, best of the repeats):", "",
             "| mesh | n | time | goal | RPD evaluations | worst cell rel. error | valence 6 |",
             "|---|---:|---:|---:|---:|---:|---:|"]
    goals = sm.get("targets_seconds", {})
    for t in sm["timings"]:
        goal = goals.get(f"{t['mesh']}/{t['n']}")
        lines.append(f"| {t['mesh'].replace('.off', '')} | {t['n']} | {fmt_time(t['wall_seconds'])} | "
                     f"{fmt_time(goal) if goal else ''} | {t['rpd_evaluations']} | "
                     f"{t['max_rel_capacity_error']:.1e} | {100 * t['valence6_share']:.1f}% |")
    lines.append("")
    w = sm.get("warm_start")
    if w:
        lines += [f"Warm start (n = {w['n']}, density x1.05 on {100 * w['edited_area_fraction']:.0f}% of the "
                  f"surface, re-run with `--init`): {fmt_time(w['warm_seconds'])} against "
                  f"{fmt_time(w['cold_seconds_edited_mesh'])} cold (ratio {w['time_ratio']:.2f}, goal <= 0.25), "
                  f"{w['warm_rpd_evaluations']} RPD evaluations; median displacement outside the edit "
                  f"{w['median_displacement_outside_over_spacing']:.1e} spacings (goal < 0.1); worst cell "
                  f"{w['max_rel_capacity_error']:.1e}.", ""]
    if "machine" in sm and isinstance(sm["machine"], dict) and "load_average_at_start" in sm["machine"]:
        la = sm["machine"]["load_average_at_start"][0]
        lines += [f"(1-minute load average at the start of the sampler benchmark: {la:.1f}.)", ""]
    return lines


def adaptive_table(ad):
    """Adaptive runs (density from the local feature size) from bench/adaptive_bench.py."""
    r0 = ad["records"][0]
    lines = [f"Adaptive sampling, density (lfs_min / lfs)^(2 s) with s = {r0['strength']:g} (the paper's 1 / lfs^2; "
             f"`bench/adaptive_bench.py`: `capscatter sample --density lfs`, n = {r0['n']}, seed {r0['seed']}). "
             "delta_min and delta_avg are in units of the local hexagonal spacing of each pair of samples; "
             "lfs time is `capscatter_density_lfs` alone, run time the whole CLI process (lfs included):", "",
             "| mesh | triangles | lfs range / diagonal | density max/min | lfs time | run time | RPD evaluations | "
             "capacity variance | worst cell rel. error | empty | valence 6 | delta_min (local) | "
             "delta_avg (local) | load before / after |",
             "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in ad["records"]:
        lo, _, hi = r["lfs_over_diagonal"]
        lines.append(f"| {r['mesh']} | {r['triangles']} | {lo:.3f} - {hi:.3f} | {r['density_range']:.0f} | "
                     f"{fmt_time(r['lfs_seconds'])} | {fmt_time(r['wall_seconds'])} | {r['rpd_evaluations']} | "
                     f"{r['capacity_variance']:.1e} | {r['max_rel_capacity_error']:.1e} | {r['empty_cells']} | "
                     f"{r['valence6_percent']:.1f}% | {r['delta_min_local']:.3f} | {r['delta_avg_local']:.3f} | "
                     f"{r['load_1min_before']:.1f} / {r['load_1min_after']:.1f} |")
    lines += ["", "(The machine was shared with other jobs during these runs: the wall-clock times are noisy; "
              "the 1-minute load averages are given per run.)", ""]
    return lines


def feature_table(fe):
    """Feature-preserving runs (bench/feature_bench.py; criteria of tests/python/feature_criteria.py)."""
    r0 = fe["records"][0]
    lines = [f"Feature-preserving sampling (`bench/feature_bench.py`: `capscatter sample --feature-angle DEG`, "
             f"n = {r0['n']}, seed {r0['seed']}; the CAD part is `tests/python/cad_model.py`'s box with a chamfered "
             "boss). On the curves: the samples within 1e-9 diagonals of a feature edge, their largest distance "
             "to it; crowding: other samples closer than 0.3 local spacings to a curve; gaps: between neighbours "
             "along each curve, in local spacings (criterion [0.6, 1.6]; those outside, and how many of them "
             "touch a corner's sample):", "",
             "| mesh | angle | feature edges | corners | on the curves | max distance / diagonal | crowding "
             "(closest off-curve) | gaps min - max | gaps outside (at corners) | capacity variance | worst cell "
             "| empty | valence 6 | delta_min | run time | RPD evaluations | load before / after |",
             "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in fe["records"]:
        c = r["criteria"]
        at_corner = sum(1 for o in c["outside"] if o[3])
        lines.append(f"| {r['mesh']} | {r['feature_angle']:g} | {r['feature_edges']} | {r['corners']} | "
                     f"{c['on_curve_samples']} | {c['max_curve_distance']:.0e} | {c['crowding_samples']} "
                     f"({c['closest_off_curve']:.2f}) | {c['gap_min']:.2f} - {c['gap_max']:.2f} | "
                     f"{c['gaps_outside']} of {c['gaps']} ({at_corner}) | {r['capacity_variance']:.1e} | "
                     f"{r['max_rel_capacity_error']:.1e} | {r['empty_cells']} | {r['valence6_percent']:.1f}% | "
                     f"{r['delta_min']:.3f} | {fmt_time(r['wall_seconds'])} | {r['rpd_evaluations']} | "
                     f"{r['load_1min_before']:.1f} / {r['load_1min_after']:.1f} |")
    lines += ["", "(Shared machine: wall-clock times are noisy; the 1-minute load averages are given per run.)", ""]
    return lines


def phases_table(ph, ins):
    """Where one evaluation spends its time (bench/rpd_phases.py) and CGAL's insertion alone
    (bench/cgal_insertion.sh)."""
    out = []
    if ph:
        out += ["Phases of one full evaluation (`bench/rpd_phases.py`, `CAPSCATTER_TRACE=1`, median of "
                f"{ph['repeats']}; 'triangulation' includes CGAL's insertion and the adjacency walks):", "",
                "| sites | threads | CGAL insertion | adjacency | triangulation | neighbour order | clipping | reduction | total |",
                "|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
        for c in ph["cases"]:
            p = c["phases_ms"]
            cells = [p.get(k, 0.0) for k in ("CGAL insertion", "adjacent vertices", "regular triangulation",
                                            "neighbour order", "clipping", "reduction", "total")]
            out.append(f"| {c['n']} | {c['threads']} | " + " | ".join(f"{v:.1f} ms" for v in cells) + " |")
        out.append("")
    if ins:
        out.append("CGAL's `Regular_triangulation_3` range insertion alone on the same kind of points "
                   "(`bench/cgal_insertion.sh`, median): " + "; ".join(
                       f"{c['n']} sites {c['sequential_ms']:.0f} ms sequential, {c['parallel_tag_ms']:.0f} ms "
                       "with `Parallel_tag`" for c in ins["cases"]) + ".")
        out.append("")
    return out


def terrain_tables(tr):
    """Terrains, 1 vs 2 threads and a competing process (bench/terrain_bench.py)."""
    lines = [f"Terrains (`bench/terrain_bench.py`: height fields {tr['width_m']:g} m wide on a {tr['grid']} x "
             f"{tr['grid']} grid, 131K triangles, `bumps_1m` on 1M; random sites, weights 0; one evaluation, "
             f"median of {tr['repeats']}, 1 and 2 threads interleaved; 'competing process': a CPU-bound process pinned "
             f"to one of the {tr['cpu_count']} cores). One RPD evaluation (`capscatter_rpd_evaluate`):", "",
             "| terrain | sites | 1 thread | 2 threads | 2 threads / 1 | displaced / flat (1 thread) | load |",
             "|---|---:|---:|---:|---:|---:|---:|"]
    rpd = tr["rpd"]
    for r1 in (r for r in rpd if r["threads"] == 1):
        r2 = next(r for r in rpd if r["threads"] == 2 and r["terrain"] == r1["terrain"] and r["n"] == r1["n"]
                  and r.get("contention") == r1.get("contention"))
        name = r1["terrain"] + (" + competing process" if r1.get("contention") else "")
        ratio = f"{r1['over_flat']:.2f}" if "over_flat" in r1 else ""
        lines.append(f"| {name} | {r1['n']} | {fmt_time(r1['seconds'])} | {fmt_time(r2['seconds'])} | "
                     f"{r2['seconds'] / r1['seconds']:.2f} | {ratio} | {r1['load_average']:.1f} |")
    lines.append("")
    sm = tr.get("sampler")
    if sm:
        lines += ["Whole sampler (`capscatter sample -n N --seed 1`, wall time of the process, 1 then 2 threads back "
                  "to back; peak resident memory by GNU time):", "",
                  "| surface | triangles | n | extra load | 1 thread | 2 threads | 2 / 1 | RPD evaluations | "
                  "peak memory | worst cell | empty | load |",
                  "|---|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
        for r1 in (r for r in sm if r["threads"] == 1):
            r2 = next((r for r in sm if r["threads"] == 2 and r["surface"] == r1["surface"] and r["n"] == r1["n"]
                       and r["contention"] == r1["contention"]), None)
            t2 = fmt_time(r2["wall_seconds"]) if r2 else ""
            q = f"{r2['wall_seconds'] / r1['wall_seconds']:.2f}" if r2 else ""
            mem = max(r["peak_rss_mb"] or 0 for r in (r1, r2) if r)
            lines.append(f"| {r1['surface']} | {tr['triangles'][r1['surface']]} | {r1['n']} | "
                         f"{'competing process' if r1['contention'] else '-'} | {fmt_time(r1['wall_seconds'])} | {t2} | {q} | "
                         f"{r1['rpd_evaluations']} | {mem:.0f} MB | {r1['max_rel_capacity_error']:.1e} | "
                         f"{r1['empty_cells']} | {r1['load_average']:.1f} |")
        for r in (r for r in sm if r["threads"] == 2 and not any(
                s["threads"] == 1 and s["surface"] == r["surface"] and s["n"] == r["n"] for s in sm)):
            lines.append(f"| {r['surface']} | {tr['triangles'][r['surface']]} | {r['n']} | - |  | "
                         f"{fmt_time(r['wall_seconds'])} |  | {r['rpd_evaluations']} | {r['peak_rss_mb']:.0f} MB | "
                         f"{r['max_rel_capacity_error']:.1e} | {r['empty_cells']} | {r['load_average']:.1f} |")
        lines.append("")
    lines += [f"(Measured on {tr['machine']}, shared with other jobs: 1-minute load average {tr['load_average_at_start']:.1f} "
              f"at the start, {tr['load_average_at_end']:.1f} at the end, and per row above; wall-clock figures "
              "are noisy, the ratios within a row less so.)", ""]
    rerun = tr.get("sampler_rerun")
    if rerun:
        lines[-1:-1] = [f"(The whole-sampler rows are from a later `--sampler-only` run, {rerun['date']} at commit "
                        f"{rerun['commit']}, on {rerun['machine']}: load average {rerun['load_average_at_start']:.1f} "
                        f"at the start, {rerun['load_average_at_end']:.1f} at the end; the RPD rows and the load averages of "
                        "the line above are from the full run before it.)"]
    return lines


def block():
    lines = [BEGIN, ""]
    recs, runs = bc.quality_results()
    machines = {x["machine"] for x in (load("rpd.json"), load("spectral.json")) if x} | {r["machine"] for r in runs}
    lines.append("Machine: " + "; ".join(sorted(machines)) + ". Regenerate everything with "
                 "`bench/run_all.sh` (quick) or `bench/run_all.sh --full`.")
    lines.append("")
    if recs:
        lines += quality_tables(recs, runs)
        for png, cap in (("capacity_variance.png", "capacity variance vs n"), ("time.png", "time vs n"),
                         ("capacity_error.png", "per-sample cell capacity error")):
            if os.path.exists(os.path.join(bc.RESULTS, png)):
                lines.append(f"![{cap}](bench/results/{png})")
        lines.append("")
    r = load("rpd.json")
    if r:
        lines += rpd_table(r)
        if os.path.exists(os.path.join(bc.RESULTS, "rpd_scaling.png")):
            lines += ["![RPD scaling](bench/results/rpd_scaling.png)", ""]
    lines += phases_table(load("rpd_phases.json"), load("cgal_insertion.json"))
    s = load("spectral.json")
    if s:
        lines += spectral_table(s)
        if os.path.exists(os.path.join(bc.RESULTS, "spectral.png")):
            lines += ["![spectra](bench/results/spectral.png)", ""]
    sm = load("sampler.json")
    if sm:
        lines += sampler_tables(sm)
    terrain = load("terrain.json")
    if terrain:
        lines += terrain_tables(terrain)
    adaptive = load("adaptive.json")
    if adaptive:
        lines += adaptive_table(adaptive)
        if os.path.exists(os.path.join(bc.RESULTS, "adaptive.png")):
            lines += ["![adaptive samples coloured by valence (bench/plot_features.py)](bench/results/adaptive.png)", ""]
    features = load("features.json")
    if features:
        lines += feature_table(features)
        if os.path.exists(os.path.join(bc.RESULTS, "features.png")):
            lines += ["![feature-preserving samples coloured by valence, curves in black (bench/plot_features.py)]"
                      "(bench/results/features.png)", ""]
    ad = load("addon.json")
    if ad:
        sec = ad["seconds"]
        lines += [f"Add-on overhead (`bench/addon_overhead.py`, Blender {ad['blender']}): the add-on's own Python "
                  f"work around one {ad['samples']:,}-sample scatter on a {ad['surface_vertices']:,}-vertex "
                  f"terrain (reading the mesh and a vertex-group density, writing the point object, building "
                  f"the node tree, counting the evaluated instances) is {fmt_time(ad['addon_overhead_seconds'])} (target "
                  f"{fmt_time(ad['target_seconds'])}); reading a CORNER color attribute instead takes "
                  f"{fmt_time(sec['read_color_corner'])}. Not overhead: the native sampler itself, "
                  f"{fmt_time(sec['native_sampler (not overhead)'])} for that scene"
                  + (f" (wall clock at a load average of {ad['load_average_1min']:.1f} on "
                     f"{ad['cpu_count']} cores)" if "load_average_1min" in ad else "")
                  + ".", ""]
    p = load("pcf.json")
    if p:
        lines += [f"On the surface ({p['mesh']}, n = {p['n']}, uniform; `bench/pcf.py`): pair correlation "
                  "g(r), r in units of the hexagonal spacing (g = 1 for independent points; blue noise: "
                  "g ~ 0 below the minimum distance, a peak near 1):", "",
                  "| method | g > 0.5 from r = | peak g | at r = |", "|---|---:|---:|---:|"]
        for m in ORDER:
            if m in p["methods"]:
                d = p["methods"][m]
                lines.append(f"| {LABELS[m]} | {d['r_half']:.2f} | {d['peak']:.2f} | {d['peak_r']:.2f} |")
        lines.append("")
        if os.path.exists(os.path.join(bc.RESULTS, "pcf.png")):
            lines += ["![pair correlation on bunny00](bench/results/pcf.png)", ""]
    lines.append(END)
    return "\n".join(lines) + "\n"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--readme")
    args = ap.parse_args()
    text = block()
    if not args.readme:
        sys.stdout.write(text)
        return
    with open(args.readme) as f:
        doc = f.read()
    a, b = doc.find(BEGIN), doc.find(END)
    if a < 0 or b < a:
        sys.exit(f"make_readme_tables: {args.readme} lacks the {BEGIN} ... {END} markers")
    doc = doc[:a] + text.rstrip("\n") + doc[b + len(END):]
    with open(args.readme, "w") as f:
        f.write(doc)


if __name__ == "__main__":
    main()
