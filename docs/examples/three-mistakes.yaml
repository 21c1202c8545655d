# docs/commands.md, "Errors": three independent mistakes, all reported in one run
version: 1
followers: 3
topologies:
  - leader: [1]
    edges: [[2, 1], [5, 2], [3, 2]]   # there is no follower 5
gains: {alpha: "0.25", beta: 0.92, T: 0.2}   # a quoted number is text
swiching: {dwell: 5}   # switching, misspelt
