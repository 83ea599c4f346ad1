#!/usr/bin/env python3
"""Prototype interiors for a hybrid model.json, and a finite-element field difference.

These are the experiments behind docs/validation.md ("Other interiors"): each edits a hybrid
built by `medspring build` or `pipeline` and writes a new model.json for `medspring validate`.
None became a model option; they are kept so the figures can be reproduced.

  layer   IN OUT --depth F [--ties-on surface|layer] [--scale S]
          a copy of each surface point F of the way to its tied atoms, joined to its point, to
          its neighbours' copies and across (plain structural springs, share S each)
  shell   IN OUT --depth F
          the same layer as elements: a prism under each surface triangle whose 12 edges form a
          frame (they turn together, as a medial atom's spokes do); the surface's own structural
          springs are dropped and the ties move to the layer
  framed-angular IN OUT [--factor A]
          each angular spring joins the frame of its centre point's atom, so it keeps its rest
          vector turned with the atom instead of only its length (angular stiffness x A)
  fem-diff COARSE.vtk FINE.vtk POINTS
          RMS over the first POINTS nodes of the two FEM displacements (validate's
          fem_<scenario>.vtk), over the finer one's peak
"""
import argparse
import json
import math


def sub(a, b):
    return [a[0] - b[0], a[1] - b[1], a[2] - b[2]]


def norm(a):
    return math.sqrt(a[0] ** 2 + a[1] ** 2 + a[2] ** 2)


def stencil_length(points, weights, x):
    d = [0.0, 0.0, 0.0]
    for p, w in zip(points, weights):
        d = [d[k] + w * x[p][k] for k in range(3)]
    return norm(d)


class Hybrid:
    def __init__(self, path):
        self.doc = json.load(open(path))
        pts = self.doc["points"]
        self.x = pts["rest_positions"]
        self.surface = pts["surface_points"]
        self.count = pts["count"]
        self.families = self.doc["families"]
        spokes = self.families["spoke"]["springs"]
        # Each surface point's atoms and the frame of its first tie.
        self.atoms = {i: [] for i in range(self.surface)}
        self.frame_of = {}
        for k, (a, b) in enumerate(spokes["points"]):
            s, atom = (a, b) if a < self.surface else (b, a)
            self.atoms[s].append(atom)
            if "frame" in spokes:
                self.frame_of.setdefault(s, spokes["frame"][k])

    def edges(self):
        out = set()
        for a, b, c in self.doc["surface_faces"]:
            for u, v in ((a, b), (b, c), (c, a)):
                out.add((min(u, v), max(u, v)))
        return sorted(out)

    def add_layer(self, depth):
        """Appends a copy of each surface point `depth` of the way to its atoms; returns the first
        copy's index. Each copy takes half of its point's mass and damping."""
        first = self.count
        for i in range(self.surface):
            atoms = self.atoms[i] or [i]
            centre = [sum(self.x[a][k] for a in atoms) / len(atoms) for k in range(3)]
            self.x.append([self.x[i][k] + depth * (centre[k] - self.x[i][k]) for k in range(3)])
        pts = self.doc["points"]
        for key in ("mass", "point_damping"):
            for i in range(self.surface):
                pts[key][i] *= 0.5
                pts[key].append(pts[key][i])
        self.count += self.surface
        pts["count"] = self.count
        return first

    def add_spring(self, family, points, share, frame=-1):
        s = self.families[family]["springs"]
        n = len(s["points"])
        for key, fill in (("scale", 1.0), ("frame", -1)):
            if key not in s and (key != "frame" or frame >= 0):
                s[key] = [fill] * n
        s["points"].append(points)
        s["weights"].append([1, -1])
        s["rest"].append(norm(sub(self.x[points[0]], self.x[points[1]])))
        if "offset" in s:
            s["offset"].append([0, 0, 0])
        if "scale" in s:
            s["scale"].append(share)
        if "frame" in s:
            s["frame"].append(frame)

    def move_ties_to_layer(self, first):
        s = self.families["spoke"]["springs"]
        for k, (a, b) in enumerate(s["points"]):
            s["points"][k] = [first + a, b] if a < self.surface else [a, first + b]
            s["rest"][k] = stencil_length(s["points"][k], s["weights"][k], self.x)

    def write(self, path):
        json.dump(self.doc, open(path, "w"))


def layer(args):
    h = Hybrid(args.input)
    first = h.add_layer(args.depth)
    for u, v in h.edges():
        for pair in ((first + u, first + v), (u, first + v), (v, first + u)):
            h.add_spring("structural", list(pair), args.scale)
    for i in range(h.surface):
        h.add_spring("structural", [i, first + i], args.scale)
    if args.ties_on == "layer":
        h.move_ties_to_layer(first)
    h.write(args.output)


def shell(args):
    h = Hybrid(args.input)
    first = h.add_layer(args.depth)
    s = h.families["structural"]["springs"]
    for key in ("points", "weights", "rest", "scale", "frame", "offset"):
        if key in s:
            s[key] = []
    frames = h.doc.get("frames", 0)
    for t, (a, b, c) in enumerate(h.doc["surface_faces"]):
        A, B, C = first + a, first + b, first + c
        for pair in ((a, b), (b, c), (c, a), (A, B), (B, C), (C, A), (a, A), (b, B), (c, C), (a, B), (b, C), (c, A)):
            h.add_spring("structural", list(pair), 1.0, frames + t)
    h.doc["frames"] = frames + len(h.doc["surface_faces"])
    h.move_ties_to_layer(first)
    h.write(args.output)


def framed_angular(args):
    h = Hybrid(args.input)
    a = h.families["angular"]
    a["springs"]["frame"] = [h.frame_of.get(p[0], -1) for p in a["springs"]["points"]]
    a["stiffness"] *= args.factor
    a["damping"] *= args.factor
    h.write(args.output)


def fem_displacements(path):
    lines = open(path).read().split("\n")
    start = next(k for k, l in enumerate(lines) if l.startswith("VECTORS displacement"))
    out = []
    for l in lines[start + 1:]:
        p = l.split()
        if len(p) != 3:
            break
        out.append([float(v) for v in p])
    return out


def fem_diff(args):
    a, b, m = fem_displacements(args.coarse), fem_displacements(args.fine), args.points
    peak = max(norm(b[i]) for i in range(m))
    rms = math.sqrt(sum(norm(sub(a[i], b[i])) ** 2 for i in range(m)) / m)
    print("%.3f mm RMS over a peak of %.2f mm: %.1f%%" % (1e3 * rms, 1e3 * peak, 100 * rms / peak))


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    cmds = p.add_subparsers(dest="command", required=True)
    c = cmds.add_parser("layer")
    c.add_argument("input")
    c.add_argument("output")
    c.add_argument("--depth", type=float, required=True)
    c.add_argument("--ties-on", choices=("surface", "layer"), default="layer")
    c.add_argument("--scale", type=float, default=1.0)
    c.set_defaults(run=layer)
    c = cmds.add_parser("shell")
    c.add_argument("input")
    c.add_argument("output")
    c.add_argument("--depth", type=float, required=True)
    c.set_defaults(run=shell)
    c = cmds.add_parser("framed-angular")
    c.add_argument("input")
    c.add_argument("output")
    c.add_argument("--factor", type=float, default=1.0)
    c.set_defaults(run=framed_angular)
    c = cmds.add_parser("fem-diff")
    c.add_argument("coarse")
    c.add_argument("fine")
    c.add_argument("points", type=int)
    c.set_defaults(run=fem_diff)
    args = p.parse_args()
    args.run(args)


if __name__ == "__main__":
    main()
