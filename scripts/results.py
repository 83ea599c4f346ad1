"""Regenerates docs/results.md from scratch: runs the segmentation on the real CT and the
phantom, the pipeline on the real left kidney, validate, the solver benchmark with its Bullet
peer, the kidney's hybrid against its surface alone, the real-time loop, and Python's cost per
step against C++'s; writes each figure with the command that made it, the machine and the date.

    python3 scripts/results.py [--out DIR] [--only SECTION,...] [--quick]
    python3 scripts/results.py check        # the README's headline table against the page
    python3 scripts/results.py selftest     # the check catches a changed headline value
    python3 scripts/results.py render       # the page and the README's table from results.json

It is long work (about an hour on a 2-core machine): a script, not a CI step. --only reruns some
sections and keeps the others' figures (docs/results.json holds every figure with its command,
machine and date). --quick shortens the benchmarks (for checking the script itself; its figures
are not the page's). The output of every run stays in --out (default /tmp/medspring-results).
The README's headline table is rewritten from the page's figures named in HEADLINE."""

import argparse
import datetime
import json
import os
import pathlib
import platform
import re
import shlex
import shutil
import subprocess
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent
CLI = ROOT / "build" / "bin" / "medspring"
DATA = ROOT.parent / "shared" / "data" / "abdomen_ct_3mm"
SEED_LEFT = "-78.1,125.6,357.4"
SEED_RIGHT_VOXEL = "82.52,40.26,83.79"


def machine():
    cpu = "unknown CPU"
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    mem = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 2**30
    return f"{os.cpu_count()} cores ({cpu}), {mem:.0f} GiB, {platform.system()} {platform.release()}"


class Page:
    """The figures of this run, as rows of {section, figure, value, command, machine, date}."""

    def __init__(self, out):
        self.out = out
        self.rows = []
        self.machine = machine()
        self.date = datetime.date.today().isoformat()

    def run(self, args, json_out=True, cwd=None, env=None):
        shown = " ".join(shlex.quote(str(a)) for a in args)
        shown = shown.replace(str(ROOT) + "/", "").replace(str(DATA.parent.parent), "../shared")
        print("results:", shown, flush=True)
        r = subprocess.run([str(a) for a in args], capture_output=True, text=True, cwd=cwd, env=env)
        if r.returncode != 0:
            sys.exit(f"results: failed ({r.returncode}): {shown}\n{r.stderr[-3000:]}")
        return (json.loads(r.stdout) if json_out else r.stdout), shown

    def add(self, section, figure, value, command):
        self.rows.append({"section": section, "figure": figure, "value": value, "command": command,
                          "machine": self.machine, "date": self.date})


def seg_row(page, name, args):
    out = page.out / ("seg_" + re.sub(r"\W+", "_", name))
    _, cmd = page.run([CLI, "-q", "segment", *args, "--out", out], json_out=False)
    j = json.load(open(out / "segment.json"))
    page.add("Segmentation", f"{name}: Dice", f"{j['dice']:.3f}", cmd)
    page.add("Segmentation", f"{name}: mean surface distance", f"{j['mean_surface_distance_mm']:.2f} mm", cmd)
    page.add("Segmentation", f"{name}: HD95", f"{j['hausdorff95_mm']:.1f} mm", cmd)
    page.add("Segmentation", f"{name}: vertices", str(j["vertices"]), cmd)
    if "grow_iterations" in j:  # a label map's fit has no growth phase
        page.add("Segmentation", f"{name}: iterations of growth / of refinement",
                 f"{j['grow_iterations']} / {j['iterations'] - j['grow_iterations']}", cmd)
    page.add("Segmentation", f"{name}: edge-length CV", f"{j['edge_length_cv']:.3f}", cmd)
    page.add("Segmentation", f"{name}: vertices of valence six", f"{100 * j['valence6_fraction']:.0f}%", cmd)
    ready = j["simulation_ready"]
    b = ready["balloon"]
    page.add("Segmentation", f"{name}: the balloon's own mesh (before resampling and any final remesh), edge-length CV / valence six",
             f"{b['edge_length_cv']:.3f} / {100 * b['valence6_fraction']:.0f}%", cmd)
    page.add("Segmentation", f"{name}: final remesh", "yes" if ready["final_remesh"] else "no", cmd)


def segmentation(page, quick):
    ct, left = DATA / "ct.nii.gz", DATA / "kidney_left_mask.nii.gz"
    seg_row(page, "left kidney, seed", ["--image", ct, f"--seed-ras={SEED_LEFT}", "--reference", left])
    seg_row(page, "right kidney, seed", ["--image", ct, "--seed-voxel", SEED_RIGHT_VOXEL,
                                         "--reference", DATA / "kidney_right_mask.nii.gz"])
    seg_row(page, "left kidney, 458 vertices", ["--image", ct, f"--seed-ras={SEED_LEFT}", "--vertices", "458",
                                                "--reference", left])
    seg_row(page, "left kidney, 458 vertices, the paper's 150 iterations",
            ["--image", ct, f"--seed-ras={SEED_LEFT}", "--vertices", "458", "--max-iterations", "150",
             "--no-convergence-stop", "--reference", left])
    lab = DATA / "seg_total_v2_fast.nii.gz"
    seg_row(page, "left kidney, label map", ["--label-map", lab, "--label", "3", "--reference", lab,
                                             "--reference-label", "3"])
    seg_row(page, "liver, label map", ["--label-map", lab, "--label", "5", "--reference", lab,
                                       "--reference-label", "5"])


def pipeline(page, quick):
    out = page.out / "kl"
    _, cmd = page.run([CLI, "-q", "pipeline", "--image", DATA / "ct.nii.gz", f"--seed-ras={SEED_LEFT}",
                       "--reference", DATA / "kidney_left_mask.nii.gz", "--out", out], json_out=False)
    j = json.load(open(out / "pipeline.json"))
    page.add("Pipeline", "left kidney: surface points / atoms",
             f"{j['hybrid']['surface_points']} / {j['hybrid']['atoms']}", cmd)
    for name, runs in j["scenarios"].items():
        for model in ("hybrid", "surface_only"):
            r = runs[model]
            label = f"{name}, {model.replace('_', '-')}"
            page.add("Pipeline", f"{label}: lowest volume ratio", f"{r['min_volume_ratio']:.3f}", cmd)
            page.add("Pipeline", f"{label}: most inverted triangles", str(r["max_inverted_triangles"]), cmd)
            if r.get("return_to_rest_s") is not None and r["last_release_s"] > 0:
                page.add("Pipeline", f"{label}: back to rest", f"{r['return_to_rest_s']:.2f} s", cmd)
        h, s = runs["hybrid"], runs["surface_only"]
        page.add("Pipeline", f"{name}: steps/s of the solver alone, hybrid / surface-only (ratio)",
                 f"{h['steps_per_second']:.0f} / {s['steps_per_second']:.0f} "
                 f"({h['steps_per_second'] / s['steps_per_second']:.2f})", cmd)
        page.add("Pipeline", f"{name}: steps/s with frames written, hybrid / surface-only (ratio)",
                 f"{h['steps'] / h['wall_seconds']:.0f} / {s['steps'] / s['wall_seconds']:.0f} "
                 f"({(h['steps'] / h['wall_seconds']) / (s['steps'] / s['wall_seconds']):.2f})", cmd)
    demo = page.out / "demo"
    _, dcmd = page.run([CLI, "-q", "demo", "--out", demo], json_out=False)
    d = json.load(open(demo / "pipeline.json"))
    page.add("Pipeline", "phantom (demo): Dice", f"{d['segment']['dice']:.3f}", dcmd)
    gf = d["scenarios"]["global-force"]
    page.add("Pipeline", "phantom global-force: lowest volume ratio, hybrid / surface-only",
             f"{gf['hybrid']['min_volume_ratio']:.3f} / {gf['surface_only']['min_volume_ratio']:.3f}", dcmd)


def kidney(page, quick):
    """The pipeline's folder on the real left kidney (its models), made first where missing."""
    if not (page.out / "kl" / "hybrid.json").exists():
        pipeline(page, quick)
    return page.out / "kl"


def validation(page, quick):
    model = kidney(page, quick) / "hybrid.json"
    out = page.out / "validate"
    j, cmd = page.run([CLI, "-q", "validate", "--model", model, "--out", out, "--threads", "2", "--json"])
    sup = j["support"]
    page.add("Validation", "support patch (all three models): pole, points, area, stiffness",
             f"{sup['pole']}, {sup['points']}, {sup['area_mm2']:.0f} mm^2, {sup['stiffness_n_per_m']:.0f} N/m "
             f"(FEM {sup['fem_stiffness_n_per_m']:.0f} N/m on {sup['fem_nodes']} nodes)", cmd)
    g = j["global_force"]
    page.add("Validation", "global-force: force; the FEM's push, target / floor; peak",
             f"{g['force_n']:.3g} N; {g['push_mm']:.1f} mm, {g['target_push_mm']:.1f} / {g['floor_push_mm']:.1f} mm; "
             f"{g['peak_mm']:.1f} mm", cmd)
    for name, s in j["scenarios"].items():
        for m in ("hybrid", "surface_only"):
            page.add("Validation", f"{name}, {m.replace('_', '-')}: RMS / max error over the FEM's peak",
                     f"{100 * s[m]['rms_error_rel']:.1f}% / {100 * s[m]['max_error_rel']:.1f}%", cmd)
        page.add("Validation", f"{name}: the FEM's peak displacement", f"{s['peak_fem_mm']:.1f} mm", cmd)
        page.add("Validation", f"{name}: the push or travel, FEM / hybrid / surface-only",
                 " / ".join(f"{s[m]['displacement_mm']:.1f} mm" for m in ("fem", "hybrid", "surface_only")), cmd)
        page.add("Validation", f"{name}: volume change, FEM / hybrid / surface-only",
                 " / ".join(f"{100 * s[m]['volume_change']:.2f}%" for m in ("fem", "hybrid", "surface_only")), cmd)
        page.add("Validation", f"{name}: a scored state crosses itself, FEM / hybrid / surface-only",
                 " / ".join("yes" if s["self_intersecting"][m] else "no" for m in ("fem", "hybrid", "surface_only")),
                 cmd)
        page.add("Validation", f"{name}: every solve converged, FEM / hybrid / surface-only",
                 " / ".join("yes" if s["converged"][m] else "no" for m in ("fem", "hybrid", "surface_only")), cmd)
        if "grasp_area_mm2" in s:
            a = s["grasp_area_mm2"]
            page.add("Validation", f"{name}: grasped area, FEM / spring models",
                     f"{a['fem']:.1f} / {a['hybrid']:.1f} mm^2", cmd)
    iso, icmd = page.run([CLI, "-q", "validate", "--model", model, "--out", page.out / "validate_isochoric",
                          "--threads", "2", "--material", "neo-hookean-isochoric", "--scenario", "global-force",
                          "--json"])
    page.add("Validation", "global-force: the FEM's volume change, compressible / isochoric neo-Hookean",
             f"{100 * j['scenarios']['global-force']['fem']['volume_change']:.2f}% / "
             f"{100 * iso['scenarios']['global-force']['fem']['volume_change']:.2f}%", icmd)


def bench(page, quick):
    seconds = "0.2" if quick else "1"
    sizes = "642,2562" if quick else "642,2562,10242,40962"
    j, cmd = page.run([CLI, "-q", "bench", "--sizes", sizes, "--threads", "1,2,0", "--engines", "chebyshev,bullet",
                       "--seconds", seconds, "--json", "--no-accuracy"])
    by = {}
    for r in j:
        by[(r["vertices"], r["solver"], r["threads"])] = r
    for v in sorted({r["vertices"] for r in j}):
        cheb, bullet = by.get((v, "chebyshev", 1)), by.get((v, "bullet-pbd", 1))
        if cheb:
            page.add("Speed", f"{v} vertices: chebyshev steps/s, 1 thread", f"{cheb['steps_per_second']:.0f}", cmd)
        two = by.get((v, "chebyshev", 2))
        if two:
            page.add("Speed", f"{v} vertices: chebyshev steps/s, 2 threads", f"{two['steps_per_second']:.0f}", cmd)
        chosen = by.get((v, "chebyshev", 0))
        if chosen:
            page.add("Speed", f"{v} vertices: chebyshev steps/s, threads the solver chooses",
                     f"{chosen['steps_per_second']:.0f}", cmd)
        if bullet:
            page.add("Speed", f"{v} vertices: Bullet steps/s", f"{bullet['steps_per_second']:.0f}", cmd)
        if cheb and bullet:
            ratio = sorted(a / b for a, b in zip(cheb["batch_rates"], bullet["batch_rates"]))[len(cheb["batch_rates"]) // 2]
            page.add("Speed", f"{v} vertices: chebyshev / Bullet", f"{ratio:.2f}", cmd)


def roofline(page, quick):
    j, cmd = page.run([CLI, "-q", "bench", "--roofline", "--sizes", "642,2562" if quick else "642,2562,10242,40962",
                       "--seconds", "0.2" if quick else "1", "--json"])
    m = j["machine"]
    page.add("Roofline", "memory bandwidth (STREAM triad, 192 MiB), 1 / 2 threads",
             f"{m['triad_gbs_1_thread']:.1f} / {m['triad_gbs_2_threads']:.1f} GB/s", cmd)
    page.add("Roofline", "FMA peak of one core, AVX2 / AVX-512",
             f"{m['fma_gflops_avx2']:.1f} / {m['fma_gflops_avx512']:.1f} GFLOP/s", cmd)
    for r in j["rows"]:
        v = r["vertices"]
        page.add("Roofline", f"{v} vertices: operations and bytes streamed per spring",
                 f"{r['flops'] / r['springs']:.1f} / {r['bytes_streamed'] / r['springs']:.1f}", cmd)
        page.add("Roofline", f"{v} vertices: one iteration", f"{1e6 * r['seconds_per_iteration']:.1f} us", cmd)
        page.add("Roofline", f"{v} vertices: GFLOP/s, GB/s streamed, the triad's GB/s over its working set",
                 f"{r['gflops']:.2f}, {r['gbs_streamed']:.1f}, {r['working_set_bandwidth_gbs']:.1f}", cmd)
        page.add("Roofline", f"{v} vertices: bound, and the share of it reached",
                 f"{r['bound']}, {100 * r['gflops'] / r['bound_gflops']:.0f}%", cmd)


def kidney_speed(page, quick):
    kl = kidney(page, quick)
    hybrid, alone = kl / "hybrid.json", kl / "surface_only.json"
    j, cmd = page.run([CLI, "-q", "bench", "--models", f"{hybrid},{alone}", "--engines", "chebyshev",
                       "--threads", "1", "--seconds", "0.5" if quick else "2", "--tolerance", "5e-6",
                       "--no-accuracy", "--json"])
    h = next(r for r in j if r["model"].startswith("hybrid"))
    s = next(r for r in j if r["model"].startswith("surface_only"))
    ratio = sorted(a / b for a, b in zip(h["batch_rates"], s["batch_rates"]))[len(h["batch_rates"]) // 2]
    page.add("Kidney speed", "kidney hybrid: steps/s at the presets' tolerance, 1 thread", f"{h['steps_per_second']:.0f}", cmd)
    page.add("Kidney speed", "kidney surface-only: steps/s at the presets' tolerance, 1 thread",
             f"{s['steps_per_second']:.0f}", cmd)
    page.add("Kidney speed", "kidney hybrid / surface-only steps/s", f"{ratio:.2f}", cmd)


def loop(page, quick):
    model = kidney(page, quick) / "hybrid.json"
    j, cmd = page.run([CLI, "-q", "loop-bench", "--model", model, "--seconds", "2" if quick else "10",
                       "--search", "1000,2000,4000,6000,8000,12000", "--search-seconds", "1" if quick else "2",
                       "--json"])
    r = j["run"]
    page.add("Real-time loop", "1 kHz lateness p50 / p99 / p99.9 / max (negative: before the deadline)",
             f"{r['lateness_p50_us']:.0f} / {r['lateness_p99_us']:.0f} / {r['lateness_p999_us']:.0f} / "
             f"{r['lateness_max_us']:.0f} us", cmd)
    page.add("Real-time loop", "1 kHz ticks missed", f"{r['missed']} of {r['ticks']}", cmd)
    page.add("Real-time loop", "highest rate with p99 lateness within 10% of its period",
             f"{j['highest_rate_hz']:.0f} Hz", cmd)


def python_cost(page, quick):
    model = kidney(page, quick) / "hybrid.json"
    steps = "500" if quick else "5000"
    python = "/usr/bin/python3" if os.path.exists("/usr/bin/python3") else sys.executable  # Debian's, with numpy
    j, cmd = page.run([python, ROOT / "scripts" / "python_step_cost.py", model, steps],
                      env={**os.environ, "PYTHONPATH": str(ROOT / "build" / "python")})
    page.add("Embedding", "kidney hybrid: C++ step() + positions", f"{j['cpp_us']:.1f} us", cmd)
    page.add("Embedding", "kidney hybrid: Python step() + positions(out=)", f"{j['python_us']:.1f} us", cmd)
    page.add("Embedding", "Python / C++ cost per step", f"{j['ratio']:.2f}", cmd)


def hot_spots(report, top=6):
    """The `top` functions of a `perf report --stdio --sort symbol` with their shares, names short."""
    spots = []
    for line in report.splitlines():
        m = re.match(r"\s*([\d.]+)%\s+(?:\S+\s+)?\[[.k]\]\s+(.+?)\s*$", line)
        if not m or m.group(2).startswith(("pvm_", "_raw_", "exc_", "asm_")):
            continue
        name = re.sub(r"\s+-\s+-$", "", m.group(2))  # perf's empty columns
        name = re.sub(r"medspring::|\(anonymous namespace\)::|bench::", "", name)
        name = re.sub(r"<(\d), [^>]*>", r"<\1>", name)  # a kernel's stencil size, not its flags
        name = re.sub(r"<(?!\d>).*", "", re.sub(r"\(.*", "", name))  # no other template arguments
        spots.append(f"{name} {float(m.group(1)):.0f}%")
        if len(spots) == top:
            break
    return ", ".join(spots)


def profile(page, quick):
    """Where a step's time goes: perf's samples of the bench's stepping (recording starts after
    the setup, which --delay skips), the functions with the largest shares."""
    if not shutil.which("perf"):
        sys.exit("results: the profile section needs perf (Debian's linux-perf)")
    kl = kidney(page, quick)
    seconds = "0.5" if quick else "2"
    cases = [("642 vertices, chebyshev, 1 thread", 300, ["--sizes", "642"]),
             ("40962 vertices, chebyshev, 1 thread", 5000, ["--sizes", "40962"]),
             ("kidney hybrid, the presets' tolerance", 300,
              ["--models", kl / "hybrid.json", "--tolerance", "5e-6"]),
             ("kidney surface-only, the presets' tolerance", 300,
              ["--models", kl / "surface_only.json", "--tolerance", "5e-6"])]
    for name, delay_ms, args in cases:
        data = page.out / "perf.data"
        _, cmd = page.run(["perf", "record", "-q", "-F", "2000", "-D", str(delay_ms), "-o", data, "--", CLI, "-q",
                           "bench", *args, "--engines", "chebyshev", "--threads", "1", "--seconds", seconds,
                           "--no-accuracy"], json_out=False)
        report, _ = page.run(["perf", "report", "-i", data, "--stdio", "--no-children", "--sort", "symbol"],
                             json_out=False)
        page.add("Profile", f"{name}: largest shares of the time", hot_spots(report), cmd)


SECTION_TITLES = {"segmentation": "Segmentation", "pipeline": "Pipeline", "validation": "Validation",
                  "bench": "Speed", "roofline": "Roofline", "kidney": "Kidney speed", "loop": "Real-time loop", "python": "Embedding",
                  "profile": "Profile"}
SECTIONS = {"segmentation": segmentation, "pipeline": pipeline, "validation": validation, "bench": bench, "roofline": roofline,
            "kidney": kidney_speed, "loop": loop, "python": python_cost, "profile": profile}


# The README's headline table: (section, figure) of the page, in this order.
HEADLINE = [
    ("Segmentation", "left kidney, seed: Dice"),
    ("Pipeline", "global-force, hybrid: lowest volume ratio"),
    ("Pipeline", "global-force, surface-only: lowest volume ratio"),
    ("Kidney speed", "kidney hybrid: steps/s at the presets' tolerance, 1 thread"),
    ("Speed", "10242 vertices: chebyshev / Bullet"),
    ("Real-time loop", "1 kHz lateness p50 / p99 / p99.9 / max (negative: before the deadline)"),
    ("Embedding", "Python / C++ cost per step"),
]
README = ROOT / "README.md"
HEAD_BEGIN = "<!-- headline: written by scripts/results.py from docs/results.md; do not edit by hand -->"
HEAD_END = "<!-- headline: end -->"


def merged_rows(previous, rows, rerun):
    """The previous figures of sections not rerun, then this run's, in SECTIONS' order."""
    kept = [r for r in previous if r["section"] not in rerun]
    order = {title: i for i, title in enumerate(SECTION_TITLES.values())}
    return sorted(kept + rows, key=lambda r: order.get(r["section"], len(order)))


def page_text(rows):
    """Sections, and in each the figures grouped under the command that made them."""
    lines = ["# Results", "",
             "Every figure on this page comes from `scripts/results.py`, which runs the commands",
             "shown and writes the page from their output: rerun it to bring the page up to date",
             "(`/usr/bin/python3 scripts/results.py`, about an hour on two cores). Each table",
             "follows the command that made it, with the machine it ran on and the date.", ""]
    section = group = None
    for r in rows:
        if r["section"] != section:
            lines += ["", f"## {r['section']}", ""]
            section, group = r["section"], None
        if (r["command"], r["machine"], r["date"]) != group:
            lines += ["", f"`{r['command']}`", "", f"Machine: {r['machine']}. Date: {r['date']}.", "",
                      "| figure | value |", "|---|---|"]
            group = (r["command"], r["machine"], r["date"])
        lines.append(f"| {r['figure']} | {r['value']} |")
    return re.sub(r"\n{3,}", "\n\n", "\n".join(lines) + "\n")


def headline_table(rows):
    by = {(r["section"], r["figure"]): r for r in rows}
    lines = ["| figure | value | measured |", "|---|---|---|"]
    for key in HEADLINE:
        if key in by:
            r = by[key]
            lines.append(f"| {r['figure']} | {r['value']} | {r['date']}, [results](docs/results.md) |")
    return "\n".join(lines)


def write_readme(rows):
    text = README.read_text()
    a, b = text.index(HEAD_BEGIN) + len(HEAD_BEGIN), text.index(HEAD_END)
    README.write_text(text[:a] + "\n" + headline_table(rows) + "\n" + text[b:])


def parse_page(text):
    """(section, figure) -> (value, command, machine, date) from a page that page_text() wrote."""
    figures, section, command, stamp = {}, None, None, None
    for line in text.splitlines():
        if line.startswith("## "):
            section = line[3:]
        elif line.startswith("`") and line.endswith("`"):
            command, stamp = line.strip("`"), None
        elif line.startswith("Machine: "):
            stamp = line
        elif line.startswith("| ") and not line.startswith("| figure") and section:
            figure, value = [c.strip() for c in line.strip("|").split("|")][:2]
            figures[(section, figure)] = (value, command, stamp)
    return figures


def check(readme, page):
    """Each headline figure is on the page, with the same value, under a command, a machine and a
    date; every table on the page has all three. Returns the problems found."""
    figures = parse_page(page.read_text())
    problems = [f"{page}: {s} / {f}: no command, machine and date above it"
                for (s, f), (_, cmd, stamp) in figures.items() if not cmd or not stamp]
    text = readme.read_text()
    if HEAD_BEGIN not in text or HEAD_END not in text:
        return problems + [f"{readme}: the headline table's markers are missing"]
    table = text[text.index(HEAD_BEGIN):text.index(HEAD_END)].splitlines()[3:]
    wanted = {f: s for s, f in HEADLINE}
    for line in table:
        figure, value = [c.strip() for c in line.strip("|").split("|")][:2]
        key = (wanted.get(figure), figure)
        if key not in figures:
            problems.append(f"{readme}: headline figure '{figure}' is not on {page}")
        elif figures[key][0] != value:
            problems.append(f"{readme}: '{figure}' is {value} but {page} says {figures[key][0]}")
    if not table:
        problems.append(f"{readme}: the headline table is empty")
    return problems


def selftest(readme, page):
    """The check catches a headline value that is not the page's: one changed value must fail."""
    import tempfile
    text = readme.read_text()
    begin = text.index(HEAD_BEGIN)
    row = text.index("\n| ", text.index("|---|", begin)) + 1
    cells = text[row:text.index("\n", row)].split("|")
    cells[2] = " " + cells[2].strip() + "0 "
    with tempfile.NamedTemporaryFile("w", suffix=".md", delete=False) as f:
        f.write(text[:row] + "|".join(cells) + text[text.index("\n", row):])
    problems = check(pathlib.Path(f.name), page)
    os.unlink(f.name)
    return problems


def main():
    if sys.argv[1:2] == ["selftest"]:
        readme = pathlib.Path(sys.argv[2]) if len(sys.argv) > 2 else README
        page = pathlib.Path(sys.argv[3]) if len(sys.argv) > 3 else ROOT / "docs" / "results.md"
        caught = selftest(readme, page)
        print("\n".join(caught) or "results: a changed headline value went unnoticed")
        sys.exit(0 if caught else 1)
    if sys.argv[1:2] == ["render"]:  # the page and the README's table again from results.json
        page = ROOT / "docs" / "results.md"
        rows = json.loads(page.with_suffix(".json").read_text())
        page.write_text(page_text(rows))
        write_readme(rows)
        return
    if sys.argv[1:2] == ["check"]:
        readme = pathlib.Path(sys.argv[2]) if len(sys.argv) > 2 else README
        page = pathlib.Path(sys.argv[3]) if len(sys.argv) > 3 else ROOT / "docs" / "results.md"
        problems = check(readme, page)
        print("\n".join(problems) or f"results: {readme}'s headline figures are on {page}")
        sys.exit(1 if problems else 0)
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default="/tmp/medspring-results")
    p.add_argument("--only", default=",".join(SECTIONS))
    p.add_argument("--quick", action="store_true")
    p.add_argument("--page", default=str(ROOT / "docs" / "results.md"))
    a = p.parse_args()
    if not CLI.exists():
        sys.exit(f"results: {CLI} is missing; build first (bash scripts/build.sh)")
    page = Page(pathlib.Path(a.out))
    page.out.mkdir(parents=True, exist_ok=True)
    names = a.only.split(",")
    for name in names:
        if name not in SECTIONS:
            sys.exit(f"results: --only {name}: expected some of {', '.join(SECTIONS)}")
    t0 = time.time()
    for name in names:
        SECTIONS[name](page, a.quick)
    store = pathlib.Path(a.page).with_suffix(".json")
    previous = json.loads(store.read_text()) if store.exists() else []
    rows = merged_rows(previous, page.rows, {SECTION_TITLES[n] for n in names})
    store.write_text(json.dumps(rows, indent=1) + "\n")
    pathlib.Path(a.page).write_text(page_text(rows))
    if pathlib.Path(a.page).resolve() == (ROOT / "docs" / "results.md").resolve():
        write_readme(rows)
    print(f"results: wrote {a.page} ({len(page.rows)} new figures, {len(rows)} in all, "
          f"{time.time() - t0:.0f} s)")


if __name__ == "__main__":
    main()
