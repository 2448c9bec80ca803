"""Edits of sweepls-volume files for the streaming and MPI tests.

  volume_edit.py collapse IN K OUT   every boundary node of layer 2 of volume K
                                      (0-based) at the first one: that layer's
                                      fit is degenerate, the volume fails
  volume_edit.py cut IN K OUT        the file cut in the middle of volume K's
                                      target block: a parse error there
"""
import sys


def volumes(lines):
    """Index of the first line of every volume."""
    return [i for i, l in enumerate(lines) if l.split()[:1] == ["sweepls-volume"]]


def collapse(lines, k):
    out, v, layer, first, inside = [], -1, 0, None, False
    for line in lines:
        t = line.split()
        if t[:1] == ["sweepls-volume"]:
            v += 1
            layer = 0
        if v == k and t[:1] in (["layer"], ["end"]):
            layer += t[0] == "layer"
            inside = t[0] == "layer" and layer == 2
            first = None
            out.append(line)
            continue
        if v == k and inside and t:
            first = first or line
            line = first
        out.append(line)
    return out


def cut(lines, k):
    start = volumes(lines)[k]
    target = next(i for i in range(start, len(lines)) if lines[i].split()[:1] == ["target"])
    return lines[: target + 3]


def main():
    what, src, k, dst = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4]
    lines = open(src).readlines()
    out = collapse(lines, k) if what == "collapse" else cut(lines, k)
    open(dst, "w").writelines(out)


if __name__ == "__main__":
    main()
