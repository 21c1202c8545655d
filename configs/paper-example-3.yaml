# Example 3 of the paper: the topology of Figure 8 with a time-varying delay of 1 to 4 samples,
# controller (17). The paper's Theorem 2 holds; auvform certifies the true lifted loop for any
# delay sequence with a verified common quadratic Lyapunov function.
version: 1
name: paper-example-3
followers: 4
topologies:
  - name: degraded
    leader: [1]
    edges: [[1, 2], [2, 1], [3, 1], [4, 3]]
gains: {alpha: 0.068, beta: 0.272, T: 0.2}
delay: {min: 1, max: 4, varying: true}
simulation:
  path: paper-3d
  offsets: [[0, 20, 0], [20, 0, 0], [0, -20, 0], [-20, 0, 0]]
  seed: 3
