# The paper's initial-grid-size sweep (section 6.5): HMNHS with chunks of 500, 250, 125, 100 (the
# "higher sizes") and 50, 25, 10, 5 (the "lower sizes") cells, alpha 5, beta 10. The paper ran it on
# its third test case (scalability) only; this file runs it on all five bundled worlds. 40 tasks.
# Run: mnhs bench --campaign chunk_sweep [--workers N | --ray]
name: chunk_sweep
description: HMNHS initial chunk size 500, 250, 125, 100, 50, 25, 10, 5 on the five bundled worlds
worlds: [free, single, scalability, scatter, maze]
runs: 10
time_limit: 5.0
seed: 1
planners:
  - {planner: hmnhs, settings: {alpha: 5, beta: 10, chunk: 500}}
  - {planner: hmnhs, settings: {alpha: 5, beta: 10, chunk: 250}}
  - {planner: hmnhs, settings: {alpha: 5, beta: 10, chunk: 125}}
  - {planner: hmnhs, settings: {alpha: 5, beta: 10, chunk: 100}}
  - {planner: hmnhs, settings: {alpha: 5, beta: 10, chunk: 50}}
  - {planner: hmnhs, settings: {alpha: 5, beta: 10, chunk: 25}}
  - {planner: hmnhs, settings: {alpha: 5, beta: 10, chunk: 10}}
  - {planner: hmnhs, settings: {alpha: 5, beta: 10, chunk: 5}}
