# The paper's ideal topology (Example 1) and degraded topology (Example 2), switching at will.
# auvform: certified by a verified common quadratic Lyapunov function.
version: 1
name: paper-topologies-switching
followers: 4
topologies:
  - name: ideal
    leader: [1, 2, 3, 4]
    edges: [[1, 2], [1, 3], [1, 4], [2, 1], [2, 3], [2, 4], [3, 1], [3, 2], [3, 4], [4, 1], [4, 2], [4, 3]]
  - name: degraded
    leader: [1]
    edges: [[1, 2], [2, 1], [3, 1], [4, 3]]
gains: {alpha: 0.25, beta: 0.92, T: 0.2}
