# A small pipeline of `command` stages: what a user's own scripts look like inside mefi.
# Try:  mefi -f examples/quickstart/pipeline.yaml run
#       mefi -f examples/quickstart/pipeline.yaml plan --set cases.case3.annulus.params.radius_mm=12.5
study: quickstart
levels: [1, 2]
cases:
  case1: {}
  case2: {}
  case3:
    annulus: {params: {radius_mm: 12}}
stages:
  annulus:
    kind: command
    description: the valve annulus of each case
    over: [cases]
    params:
      argv: [sh, -c, 'echo "{case} radius_mm={param:radius_mm}" > {out}/annulus.txt']
      params: {radius_mm: 11}
  ring:
    kind: command
    description: a polygon of the annulus, finer at each level
    over: [cases, levels]
    inputs: {annulus: annulus}
    params:
      argv: [sh, ring.sh, '{in:annulus}/annulus.txt', '{level}', '{out}/ring.txt']
  table:
    kind: command
    description: one line per case and level
    inputs: {rings: {stage: ring, across: [cases, levels]}}
    params:
      argv: [sh, -c, 'for d in "$@"; do head -n 1 "$d/ring.txt"; done > {out}/table.txt', sh, '{in:rings}']
profiles:
  smoke:
    levels: [1]
