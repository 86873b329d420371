# The study: Pil & Kuchumov 2025, LV shape → aortic-valve flow and leaflet loads.
# `mefi run` runs the full study on this machine; `mefi run --profile smoke` the whole chain on
# tiny meshes (tests, CI). Stage kinds land one issue at a time (geometry, fibers, calibration,
# electromechanics, lv_outflow, valve_fsi, convergence, metrics); each adds its stages here.
study: pil-kuchumov-2025
description: >
  How the shape of the left ventricle changes the flow through the aortic valve and the loads on
  its leaflets: five remodelled LV geometries (Table 1) and a uniform-inlet baseline.
levels: [1, 2, 3, 4]
cases:
  case1: {}   # concentric hypertrophy (thick wall, near-normal cavity)
  case2: {}   # elongated ventricle (longitudinal change)
  case3: {}   # modified LV outflow-tract radius
  case4: {}   # inclined outflow tract
  case5: {}   # combined remodeling (dilated, thinner wall)
stages:
  study_targets:
    kind: command
    description: >
      The study's case targets (Table 1) and physical constants, as data for the stages and the
      report. Editing targets.yaml reruns this and whatever reads it.
    params:
      argv: [cp, ../shared/study/targets.yaml, '{out}/targets.yaml']
profiles:
  smoke:
    description: the whole chain on the coarsest meshes, for tests and CI (under 2 minutes)
    levels: [1]
