#!/bin/sh
# offset_compare.sh KIND A B OFFSET ATOL_MAP ATOL_POS
# KIND jsonl: A, B are `sweepls project` outputs of the same problems, B's
#   coordinates shifted by OFFSET: the linear parts A must agree within
#   ATOL_MAP and the mapped inner points (B's minus OFFSET) within ATOL_POS.
# KIND vtk: A, B are `sweepls sweep -o x.vtk` meshes: every node of B minus
#   OFFSET must agree with A's within ATOL_POS.
# Prints the largest differences; exit 1 when a tolerance is exceeded.
set -u
kind=$1 a=$2 b=$3 off=$4 tmap=$5 tpos=$6
case $kind in
jsonl)
  fields() { # FILE FIELD -> numbers of that field, one per line
    sed -n "s/.*\"$2\":\[\[\([^}]*\)\]\][,}].*/\1/p" "$1" | sed 's/\]\],".*//' | tr -d '[]' | tr ',' '\n'
  }
  fields "$a" A >"$a.A"; fields "$b" A >"$b.A"
  fields "$a" inner >"$a.in"; fields "$b" inner >"$b.in"
  paste "$a.A" "$b.A" | awk -v t="$tmap" -v what="A" '
    { d = $1 - $2; if (d < 0) d = -d; if (d > m) m = d; n++ }
    END { printf "%s: %d values, largest difference %.3g (atol %g)\n", what, n, m, t; exit !(n > 0 && m <= t) }' || exit 1
  paste "$a.in" "$b.in" | awk -v t="$tpos" -v o="$off" -v what="inner points" '
    { d = $1 - ($2 - o); if (d < 0) d = -d; if (d > m) m = d; n++ }
    END { printf "%s: %d values, largest difference %.3g (atol %g)\n", what, n, m, t; exit !(n > 0 && m <= t) }' || exit 1
  ;;
vtk)
  points() { awk '/^POINTS/ { n = 3 * $2; on = 1; next } on && n > 0 { for (i = 1; i <= NF && n > 0; i++) { print $i; n-- } }' "$1"; }
  points "$a" >"$a.p"; points "$b" >"$b.p"
  paste "$a.p" "$b.p" | awk -v t="$tpos" -v o="$off" '
    { d = $1 - ($2 - o); if (d < 0) d = -d; if (d > m) m = d; n++ }
    END { printf "nodes: %d coordinates, largest difference %.3g (atol %g)\n", n, m, t; exit !(n > 0 && m <= t) }' || exit 1
  ;;
*) echo "offset_compare: unknown kind $kind" >&2; exit 2 ;;
esac
