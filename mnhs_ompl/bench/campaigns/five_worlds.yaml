# The five-world comparison: the paper's four test worlds (free, single, scalability, scatter; 1000 x 1000
# cells at 0.05 m) and the maze, HMNHS at the paper's settings against flat MNHS, grid A* and OMPL's
# sampling-based planners. 35 tasks.  Run: mnhs bench --campaign five_worlds [--workers N | --ray]
name: five_worlds
description: HMNHS (paper settings), MNHS, grid A*, RRT*, PRM, RRTConnect and BIT* on the five bundled worlds
worlds: [free, single, scalability, scatter, maze]
runs: 10
time_limit: 5.0
seed: 1
planners:
  - planner: hmnhs
    settings: {alpha: 5, beta: 10, chunk: 50}   # paper section 6: 50 x 50 chunks, alpha 5, beta 10
  - planner: mnhs
    settings: {alpha: 5}
  - astar
  - rrtstar
  - prm
  - rrtconnect
  - bitstar
