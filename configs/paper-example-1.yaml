# Example 1 of the paper: ideal topology, every follower hears the leader and every other follower.
# eig(B + L) = 1, 5, 5, 5. Controller (9), no delay.
version: 1
name: paper-example-1
followers: 4
topologies:
  - name: ideal
    leader: [1, 2, 3, 4]
    laplacian:
      - [ 3, -1, -1, -1]
      - [-1,  3, -1, -1]
      - [-1, -1,  3, -1]
      - [-1, -1, -1,  3]
gains: {alpha: 0.25, beta: 0.92, T: 0.2}
simulation:
  path: paper-2d
  offsets: [[8, -8], [-8, -8], [8, 8], [-8, 8]]
  seed: 1
