# Example 2 of the paper: degraded ("alterable") topology of Figure 8.
# Only follower 1 hears the leader; 1 <-> 2, 3 <- 1, 4 <- 3. eig(B + L) = 1, 1, 0.382, 2.618.
version: 1
name: paper-example-2
followers: 4
topologies:
  - name: degraded
    leader: [1]
    laplacian:
      - [ 1, -1,  0,  0]
      - [-1,  1,  0,  0]
      - [-1,  0,  1,  0]
      - [ 0,  0, -1,  1]
gains: {alpha: 0.25, beta: 0.92, T: 0.2}
simulation:
  path: paper-2d
  offsets: [[8, -8], [-8, -8], [8, 8], [-8, 8]]
  seed: 2
