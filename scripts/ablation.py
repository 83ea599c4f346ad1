#!/usr/bin/python3
"""What each of medspring's departures from the paper's model does, measured (an ablation).

Builds the paper's hybrid (`build --paper`), the paper's surface-only model, each of
medspring's additions switched on alone on top of the paper's hybrid, today's default hybrid
and surface-only models, and the paper's surface-only model given the hybrid's volume term;
tunes each hybrid to the pipeline's target (the calibrator; each surface-only model takes its
hybrid's surface scale); runs the four scenarios on every model, each resolved on its hybrid
(the global force pushes that hybrid's top down a third of its height) and run as resolved on
its surface-only model, as `medspring pipeline` does; and writes a table (CSV and markdown)
and a figure.

  run     --cases kidney,phantom --out DIR [--variants ...] [--scenarios ...] [--validate]
          builds and runs everything: DIR/ablation.csv, DIR/ablation.md, DIR/ablation.png
          (--csv, --markdown, --figure put them elsewhere, e.g. docs/)
  render  CSV                 the markdown table of a CSV, on standard output
  check   CSV DOC             exit 1 unless DOC's table (between its ablation markers) is CSV's
  figure  CSV PNG             the figure of a CSV
  smoke   --out DIR           one small case end to end: the phantom, the paper's hybrid, grasp

Run it with Debian's /usr/bin/python3 (matplotlib for the figure). `--validate` adds each
model's error against the finite-element reference (`medspring validate`, minutes per model);
without it the column reads "not run".
"""
import argparse
import csv
import io
import json
import math
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
SHARED = os.path.join(ROOT, "..", "shared", "data")

# The cases: a CT with a seed (RAS), or the generated phantom (its seed from phantom.json).
CASES = {
    "kidney": {
        "title": "left kidney, abdominal CT (3 mm)",
        "image": os.path.join(SHARED, "abdomen_ct_3mm", "ct.nii.gz"),
        "seed_ras": "-78.1,125.6,357.4",
    },
    "phantom": {"title": "kidney phantom (`medspring phantom`)", "phantom": True},
}

# The hybrid's default bulk modulus (HybridOptions::volume_modulus): E 5 kPa, nu 0.45.
BULK_MODULUS = repr(5e3 / (3 * (1 - 2 * 0.45)))

# id, label, build flags, kind, the hybrid whose surface scale a surface-only model takes.
VARIANTS = [
    ("paper-hybrid", "the paper's hybrid", ["--paper"], "hybrid", None),
    ("paper-surface", "the paper's surface only", ["--paper", "--surface-only"], "surface",
     "paper-hybrid"),
    ("paper+ties", "+ ties (2 per point)", ["--paper", "--ties-per-point", "2"], "hybrid", None),
    ("paper+oriented-ties", "+ oriented ties", ["--paper", "--oriented-ties"], "hybrid", None),
    ("paper+skeleton-bending", "+ skeleton bending", ["--paper", "--skeleton-bending"], "hybrid",
     None),
    ("paper+volume", "+ volume term", ["--paper", "--bulk-modulus", BULK_MODULUS], "hybrid", None),
    ("paper+atom-return-springs", "+ atom return springs", ["--paper", "--atom-return-springs"],
     "hybrid", None),
    ("paper+isotropic-dampers", "+ isotropic dampers", ["--paper", "--damper-mode", "along-spring"],
     "hybrid", None),
    ("default-hybrid", "today's default hybrid", [], "hybrid", None),
    ("default-surface", "today's surface only", ["--surface-only"], "surface", "default-hybrid"),
    ("paper-surface+volume", "the paper's surface + volume term",
     ["--paper", "--surface-only", "--bulk-modulus", BULK_MODULUS], "surface", "paper-hybrid"),
]
SCENARIOS = ["global-force", "grasp", "release", "probe"]
# The pipeline's tuning target: 1.25 N into the anterior pole within 10 mm settles 5 mm (+-5%).
TUNE = ["--method", "calibrate", "--force-n", "0,1.25,0", "--radius-mm", "10", "--min-mm", "4.75",
        "--max-mm", "5.25"]

COLUMNS = ["case", "variant", "kind", "scenario", "min_volume_ratio", "max_inverted_triangles",
           "max_self_intersections", "return_to_rest_s", "steps_per_second", "surface_scale",
           "interior_scale", "force_n", "fem_rms_error_rel"]
BEGIN = "<!-- ablation table: rendered from docs/ablation.csv by scripts/ablation.py render -->"
END = "<!-- end of the ablation table -->"


def log(msg):
    print("ablation: " + msg, file=sys.stderr, flush=True)


def medspring(binary, *args):
    cmd = [binary, "-q"] + [str(a) for a in args]
    r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if r.returncode != 0:
        sys.exit("ablation: failed: %s\n%s" % (" ".join(cmd), r.stderr.strip()))
    return r.stdout


def read_json(path):
    with open(path) as f:
        return json.load(f)


def prepare_case(binary, name, out):
    """The case's surface and medial representation, as the pipeline makes them."""
    case = CASES[name]
    image, seed = case.get("image"), case.get("seed_ras")
    if case.get("phantom"):
        medspring(binary, "phantom", "--out", os.path.join(out, "phantom"))
        seed = ",".join("%.3f" % c for c in
                        read_json(os.path.join(out, "phantom", "phantom.json"))["kidney_center_ras_mm"])
        image = os.path.join(out, "phantom", "ct.nii.gz")
    if not os.path.exists(image):
        sys.exit("ablation: %s: no image at %s" % (name, image))
    seg, med = os.path.join(out, "segment"), os.path.join(out, "medial")
    medspring(binary, "segment", "--image", image, "--seed-ras=" + seed, "--vertices", "458",
              "--out", seg)
    medspring(binary, "medial", "--mask", os.path.join(seg, "mask.nii.gz"), "--surface",
              os.path.join(seg, "surface.ply"), "--out", med)
    return os.path.join(seg, "surface.ply"), os.path.join(med, "medial.json")


def build_and_tune(binary, variants, surface, medial, out, tune):
    """Builds every variant and tunes the hybrids; returns {id: (model file, scales)}."""
    models, scales = {}, {}
    for vid, _, flags, kind, _ in variants:
        built = os.path.join(out, "untuned", vid + ".json")
        os.makedirs(os.path.dirname(built), exist_ok=True)
        args = ["build", "--surface", surface, "--out", built] + flags
        if kind == "hybrid":
            args += ["--medial", medial]
        medspring(binary, *args)
        models[vid] = built
    for vid, _, _, kind, pair in variants:
        tdir = os.path.join(out, "tune", vid)
        if kind == "hybrid" and tune:
            log("tuning " + vid)
            medspring(binary, "tune", "--model", models[vid], "--out", tdir, *TUNE)
        elif kind == "surface" and tune and pair in scales:
            medspring(binary, "tune", "--model", models[vid], "--out", tdir, "--scales",
                      "%r,1" % scales[pair][0])
        else:
            scales[vid] = (1.0, 1.0)
            continue
        chosen = read_json(os.path.join(tdir, "tune.json"))["chosen"]
        scales[vid] = (chosen["surface_scale"], chosen["interior_scale"])
        models[vid] = os.path.join(tdir, "tuned_model.json")
    return {vid: (models[vid], scales[vid]) for vid in models}


def validate_errors(binary, models, variants, scenarios, out):
    """Each model's RMS surface error against the FEM over its peak, per scenario."""
    errors = {}
    reference = {"hybrid": models["paper-hybrid"][0] if "paper-hybrid" in models else None,
                 "surface": models["paper-surface"][0] if "paper-surface" in models else None}
    for vid, _, _, kind, _ in variants:
        hybrid = models[vid][0] if kind == "hybrid" else reference["hybrid"]
        surf = models[vid][0] if kind == "surface" else reference["surface"]
        if hybrid is None or surf is None:
            continue
        vdir = os.path.join(out, "validate", vid)
        args = ["validate", "--model", hybrid, "--surface-only", surf, "--out", vdir]
        for s in scenarios:
            if s != "release":
                args += ["--scenario", s]
        log("validating " + vid)
        medspring(binary, *args)
        doc = read_json(os.path.join(vdir, "validation.json"))
        key = "hybrid" if kind == "hybrid" else "surface_only"
        for s, sj in doc.get("scenarios", {}).items():
            errors[(vid, s)] = sj[key]["rms_error_rel"]
    return errors


def run_case(binary, name, out, variants, scenarios, tune, validate):
    log("%s: segment and medial" % name)
    surface, medial = prepare_case(binary, name, out)
    models = build_and_tune(binary, variants, surface, medial, out, tune)
    errors = validate_errors(binary, models, variants, scenarios, out) if validate else {}
    rows = []
    for s in scenarios:
        for vid, _, _, kind, pair in variants:
            model, (ss, si) = models[vid]
            sdir = os.path.join(out, "simulate", s, vid)
            # A hybrid resolves the preset (the global force is sized for it); its surface-only
            # model runs the scenario as resolved.
            scenario = os.path.join(out, "simulate", s, pair, "scenario.json") if pair else s
            log("%s: %s on %s" % (name, s, vid))
            medspring(binary, "simulate", "--model", model, "--scenario", scenario, "--out", sdir,
                      "--frame-every", "-1")
            sm = read_json(os.path.join(sdir, "summary.json"))
            forces = [math.sqrt(sum(c * c for c in act["force_n"])) for act in
                      read_json(os.path.join(sdir, "scenario.json")).get("actions", [])
                      if act.get("type") == "force"]
            released = sm.get("last_release_s", 0) > 0 and sm.get("return_to_rest_s", -1) >= 0
            err = errors.get((vid, s))
            rows.append({
                "case": name, "variant": vid, "kind": kind, "scenario": s,
                "min_volume_ratio": "%.4f" % sm["min_volume_ratio"],
                "max_inverted_triangles": str(sm["max_inverted_triangles"]),
                "max_self_intersections": str(sm["max_self_intersections"]),
                "return_to_rest_s": "%.3f" % sm["return_to_rest_s"] if released else "",
                "steps_per_second": "%.0f" % sm["steps_per_second"],
                "surface_scale": "%.4g" % ss, "interior_scale": "%.4g" % si,
                "force_n": "%.3f" % max(forces) if forces else "",
                "fem_rms_error_rel": ("%.4f" % err) if err is not None else
                ("" if s == "release" or validate else "not run"),
            })
    return rows


def write_csv(rows, path):
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS, lineterminator="\n")
        w.writeheader()
        for r in rows:
            w.writerow(r)


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def cell(r):
    """lowest volume ratio / most inverted triangles / most self-intersecting pairs / back to
    rest (s), and the FEM error where it was measured."""
    parts = ["%.3f" % float(r["min_volume_ratio"]), r["max_inverted_triangles"],
             r["max_self_intersections"]]
    parts.append(("%.2f s" % float(r["return_to_rest_s"])) if r["return_to_rest_s"] else "-")
    text = " / ".join(parts)
    e = r["fem_rms_error_rel"]
    if e and e != "not run":
        text += " (FEM %.1f%%)" % (100 * float(e))
    return text


def render(rows):
    """The markdown tables, one per case: a row per variant, a cell per scenario."""
    labels = {v[0]: v[1] for v in VARIANTS}
    out = io.StringIO()
    cases = list(dict.fromkeys(r["case"] for r in rows))
    for name in cases:
        mine = [r for r in rows if r["case"] == name]
        scenarios = list(dict.fromkeys(r["scenario"] for r in mine))
        variants = list(dict.fromkeys(r["variant"] for r in mine))
        title = CASES.get(name, {}).get("title", name)
        out.write("**%s%s.** Each cell: lowest volume ratio / most inverted triangles / most "
                  "self-intersecting triangle pairs / back to rest after the last release "
                  "(< 0.5 mm RMS).\n\n" % (title[0].upper(), title[1:]))
        out.write("| model | " + " | ".join(scenarios) + " | steps/s (median) | tuned x | "
                  "global force (N) |\n")
        out.write("|---|" + "---|" * len(scenarios) + "---|---|---|\n")
        for vid in variants:
            by = {r["scenario"]: r for r in mine if r["variant"] == vid}
            rates = sorted(float(r["steps_per_second"]) for r in by.values())
            median = rates[len(rates) // 2] if len(rates) % 2 else \
                0.5 * (rates[len(rates) // 2 - 1] + rates[len(rates) // 2])
            any_row = next(iter(by.values()))
            scale = "%.3g" % float(any_row["surface_scale"])
            if any_row["kind"] == "hybrid":
                scale += ", %.3g" % float(any_row["interior_scale"])
            force = by["global-force"]["force_n"] if "global-force" in by else ""
            out.write("| %s | %s | %.0f | %s | %s |\n" % (
                labels.get(vid, vid), " | ".join(cell(by[s]) if s in by else "" for s in scenarios),
                median, scale, "%.1f" % float(force) if force else "-"))
        out.write("\n")
    return out.getvalue().rstrip("\n") + "\n"


def doc_table(doc_path):
    with open(doc_path) as f:
        text = f.read()
    if BEGIN not in text or END not in text:
        return None
    return text.split(BEGIN, 1)[1].split(END, 1)[0].strip("\n") + "\n"


def figure(rows, png):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    labels = {v[0]: v[1] for v in VARIANTS}
    cases = list(dict.fromkeys(r["case"] for r in rows))
    metrics = [("min_volume_ratio", "lowest volume ratio"),
               ("max_inverted_triangles", "most inverted triangles"),
               ("steps_per_second", "steps/s")]
    fig, axes = plt.subplots(len(metrics), len(cases), figsize=(7 * len(cases), 3.2 * len(metrics)),
                             squeeze=False)
    colours = ["#c03c28", "#e69614", "#963cb4", "#287ac0"]
    for ci, name in enumerate(cases):
        mine = [r for r in rows if r["case"] == name]
        scenarios = list(dict.fromkeys(r["scenario"] for r in mine))
        variants = list(dict.fromkeys(r["variant"] for r in mine))
        width = 0.8 / len(scenarios)
        for mi, (key, title) in enumerate(metrics):
            ax = axes[mi][ci]
            for si, s in enumerate(scenarios):
                ys = []
                for vid in variants:
                    r = [x for x in mine if x["variant"] == vid and x["scenario"] == s]
                    ys.append(float(r[0][key]) if r else 0.0)
                ax.bar([v + (si - (len(scenarios) - 1) / 2) * width for v in range(len(variants))],
                       ys, width, label=s, color=colours[si % len(colours)])
            ax.set_title("%s: %s" % (name, title), fontsize=10)
            ax.set_xticks(range(len(variants)))
            ax.set_xticklabels([labels.get(v, v) for v in variants] if mi == len(metrics) - 1
                               else [], rotation=40, ha="right", fontsize=8)
    handles, names = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, names, loc="upper center", ncol=len(names), fontsize=9)
    fig.tight_layout(rect=(0, 0, 1, 0.96))
    fig.savefig(png, dpi=100)


def select(names, known, what):
    if not names:
        return list(known)
    picked = names.split(",")
    for n in picked:
        if n not in known:
            sys.exit("ablation: --%s: %r is not one of %s" % (what, n, ", ".join(known)))
    return picked


def cmd_run(a):
    vids = select(a.variants, [v[0] for v in VARIANTS], "variants")
    variants = [v for v in VARIANTS if v[0] in vids]
    for v in variants:  # a surface-only model takes its hybrid's scale: run that hybrid too
        if v[4] and v[4] not in vids:
            sys.exit("ablation: --variants: %s needs %s" % (v[0], v[4]))
    scenarios = select(a.scenarios, SCENARIOS, "scenarios")
    rows = []
    for name in select(a.cases, list(CASES), "cases"):
        rows += run_case(a.medspring, name, os.path.join(a.out, name), variants, scenarios,
                         not a.no_tune, a.validate)
    csv_path = a.csv or os.path.join(a.out, "ablation.csv")
    write_csv(rows, csv_path)
    md = a.markdown or os.path.join(a.out, "ablation.md")
    with open(md, "w") as f:
        f.write(render(rows))
    if not a.no_figure:
        figure(rows, a.figure or os.path.join(a.out, "ablation.png"))
    log("wrote %s and %s" % (csv_path, md))


def check_paper_model(path):
    """`build --paper` wrote the paper's model: dampers along the springs everywhere, no
    clusters, no volume term, at most one tie per surface point, no bending or atom return
    springs."""
    doc = read_json(path)
    fam = doc["families"]
    surface = doc["points"]["surface_points"]
    ties = [p[1] if p[0] >= surface else p[0] for p in fam["tie"]["springs"]["points"]]
    problems = []
    if doc.get("damper_mode") != "along-spring-everywhere":
        problems.append("damper_mode %r" % doc.get("damper_mode"))
    if doc.get("clusters", 0) or "cluster" in fam["tie"]["springs"]:
        problems.append("clustered ties")
    if doc.get("volume", {}).get("modulus", 0):
        problems.append("a volume term")
    if len(ties) != len(set(ties)):
        problems.append("a surface point with two ties")
    if any(len(p) != 2 for p in fam["skeleton"]["springs"]["points"]):
        problems.append("skeleton bending")
    if any(p[0] >= surface for p in fam["return"]["springs"]["points"]):
        problems.append("atom return springs")
    if problems:
        sys.exit("ablation: smoke: %s is not the paper's model: %s" % (path, ", ".join(problems)))


def cmd_smoke(a):
    """The phantom, the paper's hybrid, grasp, untuned: the whole chain in seconds."""
    rows = run_case(a.medspring, "phantom", a.out, [VARIANTS[0]], ["grasp"], False, False)
    check_paper_model(os.path.join(a.out, "untuned", "paper-hybrid.json"))
    write_csv(rows, os.path.join(a.out, "ablation.csv"))
    back = read_csv(os.path.join(a.out, "ablation.csv"))
    ok = (len(back) == 1 and back[0]["variant"] == "paper-hybrid" and
          0.9 < float(back[0]["min_volume_ratio"]) <= 1.01 and
          int(back[0]["max_inverted_triangles"]) == 0 and
          float(back[0]["steps_per_second"]) > 0 and "| the paper's hybrid |" in render(back))
    if not ok:
        sys.exit("ablation: smoke: unexpected row %s" % back)
    print(render(back))


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run")
    r.add_argument("--medspring", default=os.path.join(ROOT, "build", "bin", "medspring"))
    r.add_argument("--cases", default="kidney,phantom")
    r.add_argument("--variants", default="")
    r.add_argument("--scenarios", default="")
    r.add_argument("--out", required=True)
    r.add_argument("--csv")
    r.add_argument("--markdown")
    r.add_argument("--figure")
    r.add_argument("--no-figure", action="store_true")
    r.add_argument("--no-tune", action="store_true", help="keep the built parameters")
    r.add_argument("--validate", action="store_true",
                   help="also each model's error against the FEM (medspring validate)")
    s = sub.add_parser("smoke")
    s.add_argument("--medspring", default=os.path.join(ROOT, "build", "bin", "medspring"))
    s.add_argument("--out", required=True)
    d = sub.add_parser("render")
    d.add_argument("csv")
    c = sub.add_parser("check")
    c.add_argument("csv")
    c.add_argument("doc")
    f = sub.add_parser("figure")
    f.add_argument("csv")
    f.add_argument("png")
    a = p.parse_args()
    if a.command == "run":
        cmd_run(a)
    elif a.command == "smoke":
        cmd_smoke(a)
    elif a.command == "render":
        sys.stdout.write(render(read_csv(a.csv)))
    elif a.command == "figure":
        figure(read_csv(a.csv), a.png)
    elif a.command == "check":
        want, have = render(read_csv(a.csv)), doc_table(a.doc)
        if have is None:
            sys.exit("ablation: %s has no table between %r and %r" % (a.doc, BEGIN, END))
        if want != have:
            sys.exit("ablation: %s's table differs from %s's rendering; run scripts/ablation.py "
                     "render %s and paste it between the markers" % (a.doc, a.csv, a.csv))
        print("ablation: %s's table is %s's" % (a.doc, a.csv))


if __name__ == "__main__":
    main()
