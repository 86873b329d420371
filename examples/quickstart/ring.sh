#!/bin/sh
# ring.sh ANNULUS LEVEL OUT: 4·2^LEVEL points on the annulus circle.
set -eu
radius=$(sed 's/.*radius_mm=//' "$1")
n=$((4 << $2))
awk -v r="$radius" -v n="$n" -v head="$(cat "$1") level=$2 points=$n" 'BEGIN {
  print head
  for (i = 0; i < n; i++) printf "%.6f %.6f\n", r * cos(2 * 3.14159265358979 * i / n), r * sin(2 * 3.14159265358979 * i / n)
}' > "$3"
